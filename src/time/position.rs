//! The implicit position update of METHOD.md §6: Broyden's method per particle.

use crate::boundary::images::Extended;
use crate::geometry::cells::Candidates;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::neighbourhood::Neighbourhood;
use rayon::prelude::*;

/// Settings of the per-particle Broyden solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BroydenParams {
    /// Stop when `|g_i(z)| <= tolerance * dx`.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
}

/// Result of the update: new positions and the largest Broyden iteration count.
#[derive(Debug, Clone)]
pub struct PositionUpdate {
    /// `x^{n,[k+1]}`, wrapped into the periodic box.
    pub pos: Vec<Vec2>,
    /// Largest number of Broyden iterations any particle needed.
    pub max_iterations: usize,
}

/// How `u^{n+1}(z)` is evaluated in `g_i(z)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PositionRule {
    /// METHOD.md §6 as written: the SPH interpolant `sum_j V u_j W(z - x_j)`. Its bias at the
    /// particle (kernel sum and smoothing, `eps = O(h^2) + O_k(1)`) enters the trapezoidal rule on
    /// one side only and leaves an `O(eps dt)` position error: first order in dt at fixed dx.
    #[default]
    Interpolated,
    /// The interpolant shifted by `u_i^{n+1} - u^{n+1}(x_i^{n,[k]})`, so that it equals the
    /// particle's own velocity at its current position: the update is then the trapezoidal rule
    /// on the particle's velocity, without that `O(eps dt)` term. Measured, not second order:
    /// on Poiseuille at N = 20 the position differences are 18 times smaller at dt = 5e-4, but
    /// what remains (about 3e-8) does not shrink with dt (the approximate projection on a
    /// moving lattice, `tests/flows/time_order.rs`); Taylor–Green with moving particles stays
    /// first order in time (`tests/flows/taylor_green.rs`, docs/taylor-green.md).
    Anchored,
}

/// Inputs of `g_i(z) = z - x^n_i - (dt/2) [u^n_i + u^{n+1,[k]}(z)]`.
pub struct Trajectory<'a> {
    /// Positions `x^n`.
    pub x_n: &'a [Vec2],
    /// Velocities `u^n`.
    pub u_n: &'a [Vec2],
    /// `u^{n+1,[k]}` by component, with its images, on configuration `conf`.
    pub u_next: [Extended<'a>; 2],
    /// The time step.
    pub dt: f64,
    /// How `u^{n+1,[k]}(z)` is evaluated.
    pub rule: PositionRule,
}

/// Solves `g_i(z) = 0` for every particle; returns the index of a particle that failed.
pub fn update_positions(
    conf: &Neighbourhood,
    domain: &Domain,
    traj: &Trajectory,
    dx: f64,
    params: BroydenParams,
) -> Result<PositionUpdate, usize> {
    let results: Vec<Result<(Vec2, usize), usize>> = (0..conf.n())
        .into_par_iter()
        .map_init(Candidates::default, |cache, i| {
            // the cell scan's candidates serve this particle's trial points, not the next's
            cache.forget();
            let cache = std::cell::RefCell::new(cache);
            let field = |z: Vec2| {
                let mut u = [0.0; 2];
                let cache = &mut **cache.borrow_mut();
                conf.interpolate(i, domain.wrap(z), &traj.u_next, &mut u, cache);
                Vec2::from(u)
            };
            // anchored: shift the interpolant so that it equals u_i^{n+1} at x_i^{n,[k]}
            let shift = match traj.rule {
                PositionRule::Interpolated => Vec2::ZERO,
                PositionRule::Anchored => {
                    let at = field(conf.pos[i]);
                    Vec2::new(traj.u_next[0].real[i], traj.u_next[1].real[i]) - at
                }
            };
            let g = |z: Vec2| {
                let u = field(z);
                let (x, un) = (traj.x_n[i], traj.u_n[i]);
                z - x - (un + u + shift) * (0.5 * traj.dt)
            };
            // start from the current approximation, unwrapped next to x^n
            let d = domain.min_image(conf.pos[i], traj.x_n[i]);
            let z0 = traj.x_n[i] + d;
            broyden(g, z0, params.tolerance * dx, params.max_iterations)
                .map(|(z, it)| (domain.wrap(z), it))
                .ok_or(i)
        })
        .collect();
    let mut pos = Vec::with_capacity(results.len());
    let mut max_iterations = 0;
    for r in results {
        let (z, it) = r?;
        pos.push(z);
        max_iterations = max_iterations.max(it);
    }
    Ok(PositionUpdate {
        pos,
        max_iterations,
    })
}

/// Broyden's ("good") method in 2D from `z`, with the identity as first Jacobian.
/// Returns the root and the iteration count, or `None` if it did not reach `tol`.
pub fn broyden(
    g: impl Fn(Vec2) -> Vec2,
    mut z: Vec2,
    tol: f64,
    max_iterations: usize,
) -> Option<(Vec2, usize)> {
    let mut j = [[1.0, 0.0], [0.0, 1.0]];
    let mut gz = g(z);
    for it in 0..=max_iterations {
        if gz.norm() <= tol {
            return Some((z, it));
        }
        if it == max_iterations || !gz.is_finite() {
            break;
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let dz = Vec2::new(
            -(j[1][1] * gz.x - j[0][1] * gz.y) / det,
            -(-j[1][0] * gz.x + j[0][0] * gz.y) / det,
        );
        z += dz;
        let g_new = g(z);
        let dg = g_new - gz;
        let dz2 = dz.norm_squared();
        if dz2 > 0.0 {
            for (r, row) in j.iter_mut().enumerate() {
                let resid = dg[r] - (row[0] * dz.x + row[1] * dz.y);
                row[0] += resid * dz.x / dz2;
                row[1] += resid * dz.y / dz2;
            }
        }
        gz = g_new;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broyden_solves_a_nonlinear_system() {
        // z - c - 0.1 (sin z_1, z_0^2) = 0
        let c = [0.3, -0.2];
        let g = |z: Vec2| Vec2::new(z.x - c[0] - 0.1 * z.y.sin(), z.y - c[1] - 0.1 * z.x * z.x);
        let (z, it) = broyden(g, Vec2::ZERO, 1e-14, 30).unwrap();
        let r = g(z);
        assert!(r.norm() <= 1e-14 && it < 15, "{it} iterations");
    }

    #[test]
    fn broyden_reports_failure() {
        // no real root
        let g = |z: Vec2| Vec2::new(z.x * z.x + 1.0, z.y);
        assert!(broyden(g, Vec2::new(0.5, 0.0), 1e-12, 20).is_none());
    }
}
