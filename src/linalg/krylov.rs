//! One entry point for the sparse solves of a step: PCG with IC(0) / MIC(0) for symmetric
//! matrices, BiCGSTAB with ILU(0) for non-symmetric ones, with factors that can be reused.

use crate::error::Result;
use crate::linalg::bicgstab::{self, BicgstabParams};
use crate::linalg::csr::Csr;
use crate::linalg::ic0::{Ic0, Preconditioner};
use crate::linalg::ilu0::Ilu0;
use crate::linalg::pcg::{self, PcgParams};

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
    /// Factors `a`: `preconditioner` for a symmetric matrix, ILU(0) otherwise.
    pub fn new(a: &Csr, symmetric: bool, preconditioner: Preconditioner) -> Result<Self> {
        Ok(if symmetric {
            Factor::Cholesky(preconditioner.factor(a)?)
        } else {
            Factor::Lu(Ilu0::new(a)?)
        })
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
