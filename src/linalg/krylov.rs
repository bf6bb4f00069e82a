//! One entry point for the sparse solves of a step: PCG with IC(0) / MIC(0) for symmetric
//! matrices, BiCGSTAB with ILU(0) for non-symmetric ones, with factors that can be reused.

use crate::error::{Error, Result};
use crate::linalg::bicgstab::{self, BicgstabParams};
use crate::linalg::csr::Csr;
use crate::linalg::ic0::{Ic0, Preconditioner};
use crate::linalg::ilu0::Ilu0;
use crate::linalg::pcg::{self, PcgParams};

/// `a + s |diag(a)|` (a zero diagonal entry shifted by `s max_i |a_ii|`).
fn shifted(a: &Csr, s: f64) -> Csr {
    let mut m = a.clone();
    let largest = (0..a.n()).map(|i| a.get(i, i).abs()).fold(0.0, f64::max);
    for i in 0..a.n() {
        let d = a.get(i, i).abs();
        m.add_to_diagonal(i, s * if d > 0.0 { d } else { largest.max(1.0) });
    }
    m
}

/// A factored preconditioner, which also says which Krylov method it goes with.
#[derive(Debug, Clone)]
pub enum Factor {
    /// IC(0) or MIC(0): PCG, for symmetric matrices.
    Cholesky(Ic0),
    /// ILU(0): BiCGSTAB, for non-symmetric matrices.
    Lu(Ilu0),
}

/// What a solve did: iterations and final relative residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Iterations done.
    pub iterations: usize,
    /// Relative residual reached.
    pub residual: f64,
}

fn info(iterations: usize, residual: f64) -> SolveInfo {
    SolveInfo {
        iterations,
        residual,
    }
}

impl Factor {
    /// Factors `a`: `preconditioner` for a symmetric matrix, ILU(0) otherwise. A factorisation
    /// that breaks down (a zero or negative pivot) is retried on `a + s D` with `D` the diagonal
    /// of `a` in absolute value (its largest entry where a diagonal entry is zero) and
    /// `s = 1e-2, 1e-1, 1` (shifted incomplete factorisation, Manteuffel 1980): only the
    /// preconditioner changes, the system solved is `a`.
    pub fn new(a: &Csr, symmetric: bool, preconditioner: Preconditioner) -> Result<Self> {
        let factor = |m: &Csr| -> Result<Self> {
            Ok(if symmetric {
                Factor::Cholesky(preconditioner.factor(m)?)
            } else {
                Factor::Lu(Ilu0::new(m)?)
            })
        };
        let mut result = factor(a);
        for shift in [1e-2, 1e-1, 1.0] {
            let Err(Error::Breakdown { row, pivot }) = &result else {
                break;
            };
            tracing::warn!(
                row,
                pivot,
                shift,
                "incomplete factorisation broke down: shifted"
            );
            result = factor(&shifted(a, shift));
        }
        result
    }

    /// `"pcg"` or `"bicgstab"`.
    pub fn method(&self) -> &'static str {
        match self {
            Factor::Cholesky(_) => "pcg",
            Factor::Lu(_) => "bicgstab",
        }
    }

    /// Solves `a x = b` from the guess in `x`; the error holds where it stopped.
    pub fn solve(
        &self,
        a: &Csr,
        b: &[f64],
        x: &mut [f64],
        params: PcgParams,
    ) -> std::result::Result<SolveInfo, SolveInfo> {
        match self {
            Factor::Cholesky(ic) => pcg::solve(a, ic, b, x, params)
                .map(|i| info(i.iterations, i.residual))
                .map_err(|e| info(e.info.iterations, e.info.residual)),
            Factor::Lu(lu) => {
                let p = BicgstabParams {
                    tolerance: params.tolerance,
                    max_iterations: params.max_iterations,
                };
                bicgstab::solve(a, |r, z| lu.apply(r, z), b, x, p)
                    .map(|i| info(i.iterations, i.residual))
                    .map_err(|e| info(e.info.iterations, e.info.residual))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-symmetric matrix whose ILU(0) meets a zero pivot: the shifted factor serves as the
    /// preconditioner and BiCGSTAB still solves `A x = b` for `b = A x_true`.
    #[test]
    fn a_broken_down_factorisation_is_shifted_and_the_system_still_solved() {
        // rows: [0 2 0; 1 0 1; 0 3 4]
        let a = Csr {
            offsets: vec![0, 2, 5, 7],
            cols: vec![0, 1, 0, 1, 2, 1, 2],
            vals: vec![0.0, 2.0, 1.0, 0.0, 1.0, 3.0, 4.0],
        };
        assert!(matches!(
            Ilu0::new(&a),
            Err(Error::Breakdown { row: 0, .. })
        ));
        let factor = Factor::new(&a, false, Preconditioner::Ic0).expect("shifted");
        let x_true = [1.0, -2.0, 0.5];
        let mut b = vec![0.0; 3];
        a.mul_into(&x_true, &mut b);
        let mut x = vec![0.0; 3];
        let params = PcgParams {
            tolerance: 1e-12,
            max_iterations: 50,
        };
        factor.solve(&a, &b, &mut x, params).expect("converges");
        for (xi, ti) in x.iter().zip(x_true) {
            assert!((xi - ti).abs() < 1e-9, "{x:?}");
        }
    }
}
