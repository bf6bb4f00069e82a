//! What a solve does when its Krylov method stagnates or breaks down: the same preconditioner
//! with GMRES, then a factor rebuilt on the current matrix (a kept one may be stale), then the
//! other preconditioner family, before the run is stopped. Each attempt starts from the same
//! initial guess.

use crate::linalg::amg::Transfers;
use crate::linalg::csr::Csr;
use crate::linalg::gmres;
use crate::linalg::krylov::{Factor, Preconditioner};
use crate::linalg::solve::{SolveError, SolveInfo, SolveParams};

/// Restart length of the GMRES fallback with the solve's own preconditioner.
pub const GMRES_RESTART: usize = 30;

/// Restart length of the last attempt, with the other preconditioner family.
pub const GMRES_RESTART_LAST: usize = 100;

/// How to build a new factor of the matrix being solved.
#[derive(Debug, Clone, Copy)]
pub struct Rebuild {
    /// Whether PCG applies.
    pub symmetric: bool,
    /// The preconditioner the solve was configured with.
    pub kind: Preconditioner,
    /// How a hierarchy keeps its transfers.
    pub transfers: Transfers,
}

/// A solve that reached its tolerance, perhaps after retries.
#[derive(Debug)]
pub struct Solved {
    /// Iterations and residual of the attempt that converged.
    pub info: SolveInfo,
    /// Attempts after the first (0: the configured solve converged).
    pub retries: usize,
    /// Factors built by the retries.
    pub builds: usize,
    /// The factor to keep for the next solve: the given one or its rebuild (`None` when only
    /// the other family converged: the next solve builds the configured one again).
    pub factor: Option<Factor>,
}

/// Every attempt failed: the last attempt's error and how many retries were made.
#[derive(Debug)]
pub struct Failed {
    /// The last attempt's error.
    pub error: SolveError,
    /// Attempts after the first.
    pub retries: usize,
}

/// The other preconditioner family: multigrid for an incomplete factorisation (or a direct
/// one), IC(0) / ILU(0) for multigrid.
fn other_family(kind: Preconditioner) -> Preconditioner {
    match kind {
        Preconditioner::Amg => Preconditioner::Ic0,
        _ => Preconditioner::Amg,
    }
}

/// Solves `a x = b` from the guess in `x` with `factor` (built on `a` when `fresh`), falling
/// back as the module says when it fails.
pub fn solve(
    a: &Csr,
    b: &[f64],
    x: &mut [f64],
    params: SolveParams,
    factor: Factor,
    fresh: bool,
    rebuild: Rebuild,
) -> Result<Solved, Failed> {
    let guess = x.to_vec();
    let mut ladder = Ladder {
        a,
        b,
        x,
        guess,
        params,
        attempts: 0,
        builds: 0,
    };
    let error = match ladder.with(&factor) {
        Ok(info) => return Ok(ladder.solved(info, Some(factor))),
        Err(e) => e,
    };
    let error = match ladder.gmres(&factor, GMRES_RESTART, error) {
        Ok(info) => return Ok(ladder.solved(info, Some(factor))),
        Err(e) => e,
    };
    let error = if fresh {
        error
    } else {
        match ladder.rebuilt(rebuild.kind, rebuild) {
            Some(f) => match ladder
                .with(&f)
                .or_else(|e| ladder.gmres(&f, GMRES_RESTART, e))
            {
                Ok(info) => return Ok(ladder.solved(info, Some(f))),
                Err(e) => e,
            },
            None => error,
        }
    };
    let last = match ladder.rebuilt(other_family(rebuild.kind), rebuild) {
        Some(f) => ladder.gmres(&f, GMRES_RESTART_LAST, error),
        None => Err(error),
    };
    match last {
        Ok(info) => Ok(ladder.solved(info, None)),
        Err(error) => Err(Failed {
            error,
            retries: ladder.attempts - 1,
        }),
    }
}

/// The state the attempts share.
struct Ladder<'a> {
    a: &'a Csr,
    b: &'a [f64],
    x: &'a mut [f64],
    guess: Vec<f64>,
    params: SolveParams,
    /// Attempts made so far (the first included).
    attempts: usize,
    builds: usize,
}

impl Ladder<'_> {
    /// The factor's own method, from the initial guess.
    fn with(&mut self, factor: &Factor) -> Result<SolveInfo, SolveError> {
        self.x.copy_from_slice(&self.guess);
        let result = factor.solve(self.a, self.b, self.x, self.params);
        self.attempts += 1;
        result
    }

    /// GMRES(`restart`) with `factor`, from the initial guess, after `failed`.
    fn gmres(
        &mut self,
        factor: &Factor,
        restart: usize,
        failed: SolveError,
    ) -> Result<SolveInfo, SolveError> {
        tracing::warn!(%failed, restart, "solve failed: retried with GMRES");
        self.x.copy_from_slice(&self.guess);
        self.attempts += 1;
        let pre = |r: &[f64], z: &mut [f64]| factor.apply(self.a, r, z);
        gmres::solve(self.a, pre, self.b, self.x, self.params, restart)
    }

    /// A new factor of the matrix, or `None` when its factorisation fails.
    fn rebuilt(&mut self, kind: Preconditioner, rebuild: Rebuild) -> Option<Factor> {
        self.builds += 1;
        Factor::with_transfers(self.a, rebuild.symmetric, kind, rebuild.transfers)
            .inspect_err(|e| tracing::warn!(%e, "fallback factorisation failed"))
            .ok()
    }

    fn solved(&self, info: SolveInfo, factor: Option<Factor>) -> Solved {
        Solved {
            info,
            retries: self.attempts - 1,
            builds: self.builds,
            factor,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::csr::skew_tridiagonal;
    use crate::linalg::ilu0::Ilu0;
    use crate::linalg::solve::Method;

    fn identity_factor(n: usize) -> Factor {
        let rows = (0..n).map(|i| vec![(i as u32, 1.0)]).collect();
        Factor::Lu(Ilu0::new(&Csr::from_rows(rows)).expect("identity"))
    }

    #[test]
    fn a_breakdown_is_retried_with_gmres_and_the_system_solved() {
        let n = 40;
        let a = skew_tridiagonal(n, 0.0);
        let x_true: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin() + 1.0).collect();
        let b = a.mul(&x_true);
        let params = SolveParams::default();
        let factor = identity_factor(n);
        assert_eq!(factor.method(), Method::Bicgstab);
        let mut x = vec![0.0; n];
        assert!(factor.solve(&a, &b, &mut x, params).is_err());
        let rebuild = Rebuild {
            symmetric: false,
            kind: Preconditioner::Ic0,
            transfers: Transfers::Stored,
        };
        let mut x = vec![0.0; n];
        let solved = solve(&a, &b, &mut x, params, factor, true, rebuild).expect("solved");
        assert_eq!((solved.retries, solved.builds), (1, 0));
        assert!(solved.factor.is_some());
        assert!(crate::linalg::csr::max_abs_diff(&x, &x_true) < 1e-8);
    }

    #[test]
    fn a_system_no_attempt_solves_reports_every_retry() {
        // of odd order, so singular: (1, 0, 1, ..., 1) spans its kernel, and b = (1, ..., 1) is
        // not in its range
        let n = 21;
        let a = skew_tridiagonal(n, 0.0);
        let b = vec![1.0; n];
        let params = SolveParams {
            tolerance: 1e-12,
            max_iterations: 200,
        };
        let rebuild = Rebuild {
            symmetric: false,
            kind: Preconditioner::Ic0,
            transfers: Transfers::Stored,
        };
        let mut x = vec![0.0; n];
        let failed = solve(&a, &b, &mut x, params, identity_factor(n), false, rebuild)
            .expect_err("an inconsistent system has no solution");
        // GMRES; the rebuilt (shifted) ILU(0) with BiCGSTAB and GMRES; multigrid cannot be
        // built on a zero diagonal, so that attempt is skipped and the run told why it stopped
        assert_eq!(failed.retries, 3);
        assert_eq!(failed.error.method, Method::Gmres);
    }
}
