//! What every iterative solve of `linalg` takes and returns: one Params / Info / Error set for
//! PCG and BiCGSTAB (and whatever preconditioner they run with), the error keeping why the
//! solve stopped.

/// Settings of an iterative solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveParams {
    /// Stop once `|b - A x| / |b|` is at most this.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
}

impl Default for SolveParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 2000,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Iterations done.
    pub iterations: usize,
    /// Relative residual `|b - A x| / |b|` reached.
    pub residual: f64,
}

/// The Krylov method of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Preconditioned conjugate gradients (symmetric positive definite matrices).
    Pcg,
    /// Right-preconditioned BiCGSTAB (non-symmetric matrices).
    Bicgstab,
    /// Right-preconditioned restarted GMRES (the fallback when the others fail).
    Gmres,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Pcg => "PCG",
            Method::Bicgstab => "BiCGSTAB",
            Method::Gmres => "GMRES",
        })
    }
}

/// Why a solve stopped short of its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// `max_iterations` reached.
    IterationLimit,
    /// The residual became NaN or infinite.
    NotFinite,
    /// A zero denominator (BiCGSTAB's `rho` or `omega`, CG's `p . A p`).
    Breakdown,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::IterationLimit => "iteration limit",
            StopReason::NotFinite => "not finite",
            StopReason::Breakdown => "breakdown",
        })
    }
}

/// A solve that did not reach its tolerance: where it stopped, and why.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{method} stopped ({reason}): {} iterations, relative residual {:.3e}", info.iterations, info.residual)]
pub struct SolveError {
    /// Iterations and residual when it stopped.
    pub info: SolveInfo,
    /// Why.
    pub reason: StopReason,
    /// Which method.
    pub method: Method,
}

/// `a . b`.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `|a|`.
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}
