//! The adaptive time step (`time.adaptive`): each step's size from the advective condition and
//! the gravity-wave condition (Monaghan 1992), never above the case's step and landing on
//! `t_end`. Crank–Nicolson viscosity is implicit: no viscous condition.

use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::time::model::BodyForce;

/// A step must hold at least this many units of the last place of `t_end`: below it `t + dt`
/// keeps under three digits of `dt` (and at `dt = 1e-300` none: the time stands still).
pub const MIN_STEP_ULPS: f64 = 1024.0;

/// Refuses an adaptive step `dt` at time `t` below [`MIN_STEP_ULPS`] units of the last place
/// of `t_end`, before step `step` is taken.
pub fn check_resolved(step: usize, t: f64, dt: f64, t_end: f64) -> Result<()> {
    let resolution = MIN_STEP_ULPS * f64::EPSILON * t.abs().max(t_end);
    if dt >= resolution {
        return Ok(());
    }
    Err(Error::StepTooSmall {
        step,
        t,
        dt,
        resolution,
    })
}

/// `dt = min(dt_max, C dx / max |u|, C_g sqrt(h / max |f|))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveStep {
    /// `C`: `time.cfl` (default 0.25).
    pub cfl: f64,
    /// `C_g`: `time.gravity_wave` (default 0.25).
    pub gravity_wave: f64,
}

/// What the step size is taken from.
pub struct StepInputs<'a> {
    /// Particle positions (where a non-uniform force is evaluated).
    pub pos: &'a [Vec2],
    /// Particle velocities.
    pub vel: &'a [Vec2],
    /// The body force.
    pub force: &'a BodyForce,
    /// Uniform gravity.
    pub gravity: Vec2,
    /// Current time.
    pub t: f64,
    /// Initial spacing and smoothing length.
    pub dx: f64,
    /// See `dx`.
    pub h: f64,
}

impl AdaptiveStep {
    /// The next step: at most `dt_max`, landing on `t_end` (the last two steps share what is
    /// left when it is less than two steps).
    pub fn next(&self, s: &StepInputs, dt_max: f64, t_end: f64) -> f64 {
        let speed = s.vel.iter().map(|u| u.x.hypot(u.y)).fold(0.0, f64::max);
        let force = s
            .pos
            .iter()
            .map(|x| {
                let f = s.force.at(*x, s.t);
                (f.x + s.gravity.x).hypot(f.y + s.gravity.y)
            })
            .fold(0.0, f64::max);
        let mut dt = dt_max;
        if speed > 0.0 {
            dt = dt.min(self.cfl * s.dx / speed);
        }
        if force > 0.0 {
            dt = dt.min(self.gravity_wave * (s.h / force).sqrt());
        }
        let left = t_end - s.t;
        // the last two steps share what is left: no sliver of a step at the end
        if left <= dt {
            left
        } else if left < 2.0 * dt {
            0.5 * left
        } else {
            dt
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_below_the_resolution_of_t_stop_the_run() {
        assert!(check_resolved(3, 10.0, 1e-9, 20.0).is_ok());
        let err = check_resolved(2, 1e-3, 1e-300, 20.0).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("step 2: the adaptive step dt = 1.000e-300"),
            "{text}"
        );
        assert!(!err.is_input_error());
    }

    fn inputs<'a>(vel: &'a [Vec2], force: &'a BodyForce, pos: &'a [Vec2]) -> StepInputs<'a> {
        StepInputs {
            pos,
            vel,
            force,
            gravity: Vec2::ZERO,
            t: 0.0,
            dx: 0.1,
            h: 0.15,
        }
    }

    #[test]
    fn the_tightest_condition_wins() {
        let pos = [Vec2::ZERO; 2];
        let g = BodyForce::Uniform(Vec2::new(0.0, -1.0));
        let rule = AdaptiveStep {
            cfl: 0.25,
            gravity_wave: 0.25,
        };
        // at rest: gravity waves, 0.25 sqrt(0.15)
        let rest = [Vec2::ZERO; 2];
        let dt = rule.next(&inputs(&rest, &g, &pos), 1.0, 100.0);
        assert!((dt - 0.25 * 0.15f64.sqrt()).abs() < 1e-15);
        // fast: advection, 0.25 * 0.1 / 5
        let fast = [Vec2::new(3.0, 4.0), Vec2::ZERO];
        let dt = rule.next(&inputs(&fast, &g, &pos), 1.0, 100.0);
        assert!((dt - 0.005).abs() < 1e-15);
        // no force, at rest: the cap
        let none = BodyForce::Uniform(Vec2::ZERO);
        assert_eq!(rule.next(&inputs(&rest, &none, &pos), 0.01, 100.0), 0.01);
        // the end is reached exactly
        assert_eq!(
            rule.next(&inputs(&rest, &none, &pos), 0.01, 0.0105),
            0.00525
        );
        assert_eq!(rule.next(&inputs(&rest, &none, &pos), 0.01, 0.0095), 0.0095);
    }
}
