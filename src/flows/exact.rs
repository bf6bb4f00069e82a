//! Exact solutions for error measurement: the built-in series and expressions from case files.

use crate::expression::Expression;
use crate::geometry::vec2::Vec2;
use std::f64::consts::PI;

/// A flow with a known velocity field (and perhaps pressure).
pub trait ExactSolution: Send + Sync {
    /// The exact velocity at `x`, time `t` (dimensionless).
    fn velocity(&self, x: Vec2, t: f64) -> Vec2;

    /// The exact pressure at `x`, time `t`, in the solver's units `eta U / L`, up to a
    /// constant; `None` when not known.
    fn pressure(&self, _x: Vec2, _t: f64) -> Option<f64> {
        None
    }
}

/// An exact solution given by expressions in `x, y, t`.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSolution {
    /// `u_x`.
    pub u: Expression,
    /// `u_y`.
    pub v: Expression,
    /// `p`, if given.
    pub p: Option<Expression>,
}

impl ExactSolution for FieldSolution {
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        Vec2::new(self.u.eval(x.x, x.y, t), self.v.eval(x.x, x.y, t))
    }

    fn pressure(&self, x: Vec2, t: f64) -> Option<f64> {
        self.p.as_ref().map(|p| p.eval(x.x, x.y, t))
    }
}

/// Sums `term(m)` for `m = 0, 1, ...` until terms stay below `1e-17` of the partial sum.
fn series(term: impl Fn(usize) -> f64) -> f64 {
    let mut s = 0.0;
    let mut small = 0;
    for m in 0..100_000 {
        let t = term(m);
        s += t;
        small = if t.abs() < 1e-17 * s.abs().max(1e-300) {
            small + 1
        } else {
            0
        };
        if small > 3 {
            break;
        }
    }
    s
}

/// Start-up Poiseuille flow (METHOD.md §9), `y` from the channel centre, `f = 8/Re`.
#[derive(Debug, Clone, Copy)]
pub struct Poiseuille {
    /// Reynolds number.
    pub re: f64,
}

impl ExactSolution for Poiseuille {
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        let y = x.y;
        let steady = -4.0 * (y + 0.5) * (y - 0.5);
        let transient = series(|m| {
            let k = (2 * m + 1) as f64;
            (PI * k * (y + 0.5)).sin() * (-PI * PI * k * k * t / self.re).exp() / (k * k * k)
        });
        Vec2::new(steady - 32.0 / PI.powi(3) * transient, 0.0)
    }

    /// The body force drives the flow: the pressure is uniform.
    fn pressure(&self, _x: Vec2, _t: f64) -> Option<f64> {
        Some(0.0)
    }
}

/// Start-up Couette flow: fluid at rest in `0 < y < 1`, wall `y = 0` fixed, wall `y = 1` moving
/// at speed 1 from `t = 0`: `u = y + sum_m 2 (-1)^m / (m pi) sin(m pi y) exp(-m^2 pi^2 t / Re)`.
#[derive(Debug, Clone, Copy)]
pub struct Couette {
    /// Reynolds number.
    pub re: f64,
}

impl ExactSolution for Couette {
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        let y = x.y;
        let transient = series(|m| {
            let k = (m + 1) as f64;
            let sign = if m % 2 == 0 { -1.0 } else { 1.0 };
            2.0 * sign / (k * PI) * (k * PI * y).sin() * (-PI * PI * k * k * t / self.re).exp()
        });
        Vec2::new(y + transient, 0.0)
    }

    /// The wall drives the flow: the pressure is uniform.
    fn pressure(&self, _x: Vec2, _t: f64) -> Option<f64> {
        Some(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poiseuille_starts_at_rest_and_tends_to_the_parabola() {
        let p = Poiseuille { re: 1.25e-2 };
        for y in [0.0, 0.1, 0.3, 0.49] {
            assert!(p.velocity(Vec2::new(0.0, y), 0.0).x.abs() < 1e-6, "y = {y}");
            let steady = 1.0 - 4.0 * y * y;
            assert!((p.velocity(Vec2::new(0.0, y), 1.0).x - steady).abs() < 1e-14);
        }
        assert!(p.velocity(Vec2::new(0.0, 0.5), 0.3).x.abs() < 1e-15);
    }

    /// The series satisfies the heat equation u_t = u_yy / Re (checked by finite differences).
    #[test]
    fn series_solve_the_diffusion_equation() {
        let re = 2.0;
        let sols: [Box<dyn ExactSolution>; 2] =
            [Box::new(Poiseuille { re }), Box::new(Couette { re })];
        let forcing = [8.0 / re, 0.0];
        for (s, f) in sols.iter().zip(forcing) {
            let (y, t, e) = (0.3, 0.05, 1e-4);
            let u = |y: f64, t: f64| s.velocity(Vec2::new(0.0, y), t).x;
            let ut = (u(y, t + e) - u(y, t - e)) / (2.0 * e);
            let uyy = (u(y + e, t) - 2.0 * u(y, t) + u(y - e, t)) / (e * e);
            assert!(
                (ut - uyy / re - f).abs() < 1e-4 * f.abs().max(1.0),
                "{ut} vs {}",
                uyy / re + f
            );
        }
    }

    #[test]
    fn couette_boundary_and_limit_values() {
        let c = Couette { re: 1.0 };
        assert!(c.velocity(Vec2::new(0.0, 0.0), 0.1).x.abs() < 1e-15);
        assert!((c.velocity(Vec2::new(0.0, 1.0), 0.1).x - 1.0).abs() < 1e-12);
        assert!((c.velocity(Vec2::new(0.0, 0.4), 50.0).x - 0.4).abs() < 1e-14);
        assert!(c.velocity(Vec2::new(0.0, 0.5), 1e-4).x.abs() < 1e-6);
    }
}
