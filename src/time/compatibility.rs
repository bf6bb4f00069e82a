//! The compatibility of the pinned Neumann pressure problem (METHOD.md §5).
//!
//! With walls and periodic sides only, `A phi = b` fixes `phi` up to a constant (`A 1 = 0`)
//! and has a solution only when `l . b = 0`, `l` the left null vector (`A^T l = 0`). The
//! right side's mean is removed, which is `l . b = 0` when `A` is symmetric (`l = 1`); the
//! corrected operators and the tangent images of walls make `A` non-symmetric and `l` not
//! constant. The pinned system `(A + s e_p e_p^T) phi = b` then meets every row but row `p`,
//! which takes the whole leftover `l . b / l_p`: a point source of mass at the pinned
//! particle (the Lagrangian cavity at 128 x 128: speeds of 0.2-1.3 U and `phi` of 1e5 at the
//! corner particle where the flow is 1e-4 U, and a step whose outer iterations diverge).
//!
//! The fix is the least-squares one: `b` loses its component along `l`,
//! `b' = b - (l . b / l . l) l`, the smallest change that makes it compatible. The removed
//! part is orthogonal to the range of `A`, so `phi` does not respond to it (spreading the
//! leftover as a uniform source instead drives a smooth spurious `phi` everywhere: tried, it
//! doubled the ALE Taylor–Green error). The pinned system with `b'` meets every row and gives
//! `phi_p = 0`. With `P = A + s e_p e_p^T` ([`pin_row`]), `l = 1 + d` where
//! `P^T d = s e_p - P^T 1 = -A^T 1` (then `P^T l = s e_p`, so `A^T l = s (1 - l_p) e_p`, whose
//! sum `(A 1) . l` vanishes: `l_p = 1` and `A^T l = 0`): the solve for `d` is relative to the
//! column sums of `A`, the measure of its asymmetry, and needs none when they vanish.

use crate::error::Result;
use crate::linalg::csr::Csr;
use crate::linalg::solve::dot;
use crate::time::linear_solves::SYMMETRIC;
use crate::time::preconditioners::System;
use crate::time::projection::Projection;

/// The amount the pinned problem adds to the diagonal of row `row` of a singular matrix: the
/// sum of the row's off-diagonal magnitudes (the row's own diagonal for a Laplacian whose rows
/// sum to zero), 1 for a row without neighbours. A pin of 1 against diagonals of order
/// `1 / dx^2` left the constant mode an eigenvalue `dx^2` times the others' and doubled the
/// pressure iterations at 1e5-1e6 particles (docs/scale.md); any positive amount gives the
/// same solution (`phi_row = 0`). Read from the off-diagonal entries, which pinning leaves
/// alone, it is the same on the pinned matrix.
pub fn pin_value(a: &Csr, row: usize) -> f64 {
    let (cols, vals) = a.row(row);
    pin_of_entries(
        cols.iter().map(|&j| j as usize).zip(vals.iter().copied()),
        row,
    )
}

/// [`pin_value`] of row `row` given as its `(column, value)` entries (a distributed row
/// block's, `parallel`).
pub fn pin_of_entries(entries: impl Iterator<Item = (usize, f64)>, row: usize) -> f64 {
    let off: f64 = entries
        .filter(|&(j, _)| j != row)
        .map(|(_, v)| v.abs())
        .sum();
    if off > 0.0 && off.is_finite() {
        off
    } else {
        1.0
    }
}

/// Pins row `row` of the singular matrix `a`: `a + s e_row e_row^T`, `s` [`pin_value`].
pub fn pin_row(a: &mut Csr, row: usize) {
    let s = pin_value(a, row);
    a.add_to_diagonal(row, s);
}

impl Projection<'_> {
    /// Removes from `rhs` its component along the left null vector `l` of the singular
    /// pressure matrix whose pinned form is `pinned` (diagonal raised in row `pin`): its mean
    /// when the columns of the matrix sum to zero (`l = 1`).
    /// `guess` is an earlier `l` of the step; returns this `l` for the next outer iteration
    /// (`None` when kept with the configuration's matrices, or when `l = 1`).
    pub(super) fn make_compatible(
        &mut self,
        pinned: &Csr,
        pin: usize,
        guess: Option<&Vec<f64>>,
        rhs: &mut [f64],
    ) -> Result<Option<Vec<f64>>> {
        if let Some(l) = self
            .kept_matrices
            .as_ref()
            .and_then(|k| k.left_null.as_ref())
        {
            self.stats.incompatibility = self.stats.incompatibility.max(remove_along(rhs, l));
            return Ok(None);
        }
        let Some(l) = self.left_null_vector(pinned, pin, guess)? else {
            subtract_mean(rhs);
            return Ok(None);
        };
        self.stats.incompatibility = self.stats.incompatibility.max(remove_along(rhs, &l));
        match self.kept_matrices.as_mut() {
            // kept for every later step of the configuration: no guess needed
            Some(k) => {
                k.left_null = Some(l);
                Ok(None)
            }
            None => Ok(Some(l)),
        }
    }

    /// `l = 1 + d` with `pinned^T d = -A^T 1`, warm-started from `guess`; `None` when
    /// `A^T 1 = 0` (to `SYMMETRIC` relative to the largest entry).
    fn left_null_vector(
        &mut self,
        pinned: &Csr,
        pin: usize,
        guess: Option<&Vec<f64>>,
    ) -> Result<Option<Vec<f64>>> {
        let mut defect = pinned.column_sums();
        defect[pin] -= pin_value(pinned, pin);
        let largest = defect.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if largest <= SYMMETRIC * pinned.max_abs() {
            return Ok(None);
        }
        defect.iter_mut().for_each(|v| *v = -*v);
        let mut d = match guess.filter(|g| g.len() == pinned.n()) {
            Some(l) => l.iter().map(|v| v - 1.0).collect(),
            None => vec![0.0; pinned.n()],
        };
        // from the configuration's pattern when it is the pinned matrix's (bit for bit)
        let on_pattern = self.conf.built_pattern().and_then(|p| p.transpose(pinned));
        let transposed = on_pattern.unwrap_or_else(|| pinned.transpose());
        self.adjoint_from_pressure(pinned, &transposed)?;
        let name = "pressure (left null vector)";
        let iterations = self.solve(&transposed, &defect, &mut d, System::PressureAdjoint, name)?;
        self.stats.pressure_iterations += iterations;
        self.stats.pressure_solves += 1;
        Ok(Some(d.into_iter().map(|v| 1.0 + v).collect()))
    }
}

/// `b -= (l . b / l . l) l`; returns `|l . b| / l . l`.
fn remove_along(b: &mut [f64], l: &[f64]) -> f64 {
    let c = dot(l, b) / dot(l, l);
    b.iter_mut().zip(l).for_each(|(bi, li)| *bi -= c * li);
    c.abs()
}

/// Removes the mean of `v`.
pub(super) fn subtract_mean(v: &mut [f64]) {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter_mut().for_each(|x| *x -= mean);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::krylov::{Factor, Preconditioner};
    use crate::linalg::solve::SolveParams;

    /// The Neumann Laplacian of an `n x n` grid of spacing `1 / n` (rows summing to zero,
    /// entries of order `n^2`, as the SPH pressure matrices' `1 / dx^2`).
    fn neumann_grid(n: usize) -> Csr {
        let h2 = (n * n) as f64;
        let rows = (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                let mut row = Vec::new();
                let mut link = |m: usize| {
                    row.push((m as u32, -h2));
                    row.push((k as u32, h2));
                };
                if i > 0 {
                    link(k - 1);
                }
                if i + 1 < n {
                    link(k + 1);
                }
                if j > 0 {
                    link(k - n);
                }
                if j + 1 < n {
                    link(k + n);
                }
                row
            })
            .collect();
        Csr::from_rows(rows)
    }

    /// The pin is the row's own diagonal on a Laplacian, 1 on a row without neighbours.
    #[test]
    fn the_pin_is_the_rows_own_scale() {
        let a = neumann_grid(8);
        assert_eq!(pin_value(&a, 0), a.get(0, 0));
        assert_eq!(pin_value(&a, 9), 4.0 * 64.0);
        let lonely = Csr::from_rows(vec![vec![(0, 0.0)], vec![(1, 2.0)]]);
        assert_eq!(pin_value(&lonely, 0), 1.0);
        let mut pinned = a.clone();
        pin_row(&mut pinned, 0);
        assert_eq!(pinned.get(0, 0), 2.0 * a.get(0, 0));
        assert_eq!(pin_value(&pinned, 0), pin_value(&a, 0));
    }

    /// Any pin gives the solution with `phi_0 = 0` (`rhs = A x_true`, `x_true_0 = 0`); the
    /// pin at the matrix's own scale takes fewer multigrid-preconditioned iterations than a
    /// pin of 1 against diagonals of `4 n^2`.
    #[test]
    fn a_pin_at_the_matrixs_scale_gives_the_same_solution_in_fewer_iterations() {
        let n = 96;
        let a = neumann_grid(n);
        let x_true: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 / n as f64, (k / n) as f64 / n as f64);
                // zero at the pinned point (0, 0)
                (3.0 * x).cos() * (2.0 * y).sin() + x * x
            })
            .collect();
        let b = a.mul(&x_true);
        let params = SolveParams {
            tolerance: 1e-10,
            max_iterations: 500,
        };
        let solve = |pinned: &Csr| {
            let factor = Factor::new(pinned, true, Preconditioner::Amg).unwrap();
            let mut x = vec![0.0; n * n];
            let info = factor.solve(pinned, &b, &mut x, params).unwrap();
            (x, info.iterations)
        };
        let mut unit = a.clone();
        unit.add_to_diagonal(0, 1.0);
        let mut scaled = a.clone();
        pin_row(&mut scaled, 0);
        let ((x1, its1), (x2, its2)) = (solve(&unit), solve(&scaled));
        let scale = x_true.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, t) in x_true.iter().enumerate() {
            assert!((x1[k] - t).abs() < 1e-6 * scale, "pin 1, entry {k}");
            assert!(
                (x2[k] - t).abs() < 1e-6 * scale,
                "pin of the row's scale, entry {k}"
            );
        }
        assert!(its2 < its1, "{its2} iterations against {its1}");
    }
}
