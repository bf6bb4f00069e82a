//! Fourth-order consistent operators (`kernel.operators = "quartic"`, an option beyond
//! METHOD.md §4): per particle, the weighted least-squares Taylor fit of `f_j - f_i` by the 14
//! monomials of degrees 1 to 4 in `d = x_j - x_i`,
//!
//! ```text
//! f_j - f_i ~ g . d + d^T H d / 2 + (cubic and quartic terms),   weights -V_j F_ij
//! ```
//!
//! gives per-pair coefficients of `grad f_i = g` and `lap f_i = tr H`, exact for polynomials of
//! degree 4 whenever the neighbours span the 14 monomials: the gradient's error is `O(h^4)`, the
//! Laplacian's `O(h^3)` (`O(h^4)` where the neighbours are symmetric about the particle, as on a
//! lattice). This is the generalized finite-difference fit of `sph::corrected`'s Laplacian
//! (Liszka & Orkisz 1980) carried to degree 4, as the high-order ISPH of Nasar et al. (2021,
//! J. Comput. Phys. 444:110563) builds its operators. A row whose neighbours do not span the
//! monomials (fewer than 14, or a degenerate spread) keeps the second-order corrected operators.
//! The lattice root `k = 1.547` gives about 28 neighbours, enough on a lattice.

use crate::boundary::images::Extended;
use crate::geometry::vec2::{Mat2, Vec2};
use crate::sph::corrected::apply;
use crate::sph::neighbours::NeighbourList;
use rayon::prelude::*;

/// The number of monomials of degrees 1 to 4 in two variables.
const TERMS: usize = 14;

/// A pivot below this fraction of the largest diagonal entry makes the fit singular.
const SINGULAR_PIVOT: f64 = 1e-10;

/// Per-pair coefficients in neighbour-list order: `grad f_i = sum_j (gx_ij, gy_ij) (f_j - f_i)`,
/// `lap f_i = sum_j lap_ij (f_j - f_i)`.
#[derive(Debug, Clone, Default)]
pub struct QuarticCoefficients {
    /// x-derivative coefficients.
    pub gx: Vec<f64>,
    /// y-derivative coefficients.
    pub gy: Vec<f64>,
    /// Laplacian coefficients.
    pub lap: Vec<f64>,
}

/// The monomials of `d / h`: `x, y, x^2/2, x y, y^2/2`, then degrees 3 and 4.
fn monomials(d: Vec2, h: f64) -> [f64; TERMS] {
    let (x, y) = (d.x / h, d.y / h);
    let (x2, y2) = (x * x, y * y);
    [
        x,
        y,
        0.5 * x2,
        x * y,
        0.5 * y2,
        x2 * x,
        x2 * y,
        x * y2,
        y2 * y,
        x2 * x2,
        x2 * x * y,
        x2 * y2,
        x * y2 * y,
        y2 * y2,
    ]
}

/// The coefficients of every row; rows that cannot be fitted take the second-order corrected
/// gradient (`l`, Bonet–Lok) and Laplacian (`laplacian`, per pair) instead.
pub fn coefficients(
    list: &NeighbourList,
    h: f64,
    l: &[Mat2],
    laplacian: &[f64],
) -> QuarticCoefficients {
    let rows: Vec<Vec<[f64; 3]>> = (0..list.len())
        .into_par_iter()
        .map(|i| {
            row_coefficients(list, i, h)
                .unwrap_or_else(|| second_order_row(list, i, &l[i], laplacian))
        })
        .collect();
    let mut c = QuarticCoefficients::default();
    for [gx, gy, lap] in rows.into_iter().flatten() {
        c.gx.push(gx);
        c.gy.push(gy);
        c.lap.push(lap);
    }
    c
}

/// The fit of row `i`: `(gx, gy, lap)` per pair, `None` when the moment matrix is singular.
fn row_coefficients(list: &NeighbourList, i: usize, h: f64) -> Option<Vec<[f64; 3]>> {
    let row = list.row(i);
    if row.len() < TERMS {
        return None;
    }
    let mut m = [[0.0; TERMS]; TERMS];
    for p in row {
        let (w, q) = (-p.v * p.f, monomials(-p.xij, h));
        for (r, mr) in m.iter_mut().enumerate() {
            for (c, e) in mr.iter_mut().enumerate() {
                *e += w * q[r] * q[c];
            }
        }
    }
    // the rows of M^{-1} that give g_x, g_y and tr H = a_2 + a_4 (M is symmetric)
    let mut rhs = [[0.0; TERMS]; 3];
    rhs[0][0] = 1.0;
    rhs[1][1] = 1.0;
    rhs[2][2] = 1.0;
    rhs[2][4] = 1.0;
    let t = solve(m, rhs)?;
    let coefficients = row
        .iter()
        .map(|p| {
            let (w, q) = (-p.v * p.f, monomials(-p.xij, h));
            let dot = |t: &[f64; TERMS]| t.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
            [
                w * dot(&t[0]) / h,
                w * dot(&t[1]) / h,
                w * dot(&t[2]) / (h * h),
            ]
        })
        .collect();
    Some(coefficients)
}

/// Row `i` with the second-order corrected operators in coefficient form.
fn second_order_row(list: &NeighbourList, i: usize, l: &Mat2, laplacian: &[f64]) -> Vec<[f64; 3]> {
    let start = list.row_start(i);
    list.row(i)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let g = apply(l, p.xij * (p.v * p.f));
            [g.x, g.y, laplacian[start + k]]
        })
        .collect()
}

/// Solves `m x = b` for the three right sides `b` by Gaussian elimination with partial
/// pivoting; `None` when `m` is (nearly) singular.
fn solve(mut m: [[f64; TERMS]; TERMS], b: [[f64; TERMS]; 3]) -> Option<[[f64; TERMS]; 3]> {
    let scale = (0..TERMS).map(|k| m[k][k].abs()).fold(0.0, f64::max);
    // columns of the right sides, eliminated alongside
    let mut x = [[0.0; 3]; TERMS];
    for (r, xr) in x.iter_mut().enumerate() {
        *xr = [b[0][r], b[1][r], b[2][r]];
    }
    for k in 0..TERMS {
        let p = (k..TERMS).max_by(|&a, &c| m[a][k].abs().total_cmp(&m[c][k].abs()))?;
        if m[p][k].abs() <= SINGULAR_PIVOT * scale {
            return None;
        }
        m.swap(k, p);
        x.swap(k, p);
        let (pivot_row, pivot_x) = (m[k], x[k]);
        for r in k + 1..TERMS {
            let f = m[r][k] / pivot_row[k];
            for (e, pk) in m[r][k..].iter_mut().zip(&pivot_row[k..]) {
                *e -= f * pk;
            }
            for (e, pk) in x[r].iter_mut().zip(&pivot_x) {
                *e -= f * pk;
            }
        }
    }
    for k in (0..TERMS).rev() {
        let (head, solved) = x.split_at_mut(k + 1);
        for (c, v) in head[k].iter_mut().enumerate() {
            let s: f64 = solved
                .iter()
                .zip(&m[k][k + 1..])
                .map(|(xj, a)| a * xj[c])
                .sum();
            *v = (*v - s) / m[k][k];
        }
    }
    Some([0, 1, 2].map(|c| x.map(|xr| xr[c])))
}

/// `sum_j c_ij (f_j - f_i)` per particle for per-pair coefficients `c`.
pub fn apply_coefficients(list: &NeighbourList, c: &[f64], f: &Extended) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let (start, fi) = (list.row_start(i), f.real[i]);
            list.row(i)
                .iter()
                .zip(&c[start..])
                .map(|(p, c)| c * (f.at(p.j as usize) - fi))
                .sum()
        })
        .collect()
}

/// `grad f` from the coefficients.
pub fn gradient(list: &NeighbourList, c: &QuarticCoefficients, f: Extended) -> Vec<Vec2> {
    let gx = apply_coefficients(list, &c.gx, &f);
    let gy = apply_coefficients(list, &c.gy, &f);
    gx.into_iter()
        .zip(gy)
        .map(|(a, b)| Vec2::new(a, b))
        .collect()
}

/// `div u` from the coefficients.
pub fn divergence(
    list: &NeighbourList,
    c: &QuarticCoefficients,
    ux: Extended,
    uy: Extended,
) -> Vec<f64> {
    let dx = apply_coefficients(list, &c.gx, &ux);
    let dy = apply_coefficients(list, &c.gy, &uy);
    dx.into_iter().zip(dy).map(|(a, b)| a + b).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::images::{ImageValues, Images};
    use crate::sph::corrected::tests::{interior, perturbed};
    use crate::sph::corrected::{gradient_corrections, laplacian_coefficients};

    /// `f` of degree 4 and its exact gradient and Laplacian.
    fn quartic_field(p: Vec2) -> (f64, Vec2, f64) {
        let (x, y) = (p.x, p.y);
        let f = x.powi(4) - 2.0 * x.powi(3) * y + 1.5 * x * x * y * y + x * y.powi(3)
            - 0.5 * y.powi(4)
            + x.powi(3)
            + 2.0 * y * y
            - x
            + 3.0 * y
            + 0.2;
        let fx =
            4.0 * x.powi(3) - 6.0 * x * x * y + 3.0 * x * y * y + y.powi(3) + 3.0 * x * x - 1.0;
        let fy =
            -2.0 * x.powi(3) + 3.0 * x * x * y + 3.0 * x * y * y - 2.0 * y.powi(3) + 4.0 * y + 3.0;
        let lap = 15.0 * x * x - 6.0 * x * y - 3.0 * y * y + 6.0 * x + 4.0;
        (f, Vec2::new(fx, fy), lap)
    }

    /// On disordered particles the fit reproduces the gradient and Laplacian of a polynomial of
    /// degree 4 to round-off; the second-order corrected Laplacian misses it by far more.
    #[test]
    fn exact_for_polynomials_of_degree_four_on_disordered_particles() {
        let none = (Images::default(), ImageValues::default());
        for (seed, k) in [(7, 1.5), (11, 2.0)] {
            let (pos, list, h) = perturbed(seed, k);
            let (l, lap2) = (
                gradient_corrections(&list),
                laplacian_coefficients(&list, h),
            );
            let c = coefficients(&list, h, &l, &lap2);
            let f: Vec<f64> = pos.iter().map(|p| quartic_field(*p).0).collect();
            let ext = Extended {
                real: &f,
                images: &none.0,
                values: &none.1,
            };
            let (g, lap) = (
                gradient(&list, &c, ext),
                apply_coefficients(&list, &c.lap, &ext),
            );
            let second = apply_coefficients(&list, &lap2, &ext);
            let (mut checked, mut worst_second) = (0, 0.0f64);
            for (i, p) in pos.iter().enumerate().filter(|(_, p)| interior(p, h)) {
                let (_, ge, le) = quartic_field(*p);
                let err = (g[i].x - ge.x).abs().max((g[i].y - ge.y).abs());
                assert!(
                    err < 1e-9,
                    "seed {seed} k {k} at {p:?}: gradient off by {err}"
                );
                assert!(
                    (lap[i] - le).abs() < 1e-7,
                    "seed {seed} k {k}: {} vs {le}",
                    lap[i]
                );
                worst_second = worst_second.max((second[i] - le).abs());
                checked += 1;
            }
            assert!(checked > 20, "{checked} interior particles");
            assert!(worst_second > 1e-3, "second order: {worst_second}");
        }
    }
}
