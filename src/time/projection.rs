//! The projection of METHOD.md §5 on one configuration: eqs. (5.1)–(5.4).

use crate::boundary::conditions::{FieldSet, VelocityMap};
use crate::boundary::images::ImageValues;
use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::linalg::csr::Csr;
use crate::sph::assembly::{assemble_coupled, rhs_shift};
use crate::sph::free_surface::{normalised_laplacian, Surface};
use crate::sph::neighbourhood::Neighbourhood;
use crate::sph::wall_velocity::WallVelocity;
use crate::time::compatibility::pin_row;
use crate::time::model::{Model, PressureUpdate, StepStats};
use crate::time::preconditioners::{FactorStore, System};
use crate::time::surface_potential::surface_potential;
use crate::timings::{Phase, Timings};
use std::sync::Arc;

/// What the step knows at `t^n`, shared by all outer iterations.
pub(crate) struct StepStart {
    /// Right side of (5.1) without images: `u^n + (dt/2Re) lap u^n + dt f`, per component (not
    /// `Vec<Vec2>`: each component is the contiguous right side of its own linear system).
    pub rhs0: [Vec<f64>; 2],
    /// `dt grad phi^n`, for the tangential `u*` at rigid walls (§8).
    pub dt_gphi: Vec<Vec2>,
    /// `q^{n+1/2}`: 0 for PMIII, `P^{n-1/2} = p^{n-1/2} - Re g . x^n` for PMII.
    pub q: Option<Vec<f64>>,
    /// `grad q` on the configuration `x^n` (PMII).
    pub grad_q_n: Option<Vec<Vec2>>,
    /// Initial guesses of the first outer iteration: `u^n` per component (the solves' vectors)
    /// and `phi^n`.
    pub u_n: [Vec<f64>; 2],
    /// See `u_n`.
    pub phi_n: Vec<f64>,
    /// The free surface found on `x^n` (METHOD.md §8), kept for the outer iterations.
    pub surface: Option<Surface>,
    /// Eulerian particles: `N^n = (u^n . grad) u^n` (docs/eulerian.md (E.2)), the next step's
    /// `N^{n-1}`.
    pub advection_n: Option<Vec<Vec2>>,
    /// ALE particles: the transport velocity `v^n = u^n + du^n` (docs/eulerian.md (A.1)), the
    /// next step's `v^{n-1}`.
    pub transport_n: Option<Vec<Vec2>>,
    /// ALE particles with transported volumes: `div du^n` on `x^n` (docs/eulerian.md (A.7)),
    /// the next step's `div du^{n-1}`.
    pub volume_rate_n: Option<Vec<f64>>,
    /// `t^{n+1}`, the time the walls' velocities of `u*` and `u^{n+1}` are taken at.
    pub t_next: f64,
    /// With `time.divergence_relaxation = tau`: `exp(-dt/tau) [div u^n]` on `x^n`, the part of
    /// the last projection's leftover divergence this step keeps ((A.5)).
    pub kept_divergence: Option<Vec<f64>>,
    /// With gravity on moving particles: `x^n`, so that the pressure's gravity part is taken at
    /// the middle of each particle's path, `x^{n+1/2}`, where `p^{n+1/2}` belongs (§8's
    /// surface condition at `t^{n+1/2}`; `time::half_step_pressure`).
    pub pos_n: Option<Vec<Vec2>>,
}

/// Fields produced by one projection.
pub(crate) struct Projected {
    /// `u*` per component (the solves' vectors, the next outer iteration's guesses).
    pub ustar: [Vec<f64>; 2],
    /// `u^{n+1}`.
    pub vel: Vec<Vec2>,
    /// `phi^{n+1}`.
    pub phi: Vec<f64>,
    /// `p^{n+1/2}`.
    pub pressure: Vec<f64>,
    /// The left null vector of the singular non-symmetric pressure matrix
    /// (`time::compatibility`), the next outer iteration's first guess.
    pub left_null: Option<Vec<f64>>,
}

/// One projection's context: what it reads and the solver state it updates.
pub(crate) struct Projection<'a> {
    /// Fixed data.
    pub model: &'a Model,
    /// The configuration `x^{n,[k]}`.
    pub conf: &'a Neighbourhood,
    /// Time per phase.
    pub timings: &'a mut Timings,
    /// Preconditioner factors (IC(0)/MIC(0), ILU(0) or AMG), reused while present.
    pub factors: &'a mut FactorStore,
    /// Iteration counts.
    pub stats: &'a mut StepStats,
    /// The step, for error messages.
    pub step: usize,
    /// This step's `dt` (`Simulation::dt`).
    pub dt: f64,
    /// Particles held at `p = 0` for a negative pressure by earlier outer iterations of the step
    /// (`free_surface.positive_pressure`): the set only grows within a step, so the outer
    /// iterations converge to one set instead of switching between two.
    pub held_at_zero: &'a mut Vec<bool>,
    /// The matrices of a configuration that serves every step (fixed particles, no free
    /// surface), kept after their first assembly; `None` when each projection assembles.
    pub kept_matrices: Option<&'a mut KeptMatrices>,
    /// The pinned pressure matrix of (5.2) and its right-side shift, once assembled on `conf`
    /// (a second solve with it: (A.6)).
    pub pressure_matrix: Option<(Arc<Csr>, Vec<f64>)>,
}

/// The assembled matrices of the three systems with the scale `gamma` they were assembled with
/// (`dt / Re` for the viscous ones: a new `dt` assembles again).
#[derive(Debug, Clone, Default)]
pub struct KeptMatrices {
    slots: [Option<(f64, Arc<Csr>)>; 3],
    /// The left null vector of the pressure matrix (`time::compatibility`).
    pub(super) left_null: Option<Vec<f64>>,
}

impl KeptMatrices {
    /// Forgets every matrix (the configuration changed).
    pub fn clear(&mut self) {
        self.slots = Default::default();
        self.left_null = None;
    }
}

/// The right side of (5.2) and what the surface's Dirichlet rows need: `source` is `div u*`,
/// or with (A.5) `div u* - exp(-dt/tau) div u^n`; `div` is `div u*` itself, whose half the
/// pressure (5.4) subtracts and the surface rows' `phi` must therefore carry (§8).
#[derive(Clone, Copy)]
pub(super) struct Sources<'s> {
    /// The divergence (5.2) removes, over `dt`.
    pub source: &'s [f64],
    /// `[div u*]`.
    pub div: &'s [f64],
    /// With `time.pressure_stabilization`: (5.2)'s matrix is that of (S.3).
    pub stabilized: bool,
}

impl Projection<'_> {
    /// Eqs. (5.1)–(5.4), warm-started from `guess` (the previous outer iteration).
    pub fn run(&mut self, start: &StepStart, guess: Option<&Projected>) -> Result<Projected> {
        // images of phi (and of q for PMII): Neumann at walls and symmetry lines
        let phi_vals = self.conf.phi_values(&self.model.boundaries);
        // PMII: grad q^{n+1/2} at the midpoint of the particles' paths
        let (grad_q, grad_q_end) = self.midpoint_grad_q(start, &phi_vals).unzip();
        // (5.1) A u* = a, one SPD system per velocity component
        let ustar = self.intermediate_velocity(start, guess, grad_q.as_deref())?;
        let [ux, uy] = ustar.fields(self.conf);
        let div = self.conf.divergence(self.model.params.operators, ux, uy);
        // (5.2) -B phi = -b, b = (1/dt) div u*
        let phi_n = guess.map_or(&start.phi_n, |g| &g.phi);
        // (S.1): div u^{n+1} = C ([lap q] - [div grad q]) with the pressure stabilisation
        let grad_q_end = grad_q_end.flatten();
        let grad_q_end = grad_q_end.as_deref().or(grad_q.as_deref());
        let stabilization = match start.q.as_deref().zip(grad_q_end) {
            Some(qg) if self.model.params.pressure_stabilization.is_some() => {
                Some(self.stabilization_divergence(qg, &phi_vals))
            }
            _ => None,
        };
        let source = match start.kept_divergence.as_ref().or(stabilization.as_ref()) {
            // (A.5): div u^{n+1} = exp(-dt/tau) div u^n, not 0
            Some(kept) => div.iter().zip(kept).map(|(d, k)| d - k).collect(),
            None => div.clone(),
        };
        let l_guess = guess.and_then(|g| g.left_null.as_ref());
        let sources = Sources {
            source: &source,
            div: &div,
            stabilized: stabilization.is_some(),
        };
        let (phi, left_null) = self.potential(sources, start, phi_n.clone(), l_guess, &phi_vals)?;
        // (5.3) u^{n+1} = u* - sum_j e_ij (phi_i + phi_j)
        let vel = self.corrected_velocity(&ustar.comps, &phi, &phi_vals)?;
        // (5.4) p^{n+1/2} = q + Re phi - sum_j g_ij . (u*_i + u*_j) + K; recomputed (A.6):
        // chi in place of q
        let chi = match (self.model.params.pressure_update, &grad_q) {
            (PressureUpdate::Recomputed, Some(g)) => {
                Some(self.pressure_of_grad_q(start, g, left_null.as_ref(), &phi_vals)?)
            }
            _ => None,
        };
        let rotational = self.rotational_divergence(start, chi.is_some(), (&div, &source), &phi);
        let q = chi.as_deref().or(start.q.as_deref());
        let pressure = self.pressure(start, q, &phi, rotational.as_deref().unwrap_or(&div));
        Ok(Projected {
            ustar: ustar.comps,
            vel,
            phi,
            pressure,
            left_null,
        })
    }

    /// PMII: `grad q^{n+1/2}` with Neumann images for `q`. The particles move during the step,
    /// so it is taken at the midpoint of their paths: the mean of the gradients on `x^n` and on
    /// `x^{n+1,[k]}` (one configuration when fixed); with it the gradient on `x^{n+1,[k]}`
    /// itself (`None` when fixed: the same), whose divergence (S.1) takes.
    fn midpoint_grad_q(
        &self,
        start: &StepStart,
        phi_vals: &ImageValues,
    ) -> Option<(Vec<Vec2>, Option<Vec<Vec2>>)> {
        let (m, conf) = (self.model, self.conf);
        let fixed = m.params.motion.is_fixed();
        let (q, g_n) = start.q.as_ref().zip(start.grad_q_n.as_ref())?;
        if fixed {
            // one configuration: the midpoint gradient is the one of x^n
            return Some((g_n.clone(), None));
        }
        let g = conf.gradient(m.params.operators, conf.extend(q, phi_vals));
        let mid = g
            .iter()
            .zip(g_n)
            .map(|(a, b)| Vec2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y)));
        Some((mid.collect(), Some(g)))
    }

    /// (5.1) with `-(dt/Re) grad q^{n+1/2}` (PMII) on the right.
    fn intermediate_velocity(
        &mut self,
        start: &StepStart,
        guess: Option<&Projected>,
        grad_q: Option<&[Vec2]>,
    ) -> Result<WallVelocity> {
        let (m, conf) = (self.model, self.conf);
        let coef = self.dt / m.re;
        let set = FieldSet::Intermediate(start.t_next);
        let maps = conf.velocity_maps(&m.boundaries, set, |_, p| start.dt_gphi[p]);
        if maps.iter().any(VelocityMap::mixes) {
            return self.coupled_intermediate_velocity(start, guess, &maps, grad_q);
        }
        let ops = m.params.operators;
        // §8: the normalised kernel near the free surface
        let normalised = start
            .surface
            .as_ref()
            .and_then(|s| normalised_laplacian(conf, ops, &s.near));
        let mut ustar = [Vec::new(), Vec::new()];
        let mut values = [ImageValues::default(), ImageValues::default()];
        let mut first_matrix: Option<Arc<Csr>> = None;
        for c in 0..2 {
            let vals = conf.velocity_values(&m.boundaries, set, c, |_, p| start.dt_gphi[p]);
            let coefficients = normalised.as_deref().or(conf.laplacian_coefficients(ops));
            // (5.1)'s matrix depends on the images' signs only: where both components' agree
            // (no-slip walls, periodic sides) u_y takes u_x's matrix and kept factor
            let shared = first_matrix.take().filter(|_| vals.sign == values[0].sign);
            let slot = match shared {
                Some(_) => System::ViscousX,
                None => System::viscous(c),
            };
            let (matrix, shift) = match shared {
                Some(matrix) => {
                    let shift = self.timings.time(Phase::Assembly, || {
                        rhs_shift((&conf.list, conf.n()), &vals, coef, coefficients)
                    });
                    (matrix, shift)
                }
                None => self.system(slot, &vals, 1.0, coef, coefficients, |_| {}),
            };
            let mut rhs: Vec<f64> = start.rhs0[c]
                .iter()
                .zip(&shift)
                .map(|(a, s)| a + s)
                .collect();
            if let Some(g) = grad_q {
                rhs.iter_mut().zip(g).for_each(|(r, g)| *r -= coef * g[c]);
            }
            let mut x = guess.map_or(&start.u_n[c], |g| &g.ustar[c]).clone();
            let name = if c == 0 { "viscous u_x" } else { "viscous u_y" };
            self.stats.viscous_iterations += self.solve(&matrix, &rhs, &mut x, slot, name)?;
            self.stats.viscous_solves += 1;
            check_finite(self.step, "u*", 1, x.iter().copied())?;
            ustar[c] = x;
            values[c] = vals;
            if c == 0 {
                first_matrix = Some(matrix);
            }
        }
        Ok(WallVelocity {
            comps: ustar,
            values,
        })
    }

    /// (5.1) as one system over both components, when images mix them (symmetry on an
    /// inclined or curved wall).
    fn coupled_intermediate_velocity(
        &mut self,
        start: &StepStart,
        guess: Option<&Projected>,
        maps: &[VelocityMap],
        grad_q: Option<&[Vec2]>,
    ) -> Result<WallVelocity> {
        let (m, conf) = (self.model, self.conf);
        let coef = self.dt / m.re;
        let n = conf.n();
        let ops = m.params.operators;
        let normalised = start
            .surface
            .as_ref()
            .and_then(|s| normalised_laplacian(conf, ops, &s.near));
        let sys = self.timings.time(Phase::Assembly, || {
            let c = normalised.as_deref().or(conf.laplacian_coefficients(ops));
            assemble_coupled(&conf.list, &conf.images, maps, 1.0, coef, c)
        });
        let mut rhs: Vec<f64> = start.rhs0.concat();
        for (r, s) in rhs.iter_mut().zip(&sys.rhs_shift) {
            *r += s;
        }
        if let Some(g) = grad_q {
            for (r, value) in rhs.iter_mut().enumerate() {
                *value -= coef * g[r % n][r / n];
            }
        }
        let mut x = match guess {
            Some(g) => g.ustar.concat(),
            None => start.u_n.concat(),
        };
        let its = self.solve(
            &sys.matrix,
            &rhs,
            &mut x,
            System::ViscousX,
            "viscous (coupled)",
        )?;
        self.stats.viscous_iterations += its;
        self.stats.viscous_solves += 1;
        self.stats.coupled_viscous_solves += 1;
        check_finite(self.step, "u*", 1, x.iter().copied())?;
        let ustar = [x[..n].to_vec(), x[n..].to_vec()];
        let field: Vec<Vec2> = (0..n)
            .map(|i| Vec2::new(ustar[0][i], ustar[1][i]))
            .collect();
        let values = conf.known_velocity_values(maps, &field);
        Ok(WallVelocity {
            comps: ustar,
            values,
        })
    }

    /// Solves for `phi^{n+1}`: with a free surface, the Dirichlet values of §8 on its particles
    /// (`p^{n+1/2} = 0`, `time::surface_potential`); otherwise compatibility
    /// (`time::compatibility`) and a pinned entry when no boundary fixes `phi`. Returns `phi`
    /// and the left null vector of a singular non-symmetric matrix.
    fn potential(
        &mut self,
        sources: Sources,
        start: &StepStart,
        phi: Vec<f64>,
        l_guess: Option<&Vec<f64>>,
        vals: &ImageValues,
    ) -> Result<(Vec<f64>, Option<Vec<f64>>)> {
        match surface_potential(self.model, &self.conf.pos, start, sources.div) {
            Some(fixed) => Ok((
                self.free_surface_potential(sources, start, phi, vals, fixed)?,
                None,
            )),
            None => self.pinned_potential(sources.source, phi, l_guess, vals, sources.stabilized),
        }
    }

    /// (5.2) with walls and periodic sides only: a pinned entry removes the constants from the
    /// null space (§5) and the right side is made compatible with it. `stabilized`: the
    /// operator of the pressure-stabilised projection (S.3), singular ones bordered (S.4).
    pub(super) fn pinned_potential(
        &mut self,
        div: &[f64],
        mut phi: Vec<f64>,
        l_guess: Option<&Vec<f64>>,
        vals: &ImageValues,
        stabilized: bool,
    ) -> Result<(Vec<f64>, Option<Vec<f64>>)> {
        let m = self.model;
        let singular = Neighbourhood::phi_is_singular(&m.boundaries);
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        let pin = |a: &mut Csr| {
            if singular {
                pin_row(a, 0);
            }
        };
        let (matrix, shift) = match self.pressure_matrix.take() {
            Some(kept) => kept,
            None => self.system(System::Pressure, vals, 0.0, 2.0, coefficients, pin),
        };
        if self.model.params.pressure_update == PressureUpdate::Recomputed {
            // kept for the second solve of (A.6) only (no copy on the incremental path)
            self.pressure_matrix = Some((matrix.clone(), shift.clone()));
        }
        let dt = self.dt;
        let mut rhs: Vec<f64> = div.iter().zip(&shift).map(|(d, s)| -d / dt + s).collect();
        // kappa = 1: (S.2)'s operator is the pressure matrix
        if stabilized && self.stabilization_kappa() > 1.0 {
            self.stabilized_potential(&matrix, &rhs, &mut phi, vals, singular)?;
            // kept for (5.4)'s rotational term, [lap phi] (time::half_step_pressure)
            self.pressure_matrix = Some((matrix, shift));
            return Ok((phi, None));
        }
        let mut left_null = None;
        if singular {
            left_null = self.make_compatible(&matrix, 0, l_guess, &mut rhs)?;
        }
        self.solve_pressure(&matrix, &rhs, &mut phi)?;
        Ok((phi, left_null))
    }

    /// The matrix of system `slot` (`alpha I + gamma` times the Laplacian, images folded, then
    /// `finish`ed) and its right-hand side shift: kept from the first assembly while the
    /// particles are fixed and `gamma` is the same, only the shift computed again.
    pub(super) fn system(
        &mut self,
        slot: System,
        values: &ImageValues,
        alpha: f64,
        gamma: f64,
        coefficients: Option<&[f64]>,
        finish: impl FnOnce(&mut Csr),
    ) -> (Arc<Csr>, Vec<f64>) {
        let conf = self.conf;
        let kept = &mut self.kept_matrices;
        self.timings.time(Phase::Assembly, || {
            let reuse = kept.as_ref().and_then(|k| k.slots[slot.index()].as_ref());
            if let Some((g, matrix)) = reuse.filter(|(g, _)| *g == gamma) {
                let shift = rhs_shift((&conf.list, conf.n()), values, *g, coefficients);
                return (matrix.clone(), shift);
            }
            let sys = conf
                .pattern()
                .assemble(&conf.list, values, alpha, gamma, coefficients);
            let mut matrix = sys.matrix;
            finish(&mut matrix);
            let matrix = Arc::new(matrix);
            if let Some(k) = kept.as_mut() {
                k.slots[slot.index()] = Some((gamma, matrix.clone()));
            }
            (matrix, sys.rhs_shift)
        })
    }

    pub(super) fn solve_pressure(&mut self, a: &Csr, b: &[f64], phi: &mut [f64]) -> Result<()> {
        self.stats.pressure_iterations += self.solve(a, b, phi, System::Pressure, "pressure")?;
        self.stats.pressure_solves += 1;
        check_finite(self.step, "phi", 1, phi.iter().copied())
    }

    fn corrected_velocity(
        &self,
        ustar: &[Vec<f64>; 2],
        phi: &[f64],
        vals: &ImageValues,
    ) -> Result<Vec<Vec2>> {
        let g = self
            .conf
            .gradient(self.model.params.operators, self.conf.extend(phi, vals));
        let dt = self.dt;
        let vel: Vec<Vec2> = (0..self.conf.n())
            .map(|i| Vec2::new(ustar[0][i] - dt * g[i].x, ustar[1][i] - dt * g[i].y))
            .collect();
        check_finite(
            self.step,
            "u^{n+1}",
            2,
            vel.iter().flat_map(|v| v.to_array()),
        )?;
        Ok(vel)
    }
}

/// Fails on the first non-finite value; `per` values belong to each particle.
pub(crate) fn check_finite(
    step: usize,
    quantity: &str,
    per: usize,
    values: impl Iterator<Item = f64>,
) -> Result<()> {
    for (k, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                step,
                quantity: quantity.to_string(),
                particle: k / per,
            });
        }
    }
    Ok(())
}
