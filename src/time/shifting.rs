//! Particle shifting (an option beyond METHOD.md): Fickian shifting after each step to keep the
//! particle distribution regular where the flow stretches it, with the fields carried to the
//! shifted positions by a first-order Taylor expansion.
//!
//! Lind, Xu, Stansby & Rogers, J. Comput. Phys. 231 (2012) 1499: `dr_i = -D grad C_i`, with
//! the concentration gradient `grad C_i = sum_j V_j (1 + R (W_ij / W(dx))^n) grad W_ij`
//! (`R = 0.2`, `n = 4` keep pairs from clumping); the diffusion coefficient `D = A h |u| dt` of
//! Skillen, Lind, Stansby & Rogers, Comput. Methods Appl. Mech. Engrg. 265 (2013) 163, so the
//! shift per unit time stays bounded as `dt -> 0`: `|u|` the largest speed of the fluid
//! (default) or each particle's own `|u_i|` (`particles.shifting_speed = "local"`, Skillen et
//! al.'s own choice). Each shift is capped at `0.2 dx`. Fields
//! follow as `f_i + dr_i . grad f_i` with the difference-form gradient
//! `sum_j V_j (f_j - f_i) F_ij x_ij` (images included).

use crate::boundary::images::Extended;
use crate::boundary::tangents::ImageMethod;
use crate::geometry::vec2::Vec2;
use crate::sph::corrected::difference_gradient;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::NeighbourList;
use rayon::prelude::*;

/// Settings of the shifting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftParams {
    /// `A` in `D = A h |u| dt`.
    pub coefficient: f64,
    /// Next to walls with markers, a shift may bring a particle no closer than this many `dx`
    /// to the wall (`particles.shifting_wall_gap`); `None`: no shift towards a wall at all
    /// within the kernel support of it.
    pub wall_gap: Option<f64>,
    /// `|u|` in `D`: each particle's own speed (`true`) or the fluid's largest.
    pub local_speed: bool,
}

/// Tensile-correction factor `R` of Lind et al.
const TENSILE_R: f64 = 0.2;
/// Its exponent `n`.
const TENSILE_N: i32 = 4;
/// Largest shift in one step, in units of `dx`.
const MAX_SHIFT: f64 = 0.2;

/// The shift `dr_i` of every fluid particle of `list`, whose velocities are `vel`. The
/// concentration counts particles: each neighbour's volume in `list` times `scale(j)`, which
/// brings transported volumes (docs/eulerian.md (A.7)) back to the uniform one.
pub fn shifts(
    list: &NeighbourList,
    kernel: &CubicSpline,
    (dx, dt): (f64, f64),
    vel: &[Vec2],
    params: ShiftParams,
    scale: &(dyn Fn(usize) -> f64 + Sync),
) -> Vec<Vec2> {
    shifts_at_speed(list, kernel, (dx, dt), (vel, max_speed(vel)), params, scale)
}

/// The largest `|u|` of `vel`.
pub fn max_speed(vel: &[Vec2]) -> f64 {
    vel.iter().fold(0.0f64, |m, u| m.max(u.x.hypot(u.y)))
}

/// [`shifts`] with the largest speed `umax` given (on a rank: over all ranks' particles).
pub fn shifts_at_speed(
    list: &NeighbourList,
    kernel: &CubicSpline,
    (dx, dt): (f64, f64),
    (vel, umax): (&[Vec2], f64),
    params: ShiftParams,
    scale: &(dyn Fn(usize) -> f64 + Sync),
) -> Vec<Vec2> {
    let w_dx = kernel.w(dx);
    let h = kernel.h();
    let speed = |i: usize| match params.local_speed {
        true => vel[i].x.hypot(vel[i].y),
        false => umax,
    };
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let d = params.coefficient * h * speed(i) * dt;
            let grad_c = list.row(i).iter().fold(Vec2::ZERO, |g, p| {
                let r = p.xij.x.hypot(p.xij.y);
                let tensile = 1.0 + TENSILE_R * (kernel.w(r) / w_dx).powi(TENSILE_N);
                let s = p.v * scale(p.j as usize) * tensile * p.f;
                g + p.xij * s
            });
            let dr = grad_c * -d;
            let len = dr.x.hypot(dr.y);
            let cap = MAX_SHIFT * dx;
            if len > cap {
                dr * cap / len
            } else {
                dr
            }
        })
        .collect()
}

/// No shift through a wall with markers: the part of each `dr_i` (at `pos_i`) towards the
/// nearest marker's wall only down to `wall_gap` dx from it (by default not at all within the
/// kernel support `reach` of it). Nothing to do with mirror images.
pub fn limit_at_walls(
    images: &ImageMethod,
    params: ShiftParams,
    (dx, reach): (f64, f64),
    pos: &[Vec2],
    dr: &mut [Vec2],
) {
    let ImageMethod::Tangents(walls) = images else {
        return;
    };
    let keep = params.wall_gap.map_or(reach, |g| g * dx);
    for (d, p) in dr.iter_mut().zip(pos) {
        *d = walls.tangential_shift(*p, *d, reach, keep);
    }
}

/// `f_i + dr_i . grad f_i` with the difference-form gradient.
pub fn carry(list: &NeighbourList, f: Extended, dr: &[Vec2]) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let g = difference_gradient(list, i, &f);
            f.real[i] + dr[i].x * g.x + dr[i].y * g.y
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::images::{ImageValues, Images};
    use crate::geometry::domain::Domain;
    use crate::sph::neighbours::CellList;

    fn periodic_list(pos: Vec<Vec2>, kernel: &CubicSpline, v: f64) -> NeighbourList {
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, true],
        };
        let n = pos.len();
        let cells = CellList::new(pos, &domain, kernel.support());
        NeighbourList::build(&cells, n, kernel, |_| v)
    }

    /// The 20 x 20 lattice of the unit square, `dx = 1/20`, `h = 2 dx`.
    fn unit_lattice() -> (usize, f64, CubicSpline, Vec<Vec2>) {
        let n = 20;
        let dx = 1.0 / n as f64;
        let pos = (0..n * n)
            .map(|m| Vec2::new(((m % n) as f64 + 0.5) * dx, ((m / n) as f64 + 0.5) * dx))
            .collect();
        (n, dx, CubicSpline::new(2.0 * dx), pos)
    }

    /// `D = A h |u| dt` with the fluid's largest speed, or with each particle's own
    /// (`local_speed`): a displaced particle at rest is shifted by the first and not by the
    /// second, one at half the largest speed by exactly half as much.
    #[test]
    fn the_local_speed_scales_each_particles_shift() {
        let (n, dx, kernel, mut pos) = unit_lattice();
        let (resting, slow) = (210, 95);
        pos[resting].x += 0.3 * dx;
        pos[slow].y += 0.2 * dx;
        let mut vel = vec![Vec2::new(1.0, 0.0); n * n];
        vel[resting] = Vec2::ZERO;
        vel[slow] = Vec2::new(0.3, 0.4);
        let list = periodic_list(pos, &kernel, dx * dx);
        let dr = |local_speed| {
            let params = ShiftParams {
                coefficient: 2.0,
                wall_gap: None,
                local_speed,
            };
            shifts(&list, &kernel, (dx, 0.01), &vel, params, &|_| 1.0)
        };
        let (largest, local) = (dr(false), dr(true));
        assert!(largest[resting].x < 0.0, "{:?}", largest[resting]);
        assert_eq!(local[resting], Vec2::ZERO);
        let half = largest[slow] * 0.5 - local[slow];
        assert!(half.x.hypot(half.y) < 1e-15 * dx, "{half:?}");
        assert!(local[slow].y < 0.0);
    }

    /// On the regular lattice nothing moves; a particle pushed towards a neighbour is pushed
    /// back; a linear field is carried exactly (up to the lattice moment).
    #[test]
    fn lattice_is_a_fixed_point_and_a_linear_field_is_carried() {
        let (n, dx, kernel, mut pos) = unit_lattice();
        let vel = vec![Vec2::new(1.0, 0.0); n * n];
        let params = ShiftParams {
            coefficient: 2.0,
            wall_gap: None,
            local_speed: false,
        };
        let list = periodic_list(pos.clone(), &kernel, dx * dx);
        let dr = shifts(&list, &kernel, (dx, 0.01), &vel, params, &|_| 1.0);
        assert!(dr.iter().all(|d| d.x.hypot(d.y) < 1e-15));
        let moved = 210; // pushed by 0.3 dx towards its right neighbour
        pos[moved].x += 0.3 * dx;
        let list = periodic_list(pos.clone(), &kernel, dx * dx);
        let dr = shifts(&list, &kernel, (dx, 0.01), &vel, params, &|_| 1.0);
        assert!(
            dr[moved].x < 0.0 && dr[moved].y.abs() < 1e-12,
            "{:?}",
            dr[moved]
        );
        // f = y on particles away from the moved one: carried by dr . (0, M)
        let f: Vec<f64> = pos.iter().map(|p| p.y).collect();
        let (images, values) = (Images::default(), ImageValues::default());
        let ext = Extended {
            real: &f,
            images: &images,
            values: &values,
        };
        let shift = vec![Vec2::new(0.0, 0.1 * dx); n * n];
        let carried = carry(&list, ext, &shift);
        let i = 5 * n + 5;
        // interior of the periodic box: y_j - y_i wraps for j across y = 0, so pick row 5
        let m = -list
            .row(i)
            .iter()
            .map(|p| p.v * p.f * p.xij.y * p.xij.y)
            .sum::<f64>();
        assert!((carried[i] - (f[i] + 0.1 * dx * m)).abs() < 1e-14);
    }
}
