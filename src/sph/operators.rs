//! The SPH operators of METHOD.md §4, on the neighbour list with images folded in.

use crate::boundary::images::Extended;
use crate::geometry::cells::Candidates;
use crate::geometry::vec2::Vec2;
use crate::linalg::csr::ROWS_PER_TASK;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{CellList, NeighbourList};
use rayon::prelude::*;

/// The margin of the kept candidates of [`interpolate`], in supports: a trial point that moves
/// less than half of it from where they were found reads them instead of scanning its cells.
pub const CACHE_MARGIN: f64 = 0.25;

/// `[grad phi]_i = sum_j V_j (phi_i + phi_j) F_ij x_ij`.
pub fn gradient(list: &NeighbourList, phi: Extended) -> Vec<Vec2> {
    (0..list.len())
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .map(|i| {
            let pi = phi.real[i];
            list.row(i).iter().fold(Vec2::ZERO, |g, p| {
                let s = p.v * (pi + phi.at(p.j as usize)) * p.f;
                g + p.xij * s
            })
        })
        .collect()
}

/// `[div u]_i = sum_j V_j (u_i + u_j) . x_ij F_ij`.
pub fn divergence(list: &NeighbourList, ux: Extended, uy: Extended) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .map(|i| {
            let (ui, vi) = (ux.real[i], uy.real[i]);
            list.row(i)
                .iter()
                .map(|p| {
                    let j = p.j as usize;
                    p.v * p.f * ((ui + ux.at(j)) * p.xij.x + (vi + uy.at(j)) * p.xij.y)
                })
                .sum()
        })
        .collect()
}

/// `[lap f]_i = sum_j 2 V_j F_ij (f_i - f_j)`, for a scalar or one velocity component.
pub fn laplacian(list: &NeighbourList, f: Extended) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .map(|i| {
            let fi = f.real[i];
            list.row(i)
                .iter()
                .map(|p| 2.0 * p.v * p.f * (fi - f.at(p.j as usize)))
                .sum()
        })
        .collect()
}

/// `f(z) = sum_j V_j f_j W(z - x_j, h)` over the points of `cells` (fluid and images), the
/// candidates of the cell scan kept in `cache` for a nearby `z` (the same sum, bit for bit).
pub fn interpolate(
    cells: &CellList,
    kernel: &CubicSpline,
    volume: f64,
    z: Vec2,
    fields: &[Extended],
    out: &mut [f64],
    cache: &mut Candidates,
) {
    out.iter_mut().for_each(|o| *o = 0.0);
    let reach = (kernel.support(), CACHE_MARGIN * kernel.support());
    cells.for_each_below_within_cached(z, reach, usize::MAX, cache, |j, d| {
        let w = volume * kernel.w(d.norm());
        for (o, f) in out.iter_mut().zip(fields) {
            *o += w * f.at(j);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::images::{ImageValues, Images};
    use crate::geometry::domain::Domain;
    use crate::sph::particles::Particles;

    /// A periodic square lattice of `n x n` particles on the unit square.
    fn lattice(n: usize, k: f64) -> (Particles, NeighbourList, CubicSpline) {
        let dx = 1.0 / n as f64;
        let particles = Particles::lattice(n, n, dx, Vec2::new(0.0, 0.0));
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, true],
        };
        let kernel = CubicSpline::new(k * dx);
        let cells = CellList::new(particles.pos.clone(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, particles.len(), &kernel, |_| dx * dx);
        (particles, list, kernel)
    }

    /// The lattice moment `-sum_j V F_ij x_ij^2` (1 in the continuum), from its definition.
    fn moment(list: &NeighbourList) -> f64 {
        list.row(0)
            .iter()
            .map(|p| -p.v * p.f * p.xij.x * p.xij.x)
            .sum()
    }

    fn empty() -> (Images, ImageValues) {
        Default::default()
    }

    fn ext<'a>(f: &'a [f64], e: &'a (Images, ImageValues)) -> Extended<'a> {
        Extended {
            real: f,
            images: &e.0,
            values: &e.1,
        }
    }

    /// `M(k) = -sum_j F_j x_j^2` on the unit lattice, computed apart from this code by
    /// `scripts/lattice_sums.py`.
    const MOMENTS: [(f64, f64); 3] = [
        (1.2, 0.9907930613688712),
        (1.52, 1.0037343586879737),
        (2.0, 0.999100206588479),
    ];

    /// On a periodic lattice, a linear field's gradient is the lattice moment times the exact
    /// gradient, to round-off; the moment (from the neighbour list) is the lattice sum.
    #[test]
    fn gradient_of_linear_field() {
        let e = empty();
        for (k, oracle) in MOMENTS {
            let (parts, list, _) = lattice(40, k);
            let m = moment(&list);
            assert!(
                (m - oracle).abs() < 1e-12,
                "k = {k}: moment {m} vs {oracle}"
            );
            // periodic in both axes: use a field linear in the interior of the box
            let phi: Vec<f64> = parts.pos.iter().map(|p| 3.0 * p.x - 2.0 * p.y).collect();
            let g = gradient(&list, ext(&phi, &e));
            let margin = 2.0 * k / 40.0 + 1e-9;
            for (i, p) in parts.pos.iter().enumerate() {
                if (0..2).all(|a| p[a] > margin && p[a] < 1.0 - margin) {
                    assert!((g[i].x - 3.0 * m).abs() < 1e-11, "{:?}", g[i]);
                    assert!((g[i].y + 2.0 * m).abs() < 1e-11, "{:?}", g[i]);
                }
            }
        }
    }

    #[test]
    fn divergence_of_linear_field() {
        let e = empty();
        let (parts, list, _) = lattice(32, 1.52);
        let m = moment(&list);
        let ux: Vec<f64> = parts.pos.iter().map(|p| 2.0 * p.x + p.y).collect();
        let uy: Vec<f64> = parts.pos.iter().map(|p| p.x - 0.5 * p.y).collect();
        let d = divergence(&list, ext(&ux, &e), ext(&uy, &e));
        for (i, p) in parts.pos.iter().enumerate() {
            if (0..2).all(|a| p[a] > 0.1 && p[a] < 0.9) {
                // div u = 2 - 0.5, scaled by the moment
                assert!((d[i] - 1.5 * m).abs() < 1e-11);
            }
        }
    }

    /// A quadratic field's Laplacian is exact up to the same k-only lattice factor, for any dx.
    #[test]
    fn laplacian_of_quadratic_field() {
        let e = empty();
        for n in [20, 40] {
            let (parts, list, _) = lattice(n, 1.52);
            let m = moment(&list);
            let f: Vec<f64> = parts
                .pos
                .iter()
                .map(|p| p.x * p.x + 3.0 * p.y * p.y - p.x * p.y)
                .collect();
            let l = laplacian(&list, ext(&f, &e));
            for (i, p) in parts.pos.iter().enumerate() {
                if (0..2).all(|a| p[a] > 0.2 && p[a] < 0.8) {
                    // lap f = 2 + 6
                    assert!((l[i] - 8.0 * m).abs() < 1e-9, "n = {n}: {}", l[i]);
                }
            }
        }
    }

    #[test]
    fn interpolation_of_constant_is_the_kernel_sum() {
        let e = empty();
        let (parts, _, kernel) = lattice(20, 1.52);
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, true],
        };
        let cells = CellList::new(parts.pos.clone(), &domain, kernel.support());
        let ones = vec![1.0; parts.len()];
        let mut out = [0.0];
        interpolate(
            &cells,
            &kernel,
            0.0025,
            Vec2::new(0.5, 0.5),
            &[ext(&ones, &e)],
            &mut out,
            &mut Candidates::default(),
        );
        // half a spacing off the nodes in x and y: the lattice sum of scripts/lattice_sums.py
        assert!((out[0] - 0.9960712930985548).abs() < 1e-12, "{}", out[0]);
    }
}
