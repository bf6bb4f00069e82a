//! Fields at arbitrary points (probes, wall markers): a kernel-weighted least-squares quadratic
//! fit over the fluid particles around the point, exact for quadratic fields on any arrangement
//! (so a value is second-order accurate and a gradient first-order, up to the field's own error).
//! Images are not used: a point on a wall sees only fluid, and a wall value can be imposed.

use crate::geometry::cells::CellList;
use crate::geometry::vec2::Vec2;
use crate::sph::kernel::CubicSpline;

/// `f(z + d) ~ c[0] + c[1] d_x + c[2] d_y + c[3] d_x^2 / 2 + c[4] d_x d_y + c[5] d_y^2 / 2`.
pub type Quadratic = [f64; 6];

/// The fluid particles (indices below `n` among `cells`' points) within the support of `z`,
/// with `x_j - z` and their weights `W`.
pub fn around(
    cells: &CellList,
    n: usize,
    kernel: &CubicSpline,
    z: Vec2,
) -> Vec<(usize, Vec2, f64)> {
    let mut out = Vec::new();
    cells.for_each_within(z, kernel.support(), |j, d| {
        if j < n {
            out.push((j, -d, kernel.w(d.norm())));
        }
    });
    out
}

fn basis(d: Vec2, h: f64) -> [f64; 6] {
    let (x, y) = (d.x / h, d.y / h);
    [1.0, x, y, 0.5 * x * x, x * y, 0.5 * y * y]
}

/// Fits `values` (one per fluid particle) around `z` from the points `near` (see [`around`]).
/// With `fixed = Some(v)` the value at `z` is imposed (a wall's Dirichlet value) and only the
/// derivatives are fitted. `None` when the points do not determine the fit.
pub fn fit(
    near: &[(usize, Vec2, f64)],
    h: f64,
    values: &[f64],
    fixed: Option<f64>,
) -> Option<Quadratic> {
    fit_all(near, h, &[values], fixed).map(|q| q[0])
}

/// [`fit`] of several fields on the same points at once: one least-squares matrix, eliminated
/// once with a right-hand side per field (each fit the same, bit for bit, as alone).
pub fn fit_all(
    near: &[(usize, Vec2, f64)],
    h: f64,
    fields: &[&[f64]],
    fixed: Option<f64>,
) -> Option<Vec<Quadratic>> {
    let first = usize::from(fixed.is_some());
    let m = 6 - first;
    // the augmented matrix, row by row: m columns of the matrix, then one per field
    let w = m + fields.len();
    let mut a = vec![0.0; m * w];
    for &(j, d, wj) in near {
        let b = basis(d, h);
        for r in 0..m {
            let row = &mut a[r * w..(r + 1) * w];
            for c in 0..m {
                row[c] += wj * b[first + r] * b[first + c];
            }
            for (k, values) in fields.iter().enumerate() {
                let f = values[j] - fixed.unwrap_or(0.0);
                row[m + k] += wj * b[first + r] * f;
            }
        }
    }
    let x = solve_dense(&mut a, m, w)?;
    let fitted = x.into_iter().map(|x| {
        let mut q = [0.0; 6];
        q[0] = fixed.unwrap_or(0.0);
        for (r, v) in x.into_iter().enumerate() {
            q[first + r] = v;
        }
        // back from the scaled basis (d / h) to physical derivatives
        q[1] /= h;
        q[2] /= h;
        for c in &mut q[3..] {
            *c /= h * h;
        }
        q
    });
    Some(fitted.collect())
}

/// Gaussian elimination with partial pivoting on the augmented matrix `a` (`m` rows of `w`
/// entries: `m` columns of the matrix then one per right-hand side): the solution of each
/// right-hand side.
fn solve_dense(a: &mut [f64], m: usize, w: usize) -> Option<Vec<Vec<f64>>> {
    let at = |a: &[f64], r: usize, c: usize| a[r * w + c];
    let scale = (0..m)
        .flat_map(|r| (0..m).map(move |c| (r, c)))
        .fold(0.0f64, |s, (r, c)| s.max(at(a, r, c).abs()));
    for col in 0..m {
        let piv = (col..m).max_by(|&x, &y| at(a, x, col).abs().total_cmp(&at(a, y, col).abs()))?;
        if at(a, piv, col).abs() <= 1e-12 * scale {
            return None;
        }
        if piv != col {
            for c in 0..w {
                a.swap(col * w + c, piv * w + c);
            }
        }
        let (head, tail) = a.split_at_mut((col + 1) * w);
        let pivot_row = &head[col * w..];
        for row in tail.chunks_mut(w) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
        }
    }
    let solve = |rhs: usize| {
        let mut x = vec![0.0; m];
        for r in (0..m).rev() {
            let s: f64 = (r + 1..m).map(|c| at(a, r, c) * x[c]).sum();
            x[r] = (at(a, r, rhs) - s) / at(a, r, r);
        }
        x
    };
    Some((m..w).map(solve).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::domain::Domain;

    #[test]
    fn quadratic_fields_are_fitted_exactly_on_a_half_disc() {
        // particles of a jittered lattice on one side of the line y = 0, as next to a wall
        let dx = 0.1;
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..6 {
                let jitter = 0.2 * dx * ((i * 7 + j * 3) as f64).sin();
                pts.push(Vec2::new(
                    i as f64 * dx + jitter,
                    (j as f64 + 0.5) * dx - 0.3 * jitter,
                ));
            }
        }
        let f = |p: Vec2| 1.0 + 2.0 * p.x - p.y + 3.0 * p.x * p.x - p.x * p.y + 0.5 * p.y * p.y;
        let values: Vec<f64> = pts.iter().map(|&p| f(p)).collect();
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(2.0, 1.0),
            periodic: [false; 2],
        };
        let kernel = CubicSpline::new(1.5 * dx);
        let cells = CellList::new(pts.clone(), &domain, kernel.support());
        let z = Vec2::new(1.0, 0.0);
        let near = around(&cells, pts.len(), &kernel, z);
        let q = fit(&near, kernel.h(), &values, None).unwrap();
        let expect = [
            f(z),
            2.0 + 6.0 * z.x - z.y,
            -1.0 - z.x + z.y,
            6.0,
            -1.0,
            1.0,
        ];
        for (a, b) in q.iter().zip(expect) {
            assert!((a - b).abs() < 1e-9, "{q:?} vs {expect:?}");
        }
        // imposing the right wall value gives the same derivatives
        let q2 = fit(&near, kernel.h(), &values, Some(f(z))).unwrap();
        assert!((q2[1] - expect[1]).abs() < 1e-9 && (q2[2] - expect[2]).abs() < 1e-9);
    }
}
