//! The compatibility of the pinned Neumann pressure problem (METHOD.md §5).
//!
//! With walls and periodic sides only, `A phi = b` fixes `phi` up to a constant (`A 1 = 0`)
//! and has a solution only when `l . b = 0`, `l` the left null vector (`A^T l = 0`). The
//! right side's mean is removed, which is `l . b = 0` when `A` is symmetric (`l = 1`); the
//! corrected operators and the tangent images of walls make `A` non-symmetric and `l` not
//! constant. The pinned system `(A + e_p e_p^T) phi = b` then meets every row but row `p`,
//! which takes the whole leftover `l . b / l_p`: a point source of mass at the pinned
//! particle (the Lagrangian cavity at 128 x 128: speeds of 0.2-1.3 U and `phi` of 1e5 at the
//! corner particle where the flow is 1e-4 U, and a step whose outer iterations diverge).
//!
//! The fix is the least-squares one: `b` loses its component along `l`,
//! `b' = b - (l . b / l . l) l`, the smallest change that makes it compatible. The removed
//! part is orthogonal to the range of `A`, so `phi` does not respond to it (spreading the
//! leftover as a uniform source instead drives a smooth spurious `phi` everywhere: tried, it
//! doubled the ALE Taylor–Green error). The pinned system with `b'` meets every row and gives
//! `phi_p = 0`. With `P = A + e_p e_p^T`, `l = 1 + d` where `P^T d = e_p - P^T 1 = -A^T 1`
//! (then `l_p = 1` and `A^T l = 0`, from `A 1 = 0`): the solve for `d` is relative to the
//! column sums of `A`, the measure of its asymmetry, and needs none when they vanish.

use crate::error::Result;
use crate::linalg::csr::Csr;
use crate::linalg::solve::dot;
use crate::time::linear_solves::SYMMETRIC;
use crate::time::preconditioners::System;
use crate::time::projection::Projection;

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
        defect[pin] -= 1.0;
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
