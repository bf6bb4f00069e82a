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

use crate::boundary::conditions::{Boundary, FieldSet};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::free_surface::{along_surface, Surface};
use crate::sph::neighbourhood::{Neighbourhood, Operators};
use crate::time::advection::extrapolated;
use crate::time::model::Model;
use crate::time::shifting::{limit_at_walls, max_speed, shifts_at_speed};

/// The shifting velocity `du^n` on the configuration `conf` of `x^n` whose velocities are `vel`
/// ((A.1)); zero without `particles.shifting`. Next to walls with markers its part towards the
/// wall is limited as the shifting's is (`particles.shifting_wall_gap`). With volumes of the
/// particles' own in `conf` (`particles.volumes`) the concentration still counts particles:
/// each neighbour's volume taken back to the lattice's (a concentration of transported or
/// number-density volumes stays near 1 whatever the arrangement, (A.7)).
///
/// With a free surface (`surface`, found on `conf`) the rows near it keep only the part along
/// it (`sph::free_surface::along_surface`): the surface moves with the fluid's normal velocity,
/// the kinematic condition, and is shifted along itself only (Lind et al. 2012, as the
/// Lagrangian shifting).
pub fn shifting_velocity(
    conf: &Neighbourhood,
    model: &Model,
    (dt, surface): (f64, Option<&Surface>),
    vel: &[Vec2],
) -> Vec<Vec2> {
    shifting_velocity_at_speed(conf, model, (dt, surface), (vel, max_speed(vel)))
}

/// [`shifting_velocity`] with the largest speed `umax` given (on a rank: over all ranks'
/// particles), for the rows of `conf`.
pub fn shifting_velocity_at_speed(
    conf: &Neighbourhood,
    model: &Model,
    (dt, surface): (f64, Option<&Surface>),
    (vel, umax): (&[Vec2], f64),
) -> Vec<Vec2> {
    let Some(params) = model.params.shifting else {
        return vec![Vec2::ZERO; conf.n_rows()];
    };
    let (kernel, dx, n) = (model.kernel, model.dx, conf.n());
    let (volumes, reference) = (conf.own_volumes(), conf.volume_of_fluid());
    let scale = |j: usize| volumes.map_or(1.0, |v| reference / v[conf.images.particle_of(j, n)]);
    let mut dr = shifts_at_speed(&conf.list, &kernel, (dx, dt), (vel, umax), params, &scale);
    let scales = (dx, kernel.support());
    limit_at_walls(&model.images, params, scales, &conf.pos, &mut dr);
    if let Some(s) = surface {
        for (i, d) in dr.iter_mut().enumerate().filter(|(i, _)| s.near[*i]) {
            *d = along_surface(&conf.list, s, i, *d);
        }
    }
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

/// `div du^n` on `conf` (the operators of `kernel.operators`; images of `du` through the walls'
/// linear velocity maps, so that it vanishes at no-slip walls): the rate of (A.7),
/// `dV/dt = V div v = V div du` (`div u = 0`).
pub fn volume_rate(
    conf: &Neighbourhood,
    (boundaries, operators): (&[Boundary], Operators),
    shift: &[Vec2],
    t: f64,
) -> Vec<f64> {
    let set = FieldSet::Velocity(t);
    let maps = conf.velocity_maps(boundaries, set, |_, _| Vec2::default());
    let values = conf.homogeneous_velocity_values(&maps, shift);
    let comps = [0, 1].map(|c| shift.iter().map(|d| d[c]).collect::<Vec<f64>>());
    let [dx, dy] = [0, 1].map(|c| conf.extend(&comps[c], &values[c]));
    conf.divergence(operators, dx, dy)
}

/// `V^{n+1} = V^n exp(dt ((1 + w/2) D^n - (w/2) D^{n-1}))`, `w = dt / dt_before` (A.7): the
/// rate `D = div du` by the Adams–Bashforth rule of the positions (A.3), `D^n` alone on the
/// first step; the exponential keeps every volume positive.
pub fn transported_volumes(
    volumes: &[f64],
    (now, before): (&[f64], &[f64]),
    dt: f64,
    dt_before: f64,
) -> Vec<f64> {
    let first = before.len() != now.len() || dt_before <= 0.0;
    let w = if first { 0.0 } else { dt / dt_before };
    let (a, b) = (1.0 + 0.5 * w, 0.5 * w);
    (0..volumes.len())
        .map(|i| {
            let rate = if first {
                now[i]
            } else {
                a * now[i] - b * before[i]
            };
            volumes[i] * (dt * rate).exp()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::tangents::ImageMethod;
    use crate::geometry::walls::{WallCondition, WallMotion};
    use crate::sph::kernel::CubicSpline;
    use crate::sph::particles::Particles;

    /// A linear shifting velocity `du = (0.3 y, 0.7 y)` over disordered particles above a
    /// no-slip wall at `y = 0` (periodic in `x`, open above): its images through the wall's map
    /// extend it linearly, and the consistent divergence is exact, `0.7` at every particle.
    #[test]
    fn the_volume_rate_is_the_exact_divergence_of_a_linear_shift() {
        let (n, dx) = (20, 0.05);
        let lattice = Particles::lattice(n, n, dx, Vec2::new(0.0, 0.0));
        let pos: Vec<Vec2> = lattice
            .pos
            .iter()
            .map(|p| {
                let jitter = Vec2::new((37.0 * p.y).sin(), (23.0 * p.x).cos());
                Vec2::new(p.x, p.y.max(0.3 * dx)) + jitter * (0.15 * dx)
            })
            .collect();
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, false],
        };
        let wall = Boundary {
            name: "floor".into(),
            point: Vec2::new(0.0, 0.0),
            normal: Vec2::new(0.0, -1.0),
            condition: WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
            weight: 1.0,
            circle: None,
        };
        let walls = vec![wall];
        let kernel = CubicSpline::new(1.7 * dx);
        let method = ImageMethod::Mirror;
        let conf = Neighbourhood::new(pos.clone(), &domain, &walls, &method, &kernel, dx * dx);
        let shift: Vec<Vec2> = pos.iter().map(|p| Vec2::new(0.3, 0.7) * p.y).collect();
        let rate = volume_rate(&conf, (&walls, Operators::Corrected), &shift, 0.0);
        let worst = rate.iter().map(|r| (r - 0.7).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-10, "div du off by {worst:e}");
    }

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

    /// A volume whose rate is `D(t) = cos t` has `V = V_0 exp(sin t)`: the Adams–Bashforth
    /// volumes of (A.7) converge to it at second order, the first step's `D^n` alone
    /// included, and stay positive for any rate.
    #[test]
    fn transported_volumes_are_second_order_in_time() {
        let error = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let (mut v, mut before) = (vec![2.0], Vec::new());
            for k in 0..steps {
                let now = vec![(k as f64 * dt).cos()];
                let last = if before.is_empty() { 0.0 } else { dt };
                v = transported_volumes(&v, (&now, &before), dt, last);
                before = now;
            }
            (v[0] - 2.0 * 1f64.sin().exp()).abs()
        };
        let e = [error(20), error(40), error(80)];
        let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
        assert!(
            orders.iter().all(|o| (1.9..2.2).contains(o)),
            "{e:?} {orders:?}"
        );
        let shrunk = transported_volumes(&[1.0], (&[-1e3], &[]), 0.1, 0.0);
        assert!(shrunk[0] > 0.0);
    }
}
