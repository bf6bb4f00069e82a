//! The advection term of Eulerian particles (docs/eulerian.md): `N(u) = (u . grad) u` with the
//! consistent gradient, eq. (E.2), and its Adams–Bashforth extrapolation to `t^{n+1/2}`,
//! eq. (E.3). Particles that do not move see the material derivative as
//! `du/dt + (u . grad) u`; the term enters the explicit side of (5.1).

use crate::boundary::conditions::Boundary;
use crate::boundary::images::Extended;
use crate::geometry::vec2::Vec2;
use crate::sph::corrected::{apply, bounded_inverse};
use crate::sph::neighbourhood::{Neighbourhood, Operators};
use crate::sph::neighbours::Pair;
use rayon::prelude::*;

/// Which gradient the advection term takes (`kernel.operators`, `kernel.wall_advection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AdvectionGradient {
    /// The operators: with `Quartic` the fourth-order gradient in the rows without images.
    pub ops: Operators,
    /// With `Quartic`: the fourth-order gradient also in the rows with wall images, corner
    /// images aside.
    pub at_walls: bool,
}

/// `N_i = (u_i . grad) u_i` (E.2): the Bonet–Lok corrected gradient of both velocity components
/// (exact for linear fields on any arrangement), with the walls' values of `u` in the images.
/// Corner images (two mirror reflections across walls that meet) are left out: where the walls' velocities differ at a
/// corner (a lid) the two orders of reflection give different values (`u + 2` and `u - 2` for a
/// unit lid). The rows that hold an image of a corner where the wall velocity jumps (the flow
/// is singular there) take the gradient over their upwind
/// neighbours only (`x_ij . u_i > 0`), first order and dissipative (E.4): with the central
/// gradient the cavity at Re = 1000 diverges from its lid corners before t = 1 at any dt
/// (docs/eulerian.md). The correction `L_i` is taken over the same neighbours.
/// `fields` are the two components of `u` seen through their wall values (the explicit side's
/// own, so that they are built once a step); `carrier` is the velocity that carries `u` past
/// the particles, `w` in `(w . grad) u`: `u` itself for Eulerian particles, `u - v = -du` for ALE
/// particles ((A.2)); upwind means upwind of it. With `kernel.operators = "quartic"` the rows
/// without images take the fourth-order gradient of `sph::quartic` instead, and with
/// `kernel.wall_advection = "quartic"` ([`AdvectionGradient::at_walls`]) so do the rows next to
/// the walls, images and all (corner rows aside). Neither choice is stable everywhere (measured,
/// docs/eulerian.md): with the Bonet–Lok gradient next to the walls, whose error is `h^2` times
/// the third derivatives, large in a boundary layer thinner than the support, DFG 2D-2
/// (Re = 100, `n = 10`) diverges at t = 13 from the particle next to the cylinder's front
/// stagnation point; with the fourth-order one the cavity at Re = 1000 (128 x 128) diverges at
/// step 485 next to its lid. `t` is the time of `u` (the walls' velocities are taken at it).
pub fn advection(
    conf: &Neighbourhood,
    (boundaries, t): (&[Boundary], f64),
    fields: &[Extended; 2],
    carrier: &[Vec2],
    gradient: AdvectionGradient,
) -> Vec<Vec2> {
    let (list, images, n) = (&conf.list, &conf.images, conf.n());
    let ops = gradient.ops;
    let quartic = (ops == Operators::Quartic).then(|| {
        let [gu, gv] = [0, 1].map(|c| conf.gradient(ops, fields[c]));
        (gu, gv)
    });
    // the rows (on a rank, its owned particles'; images are numbered from `n`, all points)
    (0..conf.n_rows())
        .into_par_iter()
        .map(|i| {
            if let Some((gu, gv)) = &quartic {
                // rows without images, or with `at_walls` every row but those holding a
                // corner image (two reflections: at a lid they give two values, and (E.4) may
                // upwind the row)
                let excluded = |p: &Pair| {
                    let j = p.j as usize;
                    j >= n && (!gradient.at_walls || images.at_corner(j - n, boundaries))
                };
                if !list.row(i).iter().any(|p| excluded(&p)) {
                    let u = carrier[i];
                    let (gx, gy) = (gu[i], gv[i]);
                    return Vec2::new(u.dot(gx), u.dot(gy));
                }
            }
            let mut moments = [[0.0; 2]; 2];
            let mut sums = [Vec2::ZERO; 2];
            // an image of a corner where the wall velocity jumps
            let singular = list.row(i).iter().any(|p| {
                let j = p.j as usize;
                j >= n && images.at_velocity_jump(j - n, boundaries, t)
            });
            let ui = carrier[i];
            let kept = list.row(i).iter().filter(|p| {
                let j = p.j as usize;
                let upwind = !singular || p.xij.dot(ui) > 0.0;
                (j < n || !images.at_corner(j - n, boundaries)) && upwind
            });
            for p in kept {
                let w = p.v * p.f;
                for (c, f) in fields.iter().enumerate() {
                    let df = w * (f.at(p.j as usize) - f.real[i]);
                    sums[c] += p.xij * df;
                }
                for (r, row) in moments.iter_mut().enumerate() {
                    for (k, e) in row.iter_mut().enumerate() {
                        *e -= w * p.xij[r] * p.xij[k];
                    }
                }
            }
            let l = bounded_inverse(moments);
            let u = carrier[i];
            let [gx, gy] = sums.map(|s| apply(&l, s));
            Vec2::new(u.dot(gx), u.dot(gy))
        })
        .collect()
}

/// `N^{n+1/2}` by (E.3): `(1 + w/2) N^n - (w/2) N^{n-1}`, `w = dt^n / dt^{n-1}` (second-order
/// Adams–Bashforth for steps of any length); `N^n` alone on the first step (one first-order
/// step: its `O(dt^2)` error does not change the global order).
pub fn extrapolated(now: &[Vec2], before: &[Vec2], dt: f64, dt_before: f64) -> Vec<Vec2> {
    if before.len() != now.len() || dt_before <= 0.0 {
        return now.to_vec();
    }
    let w = dt / dt_before;
    let (a, b) = (1.0 + 0.5 * w, 0.5 * w);
    now.iter()
        .zip(before)
        .map(|(&n, &p)| n * a - p * b)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::tangents::ImageMethod;
    use crate::geometry::domain::Domain;
    use crate::sph::kernel::CubicSpline;

    /// For a linear velocity `u = G x + c` the consistent gradient is exact on any arrangement,
    /// so `N = (u . grad) u = G u` at every particle, edge rows and a disordered lattice too.
    #[test]
    fn advection_of_a_linear_field_is_exact_on_a_disordered_block() {
        let (nx, dx) = (12, 0.1);
        let pos: Vec<Vec2> = (0..nx * nx)
            .map(|k| {
                let wobble = 0.2 * dx * ((k * 7919 % 13) as f64 / 13.0 - 0.5);
                let (i, j) = ((k % nx) as f64, (k / nx) as f64);
                Vec2::new((i + 0.5) * dx + wobble, (j + 0.5) * dx - 0.7 * wobble)
            })
            .collect();
        let domain = Domain {
            lo: Vec2::new(-1.0, -1.0),
            hi: Vec2::new(2.0, 2.0),
            periodic: [false, false],
        };
        let kernel = CubicSpline::new(1.5 * dx);
        let conf = Neighbourhood::new(pos, &domain, &[], &ImageMethod::Mirror, &kernel, dx * dx);
        let g = [[0.3, -1.2], [0.7, -0.3]];
        let u = |x: &Vec2| {
            Vec2::new(
                g[0][0] * x.x + g[0][1] * x.y + 0.5,
                g[1][0] * x.x + g[1][1] * x.y - 0.25,
            )
        };
        let vel: Vec<Vec2> = conf.pos.iter().map(u).collect();
        let u = conf.velocity_with_walls(&[], &vel, 0.0);
        let fields = u.fields(&conf);
        let gradient = AdvectionGradient {
            ops: Operators::Corrected,
            at_walls: false,
        };
        let n = advection(&conf, (&[], 0.0), &fields, &vel, gradient);
        for (ni, ui) in n.iter().zip(&vel) {
            let exact = [
                g[0][0] * ui.x + g[0][1] * ui.y,
                g[1][0] * ui.x + g[1][1] * ui.y,
            ];
            assert!((ni.x - exact[0]).abs() < 1e-10 && (ni.y - exact[1]).abs() < 1e-10);
        }
    }

    /// Equal steps give the classical weights 3/2, -1/2; a first step (no history) is `N^n`.
    #[test]
    fn adams_bashforth_weights() {
        let now = [Vec2::new(2.0, -4.0)];
        let before = [Vec2::new(1.0, 2.0)];
        assert_eq!(
            extrapolated(&now, &before, 0.1, 0.1),
            [Vec2::new(2.5, -7.0)]
        );
        assert_eq!(extrapolated(&now, &[], 0.1, 0.0), now);
        // a step twice the last: (1 + 1) N^n - N^{n-1}, exact for N linear in t
        assert_eq!(
            extrapolated(&now, &before, 0.2, 0.1),
            [Vec2::new(3.0, -10.0)]
        );
    }
}
