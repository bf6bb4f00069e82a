//! One entry point for the sparse solves of a step: PCG with IC(0) / MIC(0) for symmetric
//! matrices, BiCGSTAB with ILU(0) for non-symmetric ones, with factors that can be reused.

use crate::error::{Error, Result};
use crate::linalg::amg::{Amg, AmgParams, Transfers};
use crate::linalg::bicgstab;
use crate::linalg::cholesky::SparseCholesky;
use crate::linalg::csr::Csr;
use crate::linalg::ic0::{Ic0, MIC_OMEGA};
use crate::linalg::ilu0::Ilu0;
use crate::linalg::pcg;
use crate::linalg::solve::{Method, SolveError, SolveInfo, SolveParams};

/// Which preconditioner the Krylov solves use: the five values of `solver.preconditioner` (and
/// `solver.pressure_preconditioner`), whose default is also this type's, [`Preconditioner::Auto`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Preconditioner {
    /// IC(0), as in METHOD.md §5 (ILU(0) for a non-symmetric matrix).
    Ic0,
    /// Relaxed modified IC(0), `omega = MIC_OMEGA`: same pattern, fewer iterations.
    Mic0,
    /// Smoothed-aggregation algebraic multigrid, one W-cycle per application.
    Amg,
    /// IC(0) / ILU(0) below [`AUTO_AMG_UNKNOWNS`] unknowns, AMG from there (the measured
    /// crossover of `isph bench`, docs/scale.md).
    #[default]
    Auto,
    /// Sparse direct Cholesky (nested dissection) of symmetric matrices: exact, so PCG stops
    /// after one iteration; for the constant matrices of fixed particles, factored once.
    /// Non-symmetric matrices get ILU(0) (there is no sparse direct LU here).
    Direct,
}

/// Systems with at least this many unknowns are preconditioned by AMG under
/// [`Preconditioner::Auto`]: on the half channel IC(0) wins at 3,200 particles, AMG at 10,082.
pub const AUTO_AMG_UNKNOWNS: usize = 6000;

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
    /// Complete sparse Cholesky: PCG converges in one iteration.
    Direct(SparseCholesky),
    /// A multigrid hierarchy: PCG when the matrix is symmetric, BiCGSTAB otherwise.
    Multigrid {
        /// The hierarchy.
        amg: Amg,
        /// Whether PCG applies.
        symmetric: bool,
    },
}

impl Preconditioner {
    /// The family `Auto` stands for at `n` unknowns; the others as they are.
    pub fn resolved(self, n: usize) -> Self {
        match self {
            Preconditioner::Auto if n >= AUTO_AMG_UNKNOWNS => Preconditioner::Amg,
            Preconditioner::Auto => Preconditioner::Ic0,
            p => p,
        }
    }
}

impl Factor {
    /// A multigrid hierarchy's for the transposed matrix `a_transposed` ([`Amg::transposed`]);
    /// `None` for the other factors.
    pub fn transposed(&self, a_transposed: &Csr) -> Option<Result<Self>> {
        match self {
            Factor::Multigrid { amg, symmetric } => {
                Some(amg.transposed(a_transposed).map(|amg| Factor::Multigrid {
                    amg,
                    symmetric: *symmetric,
                }))
            }
            _ => None,
        }
    }

    /// A multigrid hierarchy carried over to the unknowns renumbered by `order`
    /// ([`Amg::renumbered`]); `None` for the other factors (they are built again).
    pub fn renumbered(&self, order: &[u32]) -> Option<Self> {
        match self {
            Factor::Multigrid { amg, symmetric } => {
                amg.renumbered(order).map(|amg| Factor::Multigrid {
                    amg,
                    symmetric: *symmetric,
                })
            }
            _ => None,
        }
    }

    /// Factors `a`: `preconditioner` for a symmetric matrix, ILU(0) otherwise. A factorisation
    /// that breaks down (a zero or negative pivot) is retried on `a + s D` with `D` the diagonal
    /// of `a` in absolute value (its largest entry where a diagonal entry is zero) and
    /// `s = 1e-2, 1e-1, 1` (shifted incomplete factorisation, Manteuffel 1980): only the
    /// preconditioner changes, the system solved is `a`.
    pub fn new(a: &Csr, symmetric: bool, preconditioner: Preconditioner) -> Result<Self> {
        Self::with_transfers(a, symmetric, preconditioner, Transfers::Stored)
    }

    /// As [`Factor::new`], a hierarchy's transfers kept as `transfers` says (stored for a
    /// non-symmetric matrix whatever it says: forming `R` needs `A^T`).
    pub fn with_transfers(
        a: &Csr,
        symmetric: bool,
        preconditioner: Preconditioner,
        transfers: Transfers,
    ) -> Result<Self> {
        let preconditioner = preconditioner.resolved(a.n());
        if preconditioner == Preconditioner::Amg {
            let transfers = if symmetric {
                transfers
            } else {
                Transfers::Stored
            };
            let params = AmgParams {
                transfers,
                ..AmgParams::default()
            };
            let amg = Amg::new(a, params)?;
            return Ok(Factor::Multigrid { amg, symmetric });
        }
        if preconditioner == Preconditioner::Direct && symmetric {
            return Ok(Factor::Direct(SparseCholesky::new(a)?));
        }
        let factor = |m: &Csr| -> Result<Self> {
            Ok(match (symmetric, preconditioner) {
                (false, _) => Factor::Lu(Ilu0::new(m)?),
                (true, Preconditioner::Mic0) => Factor::Cholesky(Ic0::modified(m, MIC_OMEGA)?),
                (true, _) => Factor::Cholesky(Ic0::new(m)?),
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

    /// The Krylov method this factor goes with.
    pub fn method(&self) -> Method {
        match self {
            Factor::Cholesky(_)
            | Factor::Direct(_)
            | Factor::Multigrid {
                symmetric: true, ..
            } => Method::Pcg,
            Factor::Lu(_) | Factor::Multigrid { .. } => Method::Bicgstab,
        }
    }

    /// Applies the preconditioner: `z = M^-1 r` (`a` is the matrix a multigrid cycle smooths).
    pub fn apply(&self, a: &Csr, r: &[f64], z: &mut [f64]) {
        match self {
            Factor::Cholesky(ic) => ic.apply(r, z),
            Factor::Direct(l) => l.apply(r, z),
            Factor::Lu(lu) => lu.apply(r, z),
            Factor::Multigrid { amg, .. } => amg.apply(a, r, z),
        }
    }

    /// Solves `a x = b` from the guess in `x` by [`Factor::method`]; the error holds where it
    /// stopped and why.
    pub fn solve(
        &self,
        a: &Csr,
        b: &[f64],
        x: &mut [f64],
        params: SolveParams,
    ) -> std::result::Result<SolveInfo, SolveError> {
        let pre = |r: &[f64], z: &mut [f64]| self.apply(a, r, z);
        match self.method() {
            Method::Pcg => pcg::solve(a, pre, b, x, params),
            _ => bicgstab::solve(a, pre, b, x, params),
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
        let params = SolveParams {
            tolerance: 1e-12,
            max_iterations: 50,
        };
        factor.solve(&a, &b, &mut x, params).expect("converges");
        for (xi, ti) in x.iter().zip(x_true) {
            assert!((xi - ti).abs() < 1e-9, "{x:?}");
        }
    }
}
