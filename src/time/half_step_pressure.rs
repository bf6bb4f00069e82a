//! (5.4): the pressure `p^{n+1/2}` of a projection, and which divergence its rotational term
//! takes (METHOD.md §2; with (A.5) the step's own change, docs/eulerian.md (A.5')).

use crate::geometry::vec2::Vec2;
use crate::sph::neighbourhood::Neighbourhood;
use crate::time::compatibility::subtract_mean;
use crate::time::model::Model;
use crate::time::projection::{Projection, StepStart};

impl Projection<'_> {
    /// The incremental PMII pressure with (A.5) (or (S.1), `kept` the stabilisation's divergence)
    /// takes the step's own change `[div u*] - kept`
    /// in (5.4)'s rotational term (`source`), free-surface rows aside (their `phi` makes
    /// `p = 0` with `[div u*]`): with `[div u*]` the kept leftover would enter each step's
    /// increment again, and `q` carries it on, so the pressure drifts by `-(1/2) kept` per step.
    /// `None`: (5.4)'s `[div u*]` (no (A.5), PMIII, the recomputed pressure of (A.6)).
    pub(super) fn rotational_divergence(
        &self,
        start: &StepStart,
        recomputed: bool,
        (div, source): (&[f64], &[f64]),
        phi: &[f64],
    ) -> Option<Vec<f64>> {
        let stabilized = self.model.params.pressure_stabilization.is_some();
        if start.kept_divergence.is_none() && !stabilized {
            return None;
        }
        if recomputed || start.q.is_none() {
            return None;
        }
        if let Some((a, _)) = self.pressure_matrix.as_ref().filter(|_| stabilized) {
            // (S.5): dt [lap phi], the viscous splitting's own term
            let singular = Neighbourhood::phi_is_singular(&self.model.boundaries);
            let mut lap = a.mul(phi);
            if singular {
                lap[0] -= crate::time::compatibility::pin_value(a, 0) * phi[0];
            }
            return Some(lap.iter().map(|v| -self.dt * v).collect());
        }
        let on_surface = |i: usize| start.surface.as_ref().is_some_and(|s| s.on[i]);
        let pick = |i: usize| if on_surface(i) { div[i] } else { source[i] };
        Some((0..div.len()).map(pick).collect())
    }

    /// (5.4) `p^{n+1/2} = q + Re phi - (1/2) div + K` at every particle, plus `Re g . x^{n+1/2}`.
    /// `K` makes the mean pressure zero when the potential is fixed only up to a constant (no
    /// free surface, no boundary fixing `phi`); a free surface fixes it (`K = 0`).
    /// `q`: `q^{n+1/2}` (PMII), or `chi` of (A.6); `div`: `div u*`.
    pub(super) fn pressure(
        &self,
        start: &StepStart,
        q: Option<&[f64]>,
        phi: &[f64],
        div: &[f64],
    ) -> Vec<f64> {
        let (m, pos) = (self.model, &self.conf.pos);
        // P^{n+1/2} of (5.4), plus Re g . x^{n+1/2}: the pressure p
        let mut p: Vec<f64> = (0..phi.len())
            .map(|i| {
                let big_p = q.map_or(0.0, |q| q[i]) + m.re * phi[i] - 0.5 * div[i];
                big_p + gravity_at_half_step(m, start, pos, i)
            })
            .collect();
        let fixed = start.surface.as_ref().is_some_and(|s| s.count() > 0);
        if !fixed && Neighbourhood::phi_is_singular(&self.model.boundaries) {
            subtract_mean(&mut p);
        }
        p
    }
}

/// `Re g . x^{n+1/2}`: the gravity part of `p^{n+1/2}` at the middle of particle `i`'s
/// path, `x^{n+1/2} = x^{n+1} - (1/2) (x^{n+1} - x^n)` (the configuration's `x^{n+1,[k]}`;
/// `x^n` itself for fixed particles and without gravity). At the end of the path the
/// surface's pressure, and with it the restoring force of a wave, is that of `t^{n+1}`:
/// the standing wave lost 9.3% / 4.9% of its kinetic energy per half period at dt = 0.05 /
/// 0.025 (PMII, N = 20; a harmonic oscillator with the end's force loses `pi omega dt / 2`),
/// 0.79% / 0.44% with the pressure at the path's middle (docs/free_surface.md).
pub(super) fn gravity_at_half_step(m: &Model, start: &StepStart, pos: &[Vec2], i: usize) -> f64 {
    let x = pos[i];
    let mid = match &start.pos_n {
        Some(pos_n) => x - m.domain.min_image(x, pos_n[i]) * 0.5,
        None => x,
    };
    m.gravity_pressure(mid)
}
