//! (S.6): the stabilised projection's start (docs/eulerian.md). With
//! `time.pressure_stabilization` the velocity of every step meets
//! `[div u] = C ([lap] - [div grad]) p` (S.1); an initial velocity that does not (a field given
//! divergence-free) jumps to it in the first step, and the pressure relaxes back over the
//! steps that follow: a start-up layer whose velocity error is proportional to `dt` (Taylor–Green
//! on fixed particles: velocity self-convergence orders 0.9-1.0, the difference at a fixed `dt`
//! decaying in time as the flow does). Before the first step the initial velocity takes the
//! gradient that makes it meet (S.1) with the initial pressure, by the iteration
//!
//! ```text
//!     [lap psi_k] = C ([lap] - [div grad]) p^0 - [div u_k],      u_{k+1} = u_k + [grad psi_k]
//! ```
//!
//! (`psi` with `phi`'s images, the pinned compatible problem of (5.2)). Each sweep leaves
//! `([lap] - [div grad]) psi_k` of its residual: the smooth part falls (by about 4.7 per sweep
//! with the corrected operators at k = 2, far faster with the quartic ones); the odd-even part,
//! which no gradient changes, stays. The sweeps stop when the residual has fallen by
//! [`START_REDUCTION`] or stops falling.

use crate::error::Result;
use crate::geometry::vec2::Vec2;
use crate::time::projection::Projection;

/// The residual reduction at which the start's sweeps stop.
const START_REDUCTION: f64 = 1e-6;
/// A sweep that keeps more than this share of the residual ends them (the odd-even part).
const STALLED: f64 = 0.9;
/// At most this many sweeps.
const MAX_SWEEPS: usize = 30;

impl Projection<'_> {
    /// `u0` corrected by the gradients of (S.6) against the stabilisation of the pressure `p0`
    /// (`t0`: the walls' time).
    pub(crate) fn consistent_start(
        &mut self,
        p0: &[f64],
        u0: &[Vec2],
        t0: f64,
    ) -> Result<Vec<Vec2>> {
        let (m, conf) = (self.model, self.conf);
        let vals = conf.phi_values(&m.boundaries);
        let grad_p0 = conf.gradient(m.params.operators, conf.extend(p0, &vals));
        let target = self.stabilization_divergence((p0, &grad_p0), &vals);
        let mut u = u0.to_vec();
        let mut first = None;
        let mut last = f64::INFINITY;
        for _ in 0..MAX_SWEEPS {
            let w = conf.velocity_with_walls(&m.boundaries, &u, t0);
            let [ux, uy] = w.fields(conf);
            let div = conf.divergence(m.params.operators, ux, uy);
            // (5.2)'s solve takes its source over dt: [lap psi] = source / dt
            let source: Vec<f64> = target
                .iter()
                .zip(&div)
                .map(|(t, d)| (t - d) * self.dt)
                .collect();
            let residual = source.iter().map(|v| v * v).sum::<f64>().sqrt();
            let first = *first.get_or_insert(residual);
            if residual <= START_REDUCTION * first || residual > STALLED * last {
                break;
            }
            last = residual;
            let (psi, _) =
                self.pinned_potential(&source, vec![0.0; u.len()], None, &vals, false)?;
            let grad_psi = conf.gradient(m.params.operators, conf.extend(&psi, &vals));
            u.iter_mut().zip(grad_psi).for_each(|(u, g)| *u += g);
        }
        Ok(u)
    }
}
