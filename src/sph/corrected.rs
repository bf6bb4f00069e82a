//! Consistent SPH operators (an option beyond METHOD.md §4, `kernel.operators = "corrected"`):
//! exact for linear fields (gradient, divergence) and for quadratic fields (Laplacian) on any
//! particle arrangement, so that their error does not depend on how regular the lattice is.
//!
//! - Gradient and divergence: the kernel-gradient correction of Bonet & Lok, Comput. Methods
//!   Appl. Mech. Engrg. 180 (1999) 97: `grad f_i = L_i sum_j V_j (f_j - f_i) F_ij x_ij` with
//!   `L_i = (-sum_j V_j F_ij x_ij x_ij^T)^{-1}` (the identity times `1/M(k)` on a lattice).
//! - Laplacian: the weighted least-squares Taylor fit of the generalized finite-difference
//!   method (Liszka & Orkisz, Comput. Struct. 11 (1980) 83): `f_j - f_i` fitted by
//!   `g . d + d^T H d / 2` over the neighbours (`d = x_j - x_i`) with weights `-V_j F_ij`, and
//!   `lap f_i = tr H = sum_j c_ij (f_j - f_i)`. Exact for quadratics whenever the neighbours span
//!   the five monomials (at least five, not on one conic).
//!
//! Neighbours include the images, so the walls' conditions enter as for the standard operators.

use crate::boundary::images::Extended;
use crate::geometry::vec2::{Mat2, Vec2};
use crate::sph::neighbours::{NeighbourList, Row};
use rayon::prelude::*;

/// `L_i` of every particle (symmetric 2 x 2).
pub fn gradient_corrections(list: &NeighbourList) -> Vec<Mat2> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let b = list.row(i).iter().fold([[0.0; 2]; 2], |mut b, p| {
                let w = -p.v * p.f;
                for (r, row) in b.iter_mut().enumerate() {
                    for (c, e) in row.iter_mut().enumerate() {
                        *e += w * p.xij[r] * p.xij[c];
                    }
                }
                b
            });
            bounded_inverse(b)
        })
        .collect()
}

/// Smallest eigenvalue kept in `L_i^{-1}`: `MOMENT_FLOOR` times the largest, and at least
/// `MOMENT_FLOOR` (a full support has both near 1).
const MOMENT_FLOOR: f64 = 0.1;

/// The inverse of the symmetric moment matrix `b` with its eigenvalues raised to the floor:
/// where the neighbours nearly lie on a line (a thin jet, a lone particle off a free surface)
/// the correction stays bounded instead of dividing by a vanishing determinant. Full and half
/// supports (walls with images, a flat surface) are far above the floor: unchanged there.
pub(crate) fn bounded_inverse(b: Mat2) -> Mat2 {
    let (a, c, d) = (b[0][0], b[0][1], b[1][1]);
    let mean = 0.5 * (a + d);
    let radius = (0.25 * (a - d) * (a - d) + c * c).sqrt();
    let (big, small) = (mean + radius, mean - radius);
    let floor = (MOMENT_FLOOR * big).max(MOMENT_FLOOR);
    if small >= floor {
        let det = a * d - c * c;
        return [[d / det, -c / det], [-c / det, a / det]];
    }
    // eigenvectors: (c, big - a) for `big` (or the x axis when b is diagonal)
    let v = if c.abs() > 1e-300 {
        let (x, y) = (c, big - a);
        let n = x.hypot(y);
        [x / n, y / n]
    } else if a >= d {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let (inv_big, inv_small) = (1.0 / big.max(floor), 1.0 / small.max(floor));
    let w = [-v[1], v[0]];
    let e = |r: usize, k: usize| inv_big * v[r] * v[k] + inv_small * w[r] * w[k];
    [[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]
}

pub(crate) fn apply(l: &Mat2, v: Vec2) -> Vec2 {
    Vec2::new(l[0][0] * v.x + l[0][1] * v.y, l[1][0] * v.x + l[1][1] * v.y)
}

/// The difference-form gradient sum `sum_j V_j (f_j - f_i) F_ij x_ij` of particle `i`
/// (uncorrected: the lattice moment times the gradient on a lattice).
pub fn difference_gradient(list: &NeighbourList, i: usize, f: &Extended) -> Vec2 {
    let fi = f.real[i];
    list.row(i).iter().fold(Vec2::ZERO, |g, p| {
        let s = p.v * (f.at(p.j as usize) - fi) * p.f;
        g + p.xij * s
    })
}

/// Corrected gradient `L_i sum_j V_j (f_j - f_i) F_ij x_ij`.
pub fn gradient(list: &NeighbourList, l: &[Mat2], f: Extended) -> Vec<Vec2> {
    (0..list.len())
        .into_par_iter()
        .map(|i| apply(&l[i], difference_gradient(list, i, &f)))
        .collect()
}

/// Corrected divergence `sum_j V_j F_ij (u_j - u_i) . (L_i x_ij)`.
pub fn divergence(list: &NeighbourList, l: &[Mat2], ux: Extended, uy: Extended) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let (ui, vi) = (ux.real[i], uy.real[i]);
            list.row(i)
                .iter()
                .map(|p| {
                    let j = p.j as usize;
                    let e = apply(&l[i], p.xij);
                    p.v * p.f * ((ux.at(j) - ui) * e.x + (uy.at(j) - vi) * e.y)
                })
                .sum()
        })
        .collect()
}

/// The Laplacian coefficients `c_ij` of every pair, in neighbour-list order:
/// `lap f_i = sum_j c_ij (f_j - f_i)`, exact for quadratic `f`. `h` scales the fit.
pub fn laplacian_coefficients(list: &NeighbourList, h: f64) -> Vec<f64> {
    // written in place, row by row (no vector per row, no concatenation)
    let mut out = vec![0.0; list.n_pairs()];
    let mut rows: Vec<&mut [f64]> = Vec::with_capacity(list.len());
    let mut rest = out.as_mut_slice();
    for i in 0..list.len() {
        let (row, tail) = rest.split_at_mut(list.row(i).len());
        rows.push(row);
        rest = tail;
    }
    rows.into_par_iter()
        .enumerate()
        .for_each(|(i, out)| row_laplacian_coefficients(list.row(i), h, out));
    out
}

/// [`laplacian_coefficients`] of one row, into `out`.
fn row_laplacian_coefficients(row: Row, h: f64, out: &mut [f64]) {
    let monomials = |xij: Vec2| {
        let (x, y) = (-xij.x / h, -xij.y / h);
        [x, y, 0.5 * x * x, x * y, 0.5 * y * y]
    };
    let mut m = [[0.0; 5]; 5];
    for p in row {
        let (w, q) = (-p.v * p.f, monomials(p.xij));
        for (r, mr) in m.iter_mut().enumerate() {
            for (c, e) in mr.iter_mut().enumerate() {
                *e += w * q[r] * q[c];
            }
        }
    }
    // tr H = a_2 + a_4 in scaled coordinates: q = M^{-1} (e_2 + e_4); where the
    // neighbours do not span the five monomials (a thin jet, a lone particle) the
    // Shepard-normalised standard coefficients -2 V F / sum V W stand in
    let Some(t) = solve5(m, [0.0, 0.0, 1.0, 0.0, 1.0]) else {
        out.copy_from_slice(&shepard_coefficients(row, h));
        return;
    };
    for (o, p) in out.iter_mut().zip(row) {
        let q = monomials(p.xij);
        let dot: f64 = t.iter().zip(q).map(|(a, b)| a * b).sum();
        *o = -p.v * p.f * dot / (h * h);
    }
}

/// Corrected Laplacian from its coefficients.
pub fn laplacian(list: &NeighbourList, coefficients: &[f64], f: Extended) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let (start, fi) = (list.row_start(i), f.real[i]);
            let c = &coefficients[start..start + list.row(i).len()];
            list.row(i)
                .iter()
                .zip(c)
                .map(|(p, c)| c * (f.at(p.j as usize) - fi))
                .sum()
        })
        .collect()
}

/// The standard Laplacian coefficients `-2 V_j F_ij` divided by the kernel sum (own term
/// included) of a row.
fn shepard_coefficients(row: Row, h: f64) -> Vec<f64> {
    let kernel = crate::sph::kernel::CubicSpline::new(h);
    // the particle's own volume: the fluid neighbours' (images may carry less)
    let own = row.iter().map(|p| p.v).fold(0.0, f64::max) * kernel.w(0.0);
    let sum: f64 = own
        + row
            .iter()
            .map(|p| p.v * kernel.w(p.xij.x.hypot(p.xij.y)))
            .sum::<f64>();
    row.iter().map(|p| -2.0 * p.v * p.f / sum).collect()
}

/// A pivot below this fraction of the largest diagonal entry makes the fit singular.
const SINGULAR_PIVOT: f64 = 1e-6;

/// Solves the 5 x 5 system `m x = b` by Gaussian elimination with partial pivoting; `None`
/// when it is (nearly) singular.
fn solve5(mut m: [[f64; 5]; 5], mut b: [f64; 5]) -> Option<[f64; 5]> {
    let scale = (0..5).map(|k| m[k][k].abs()).fold(0.0, f64::max);
    for k in 0..5 {
        let p = (k..5)
            .max_by(|&a, &c| m[a][k].abs().total_cmp(&m[c][k].abs()))
            .expect("rows left");
        if m[p][k].abs() <= SINGULAR_PIVOT * scale {
            return None;
        }
        m.swap(k, p);
        b.swap(k, p);
        let pivot_row = m[k];
        for r in k + 1..5 {
            let f = m[r][k] / pivot_row[k];
            for (e, pk) in m[r][k..].iter_mut().zip(&pivot_row[k..]) {
                *e -= f * pk;
            }
            b[r] -= f * b[k];
        }
    }
    let mut x = [0.0; 5];
    for k in (0..5).rev() {
        let s: f64 = (k + 1..5).map(|c| m[k][c] * x[c]).sum();
        x[k] = (b[k] - s) / m[k][k];
    }
    Some(x)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::boundary::images::{ImageValues, Images};
    use crate::geometry::domain::Domain;
    use crate::sph::kernel::CubicSpline;
    use crate::sph::neighbours::CellList;

    /// A 20 x 20 lattice on the unit square, each particle moved by up to 0.3 dx (fixed seed),
    /// not periodic: the particles away from the edges have full supports.
    pub(crate) fn perturbed(seed: u64, k: f64) -> (Vec<Vec2>, NeighbourList, f64) {
        let n = 20;
        let dx = 1.0 / n as f64;
        let mut state = seed;
        let mut rand = || {
            // xorshift64*: a fixed, reproducible sequence in [-1, 1)
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let pos: Vec<Vec2> = (0..n * n)
            .map(|m| {
                let (i, j) = ((m % n) as f64, (m / n) as f64);
                let x = (i + 0.5 + 0.3 * rand()) * dx;
                Vec2::new(x, (j + 0.5 + 0.3 * rand()) * dx)
            })
            .collect();
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [false; 2],
        };
        let kernel = CubicSpline::new(k * dx);
        let cells = CellList::new(pos.clone(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, pos.len(), &kernel, |_| dx * dx);
        (pos, list, k * dx)
    }

    pub(crate) fn interior(p: &Vec2, h: f64) -> bool {
        (0..2).all(|a| p[a] > 2.0 * h + 0.05 && p[a] < 1.0 - 2.0 * h - 0.05)
    }

    #[test]
    fn exact_for_linear_and_quadratic_fields_on_disordered_particles() {
        let none = (Images::default(), ImageValues::default());
        for (seed, k) in [(7, 1.5), (11, 2.0), (13, 1.3)] {
            let (pos, list, h) = perturbed(seed, k);
            let l = gradient_corrections(&list);
            let c = laplacian_coefficients(&list, h);
            let lin: Vec<f64> = pos.iter().map(|p| 3.0 * p.x - 2.0 * p.y + 0.5).collect();
            let quad: Vec<f64> = pos
                .iter()
                .map(|p| 1.5 * p.x * p.x - 0.7 * p.x * p.y + 2.0 * p.y * p.y + p.x)
                .collect();
            let vy: Vec<f64> = pos.iter().map(|p| p.x + 4.0 * p.y).collect();
            fn e<'a>(f: &'a [f64], none: &'a (Images, ImageValues)) -> Extended<'a> {
                Extended {
                    real: f,
                    images: &none.0,
                    values: &none.1,
                }
            }
            let g = gradient(&list, &l, e(&lin, &none));
            let d = divergence(&list, &l, e(&lin, &none), e(&vy, &none));
            let lap = laplacian(&list, &c, e(&quad, &none));
            let mut checked = 0;
            for (i, p) in pos.iter().enumerate().filter(|(_, p)| interior(p, h)) {
                assert!(
                    (g[i].x - 3.0).abs() < 1e-10 && (g[i].y + 2.0).abs() < 1e-10,
                    "{:?}",
                    g[i]
                );
                // div (3x - 2y + 0.5, x + 4y) = 3 + 4
                assert!((d[i] - 7.0).abs() < 1e-10, "{}", d[i]);
                // lap = 2 (1.5) + 2 (2.0)
                assert!(
                    (lap[i] - 7.0).abs() < 1e-8,
                    "seed {seed} k {k} at {p:?}: {}",
                    lap[i]
                );
                checked += 1;
            }
            assert!(checked > 20, "{checked} interior particles");
            // the standard operators of METHOD.md §4 fail the same checks on these particles
            let gs = crate::sph::operators::gradient(&list, e(&lin, &none));
            let ls = crate::sph::operators::laplacian(&list, e(&quad, &none));
            let (worst_g, worst_l) = pos
                .iter()
                .enumerate()
                .filter(|(_, p)| interior(p, h))
                .fold((0.0f64, 0.0f64), |(a, b), (i, _)| {
                    (a.max((gs[i].x - 3.0).abs()), b.max((ls[i] - 7.0).abs()))
                });
            eprintln!("standard operators, seed {seed}, k {k}: gradient {worst_g:.3}, Laplacian {worst_l:.3}");
            assert!(
                worst_g > 0.1 && worst_l > 0.1,
                "standard: {worst_g} {worst_l}"
            );
        }
    }

    /// On the regular lattice the corrected gradient is the standard one divided by `M(k)`.
    #[test]
    fn on_a_lattice_the_correction_is_one_over_the_moment() {
        let (_, list, _) = perturbed(1, 1.5);
        let l = gradient_corrections(&list);
        assert!(l.iter().all(|m| m[0][0].is_finite() && m[0][0] > 0.0));
        let (pos, list, _) = {
            let n = 20;
            let dx = 1.0 / n as f64;
            let pos: Vec<Vec2> = (0..n * n)
                .map(|m| Vec2::new(((m % n) as f64 + 0.5) * dx, ((m / n) as f64 + 0.5) * dx))
                .collect();
            let domain = Domain {
                lo: Vec2::ZERO,
                hi: Vec2::new(1.0, 1.0),
                periodic: [true; 2],
            };
            let kernel = CubicSpline::new(1.52 * dx);
            let cells = CellList::new(pos.clone(), &domain, kernel.support());
            let list = NeighbourList::build(&cells, pos.len(), &kernel, |_| dx * dx);
            (pos, list, 0.0)
        };
        let l = gradient_corrections(&list);
        // M(1.52) from scripts/lattice_sums.py
        let m = 1.0037343586879737;
        assert!((l[0][0][0] - 1.0 / m).abs() < 1e-12 && l[0][0][1].abs() < 1e-12);
        assert_eq!(pos.len(), l.len());
    }

    /// Well-spread moments are inverted exactly; a moment matrix of neighbours on one line
    /// (eigenvalues 1 and 0) keeps its large direction and caps the small one at the floor.
    #[test]
    fn the_moment_inverse_is_exact_when_spread_and_bounded_when_collinear() {
        let b = [[1.2, 0.3], [0.3, 0.8]];
        let l = bounded_inverse(b);
        let det = 1.2 * 0.8 - 0.09;
        assert!((l[0][0] - 0.8 / det).abs() < 1e-14 && (l[0][1] + 0.3 / det).abs() < 1e-14);
        // neighbours along the direction (1, 1) / sqrt 2 only
        let l = bounded_inverse([[0.5, 0.5], [0.5, 0.5]]);
        let along = [l[0][0] + l[0][1], l[1][0] + l[1][1]];
        assert!((along[0] - 1.0).abs() < 1e-12 && (along[1] - 1.0).abs() < 1e-12);
        let across = [l[0][0] - l[0][1], l[1][0] - l[1][1]];
        assert!((across[0] - 1.0 / MOMENT_FLOOR).abs() < 1e-9, "{across:?}");
    }

    /// Neighbours on one line cannot fit a quadratic in two dimensions: the fit is singular
    /// and the Shepard-normalised standard coefficients stand in.
    #[test]
    fn a_singular_fit_falls_back_to_normalised_standard_coefficients() {
        let h = 0.15;
        let kernel = CubicSpline::new(h);
        let pos = [[0.5, 0.5], [0.55, 0.5], [0.45, 0.5], [0.6, 0.5], [0.4, 0.5]].map(Vec2::from);
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(1.0, 1.0),
            periodic: [false, false],
        };
        let cells = CellList::new(pos.to_vec(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, 1, &kernel, |_| 0.01);
        let row = list.row(0).to_vec();
        assert_eq!(row.len(), 4);
        let c = laplacian_coefficients(&list, h);
        let others: f64 = row.iter().map(|p| 0.01 * kernel.w(p.xij.x.abs())).sum();
        let sum = 0.01 * kernel.w(0.0) + others;
        for (ci, p) in c.iter().zip(&row) {
            assert!(
                (ci + 2.0 * p.v * p.f / sum).abs() < 1e-9 * ci.abs(),
                "{ci} {p:?}"
            );
        }
    }
}
