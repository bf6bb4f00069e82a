//! ALE particles (docs/eulerian.md, (A.1)-(A.4)): particles carried by the transport velocity
//! `v = u + du`, `du` the Fickian shifting velocity, so that shifting is part of the equations
//! (the momentum equation along `v` gains `-((u - v) . grad) u = (du . grad) u`) instead of a
//! position tweak after the step; positions advance explicitly by second-order Adams–Bashforth,
//! and the step projects once on the end configuration `x^{n+1}`, which the next step reuses as
//! its `x^n`.
//!
//! Oger, Marrone, Le Touzé & de Leffe, J. Comput. Phys. 313 (2016) 76 (the ALE form with the
//! shifting velocity); Lind & Stansby, J. Comput. Phys. 326 (2016) 290 (ALE incompressible SPH);
//! the shifting law is Lind et al. (2012) with Skillen et al.'s (2013) `D = A h |u|_max dt`
//! (`time::shifting`), divided by `dt`: `du = -A h |u|_max grad C` does not depend on the step.

use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::neighbourhood::Neighbourhood;
use crate::time::advection::extrapolated;
use crate::time::model::Model;
use crate::time::shifting::{limit_at_walls, shifts};

/// The shifting velocity `du^n` on the configuration `conf` of `x^n` whose velocities are `vel`
/// ((A.1)); zero without `particles.shifting`. Next to walls with markers its part towards the
/// wall is limited as the shifting's is (`particles.shifting_wall_gap`).
pub fn shifting_velocity(conf: &Neighbourhood, model: &Model, dt: f64, vel: &[Vec2]) -> Vec<Vec2> {
    let Some(params) = model.params.shifting else {
        return vec![Vec2::ZERO; vel.len()];
    };
    let (kernel, dx) = (model.kernel, model.dx);
    let mut dr = shifts(&conf.list, &kernel, dx, dt, vel, params);
    let scales = (dx, kernel.support());
    limit_at_walls(&model.images, params, scales, &conf.pos, &mut dr);
    dr.iter().map(|&d| d / dt).collect()
}

/// `v^n = u^n + du^n` (A.1).
pub fn transport_velocity(vel: &[Vec2], shift: &[Vec2]) -> Vec<Vec2> {
    vel.iter().zip(shift).map(|(&u, &d)| u + d).collect()
}

/// The velocity carrying `u` past the particles, `u - v = -du`, in `N = ((u - v) . grad) u`
/// (A.2).
pub fn relative_velocity(shift: &[Vec2]) -> Vec<Vec2> {
    shift.iter().map(|&d| -d).collect()
}

/// `x^{n+1} = x^n + dt ((1 + w/2) v^n - (w/2) v^{n-1})`, `w = dt / dt_before` (A.3):
/// second-order Adams–Bashforth for steps of any length, `x^n + dt v^n` on the first step.
pub fn advanced_positions(
    domain: &Domain,
    pos: &[Vec2],
    now: &[Vec2],
    before: &[Vec2],
    dt: f64,
    dt_before: f64,
) -> Vec<Vec2> {
    let v = extrapolated(now, before, dt, dt_before);
    pos.iter()
        .zip(v)
        .map(|(&x, v)| domain.wrap(x + v * dt))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle in uniform rotation `v = (-y, x)`: the Adams–Bashforth positions have a
    /// second-order global error, and the first (Euler) step does not spoil it.
    #[test]
    fn adams_bashforth_positions_are_second_order() {
        let domain = Domain {
            lo: Vec2::new(-10.0, -10.0),
            hi: Vec2::new(10.0, 10.0),
            periodic: [false, false],
        };
        let error = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let (mut x, mut before) = (vec![Vec2::new(1.0, 0.0)], Vec::new());
            for _ in 0..steps {
                let now = vec![x[0].perp()];
                let last = if before.is_empty() { 0.0 } else { dt };
                x = advanced_positions(&domain, &x, &now, &before, dt, last);
                before = now;
            }
            (x[0].x - 1f64.cos()).hypot(x[0].y - 1f64.sin())
        };
        let e = [error(20), error(40), error(80)];
        let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
        assert!(
            orders.iter().all(|o| (1.9..2.2).contains(o)),
            "{e:?} {orders:?}"
        );
    }
}
