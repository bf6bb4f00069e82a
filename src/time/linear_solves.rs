//! The linear solves of a projection: each system's kept factor, or a new one, and
//! `linalg::fallback`'s retries when its Krylov method fails.

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;
use crate::linalg::fallback;
use crate::linalg::krylov::{Factor, Preconditioner};
use crate::linalg::solve::{Method, SolveParams};
use crate::sph::neighbourhood::Operators;
use crate::time::preconditioners::{KeptFactor, SolveEffort, System};
use crate::time::projection::Projection;
use crate::timings::Phase;

impl Projection<'_> {
    /// PCG (standard operators: symmetric) or BiCGSTAB (corrected: non-symmetric) on system
    /// `slot`, with its factor reused while present, and `linalg::fallback`'s retries when it
    /// fails; names the step and system if every retry fails.
    pub(super) fn solve(
        &mut self,
        a: &Csr,
        b: &[f64],
        x: &mut [f64],
        slot: System,
        name: &str,
    ) -> Result<usize> {
        let params = &self.model.params;
        let kind = match slot {
            System::Pressure | System::PressureAdjoint => params.pressure_preconditioner,
            System::ViscousX | System::ViscousY => params.preconditioner,
        };
        let (kept, fresh) = match self.factors.take(slot) {
            Some(k) => (k, false),
            None => {
                let symmetric = self.measure_symmetry(a, slot);
                let transfers = params.amg_transfers;
                let factor = self.timings.time(Phase::Setup, || {
                    Factor::with_transfers(a, symmetric, kind, transfers)
                })?;
                self.stats.preconditioner_builds += 1;
                (
                    KeptFactor {
                        factor,
                        first_rate: None,
                    },
                    true,
                )
            }
        };
        let symmetric = kept.factor.method() == Method::Pcg;
        match symmetric {
            true => self.stats.pcg_solves += 1,
            false => self.stats.bicgstab_solves += 1,
        }
        // the starting residual: for the change tolerance and a hierarchy's rebuild rule
        let multigrid = matches!(kept.factor, Factor::Multigrid { .. });
        let needed = multigrid || self.model.params.change_tolerance.is_some();
        let start = needed.then(|| relative_residual(a, b, x));
        let params = self.params_for(start);
        let phase = match slot {
            System::Pressure | System::PressureAdjoint => Phase::PressureSolve,
            _ => Phase::ViscousSolve,
        };
        let first_rate = kept.first_rate;
        let transfers = self.model.params.amg_transfers;
        let rebuild = fallback::Rebuild {
            symmetric,
            kind,
            transfers,
        };
        let result = self.timings.time(phase, || {
            fallback::solve(a, b, x, params, kept.factor, fresh, rebuild)
        });
        match result {
            Ok(solved) => {
                self.stats.solve_retries += solved.retries;
                self.stats.preconditioner_builds += solved.builds;
                self.stats.max_residual = self.stats.max_residual.max(solved.info.residual);
                if let Some(factor) = solved.factor {
                    let kept = KeptFactor { factor, first_rate };
                    let effort = SolveEffort {
                        iterations: solved.info.iterations,
                        reduction: start.map_or(0.0, |r0| (r0 / solved.info.residual).ln()),
                    };
                    self.factors.put_back(slot, kept, effort);
                }
                Ok(solved.info.iterations)
            }
            Err(failed) => Err(Error::SolverDiverged {
                step: self.step,
                system: name.to_string(),
                iterations: failed.error.info.iterations,
                residual: failed.error.info.residual,
                tolerance: params.tolerance,
                reason: format!(
                    "{} stopped: {}, after {} retries",
                    failed.error.method, failed.error.reason, failed.retries
                ),
            }),
        }
    }
}

impl Projection<'_> {
    /// With AMG for the pressure, the adjoint system's hierarchy (`time::compatibility`) is the
    /// pressure's transposed ([`crate::linalg::amg::Amg::transposed`]) instead of a set-up of
    /// its own; the pressure's is built first, on `pinned`, when it is not there yet (the
    /// adjoint is solved first in a step).
    pub(super) fn adjoint_from_pressure(&mut self, pinned: &Csr, transposed: &Csr) -> Result<()> {
        let kind = self.model.params.pressure_preconditioner;
        let amg = kind.resolved(pinned.n()) == Preconditioner::Amg;
        if !amg || self.factors.get(System::PressureAdjoint).is_some() {
            return Ok(());
        }
        if self.factors.get(System::Pressure).is_none() {
            let symmetric = self.measure_symmetry(pinned, System::Pressure);
            let transfers = self.model.params.amg_transfers;
            let factor = self.timings.time(Phase::Setup, || {
                Factor::with_transfers(pinned, symmetric, kind, transfers)
            })?;
            self.stats.preconditioner_builds += 1;
            self.factors.insert(System::Pressure, factor);
        }
        let pressure = self.factors.get(System::Pressure).map(|k| &k.factor);
        let timings = &mut self.timings;
        let adjoint =
            pressure.and_then(|f| timings.time(Phase::Setup, || f.transposed(transposed)));
        if let Some(adjoint) = adjoint {
            self.factors.insert(System::PressureAdjoint, adjoint?);
            self.stats.preconditioner_builds += 1;
        }
        Ok(())
    }

    /// The solve's settings: `solver.tolerance` relative to `|b|`, or with `solver.change_tolerance
    /// = c` the larger of that and `c |b - A x_0| / |b|` (`x_0` the warm start, the last step's or
    /// outer iteration's solution): a fixed reduction of the residual of the step's own change,
    /// whose size falls with the step while `|b|` does not (issue 24 item 4). One product by `A`.
    fn params_for(&self, start: Option<f64>) -> SolveParams {
        let mut params = self.model.params.linear_solve;
        if let (Some(change), Some(r0)) = (self.model.params.change_tolerance, start) {
            params.tolerance = params.tolerance.max(change * r0);
        }
        params
    }
}

/// `|b - A x| / |b|` (0 for `b = 0`).
pub(crate) fn relative_residual(a: &Csr, b: &[f64], x: &[f64]) -> f64 {
    let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if b_norm == 0.0 {
        return 0.0;
    }
    let ax = a.mul(x);
    let r0 = b
        .iter()
        .zip(&ax)
        .map(|(b, y)| (b - y) * (b - y))
        .sum::<f64>();
    r0.sqrt() / b_norm
}

/// Matrices with `max |a_ij - a_ji| <= SYMMETRIC max |a_ij|` are solved by PCG.
pub(crate) const SYMMETRIC: f64 = 1e-12;

impl Projection<'_> {
    /// `max |a_ij - a_ji| / max |a_ij|` of a system whose factor is built, recorded per system;
    /// true when PCG applies (standard operators and a symmetric matrix: images of curved
    /// walls weighted per particle are not symmetric).
    fn measure_symmetry(&mut self, a: &Csr, slot: System) -> bool {
        let on_pattern = self
            .conf
            .built_pattern()
            .and_then(|p| p.relative_asymmetry(a));
        let asym = on_pattern.unwrap_or_else(|| a.relative_asymmetry());
        let stats = &mut self.stats;
        if matches!(slot, System::Pressure | System::PressureAdjoint) {
            stats.pressure_matrix_asymmetry = stats.pressure_matrix_asymmetry.max(asym);
        } else {
            stats.viscous_matrix_asymmetry = stats.viscous_matrix_asymmetry.max(asym);
        }
        self.model.params.operators != Operators::Corrected && asym <= SYMMETRIC
    }
}
