//! A rank's projection, eqs. (5.1)-(5.4) (feature `mpi`; `parallel::simulation`): the serial
//! `time::projection` on the rank's configuration, with ghosts' values before every read and
//! hypre's solves; (A.5)'s source and (A.6)'s recomputed pressure as the serial step takes
//! them.

use crate::boundary::conditions::{FieldSet, VelocityMap};
use crate::boundary::images::ImageValues;
use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::parallel::comm;
use crate::parallel::compatibility::subtract_mean;
use crate::parallel::rank_start::Start;
use crate::parallel::simulation::RankSimulation;
use crate::sph::assembly::rhs_shift;
use crate::sph::neighbourhood::Neighbourhood;
use crate::sph::wall_velocity::WallVelocity;
use crate::time::model::{PressureUpdate, StepStats};
use crate::time::projection::check_finite;
use crate::time::stabilized_pressure::div_through_maps;
use crate::timings::Phase;

/// What a projection gives the owned particles.
pub(super) struct Projected {
    pub vel: Vec<Vec2>,
    pub phi: Vec<f64>,
    pub pressure: Vec<f64>,
}

impl RankSimulation<'_> {
    /// Steps 3 and 4 of (5.1)-(5.4) on the configuration. Collective.
    pub(super) fn project(
        &mut self,
        start: &Start,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Projected> {
        let (ops, n, dt) = (self.model.params.operators, self.owned.len(), self.dt);
        let dt_gphi = self.local_vec(&start.dt_gphi)?;
        let grad_q = self.midpoint_grad_q(start)?;
        // (5.1) A u* = a
        let ustar =
            self.intermediate_velocity(start, (&dt_gphi, grad_q.as_deref()), step, stats)?;
        let [ux, uy] = ustar.fields(&self.conf);
        let div = self.conf.divergence(ops, ux, uy);
        // (A.5): div u^{n+1} = exp(-dt/tau) div u^n
        let source: Vec<f64> = match &start.kept_divergence {
            Some(kept) => div.iter().zip(kept).map(|(d, k)| d - k).collect(),
            None => div.clone(),
        };
        // (5.2)
        let vals = self.conf.phi_values(&self.model.boundaries);
        let guess = self.owned.phi.clone();
        let phi = self.potential(&source, guess, step, stats)?;
        // (5.3) u^{n+1} = u* - dt grad phi
        let g = self.conf.gradient(ops, self.conf.extend(&phi, &vals));
        let vel: Vec<Vec2> = (0..n)
            .map(|i| {
                Vec2::new(
                    ustar.comps[0][i] - dt * g[i].x,
                    ustar.comps[1][i] - dt * g[i].y,
                )
            })
            .collect();
        let values = vel.iter().flat_map(|v| v.to_array());
        let bad = check_finite(step, "u^{n+1}", 2, values)
            .err()
            .map(|e| e.to_string());
        comm::agree(self.ranks.comm, bad)?;
        stats.max_divergence = self.max_divergence(&vel)?;
        // (A.6): chi in place of q
        let recomputed = self.model.params.pressure_update == PressureUpdate::Recomputed;
        let chi = match (&grad_q, recomputed) {
            (Some(g), true) => Some(self.pressure_of_grad_q(start, (&dt_gphi, g), step, stats)?),
            _ => None,
        };
        // (5.4)'s rotational term: with (A.5) the step's own change (A.5')
        let rotational = match (&start.kept_divergence, &start.q) {
            (Some(_), Some(_)) if chi.is_none() => &source,
            _ => &div,
        };
        let q = chi.as_ref().or(start.q.as_ref());
        let pressure = self.pressure(start, q, &phi, rotational);
        Ok(Projected {
            vel,
            phi: phi[..n].to_vec(),
            pressure,
        })
    }

    /// PMII's `grad q^{n+1/2}`: on fixed particles that of `x^n`, on moving ones the mean of
    /// the gradients on `x^n` and on the configuration of `x^{n+1}`. Collective.
    fn midpoint_grad_q(&self, start: &Start) -> Result<Option<Vec<Vec2>>> {
        let (Some(q), Some(g_n)) = (&start.q, &start.grad_q_n) else {
            return Ok(None);
        };
        if self.model.params.motion.is_fixed() {
            return Ok(Some(g_n.clone()));
        }
        let vals = self.conf.phi_values(&self.model.boundaries);
        let ops = self.model.params.operators;
        let g = self
            .conf
            .gradient(ops, self.conf.extend(&self.local(q)?, &vals));
        let mid = g.iter().zip(g_n);
        Ok(Some(
            mid.map(|(a, b)| Vec2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y)))
                .collect(),
        ))
    }

    /// (5.1) with `-(dt/Re) grad q` (PMII) on the right, one distributed solve per component
    /// (the matrix kept while the configuration and `dt` are the same); `u*` with its ghosts.
    /// `dt_gphi`: `dt grad phi^n` at every local point. Collective.
    fn intermediate_velocity(
        &mut self,
        start: &Start,
        (dt_gphi, grad_q): (&[Vec2], Option<&[Vec2]>),
        step: usize,
        stats: &mut StepStats,
    ) -> Result<WallVelocity> {
        let (m, n) = (&self.model, self.owned.len());
        let coef = self.dt / m.re;
        let set = FieldSet::Intermediate(self.t + self.dt);
        let maps = self
            .conf
            .velocity_maps(&m.boundaries, set, |_, p| dt_gphi[p]);
        if maps.iter().any(VelocityMap::mixes) {
            return Err(Error::Distributed {
                message: "walls whose images couple the velocity components (symmetry on an \
                          inclined or curved wall) do not run on several ranks yet"
                    .into(),
            });
        }
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        let points = (&self.conf.list, self.conf.n());
        let mut comps = [Vec::new(), Vec::new()];
        let mut values = [ImageValues::default(), ImageValues::default()];
        for c in 0..2 {
            let vals = self
                .conf
                .velocity_values(&m.boundaries, set, c, |_, p| dt_gphi[p]);
            if self.viscous[c].as_ref().is_none_or(|k| k.gamma != coef) {
                let (rows, _) = self
                    .numbering
                    .assemble(&self.conf, &vals, 1.0, coef, coefficients);
                let keep = || self.ranks.keep(&self.numbering, &rows, coef);
                self.viscous[c] = Some(self.charge(Phase::Setup, keep)?);
            }
            let shift = rhs_shift(points, &vals, coef, coefficients);
            let mut rhs: Vec<f64> = (0..n).map(|i| start.rhs0[c][i] + shift[i]).collect();
            if let Some(g) = grad_q {
                rhs.iter_mut().zip(g).for_each(|(r, g)| *r -= coef * g[c]);
            }
            let mut x = start.u_n[c].clone();
            let system = self.viscous[c].as_ref().expect("assembled above");
            let name = if c == 0 { "viscous u_x" } else { "viscous u_y" };
            let how = (m.params.linear_solve, step, name);
            let solve = || self.ranks.solve(system, &rhs, &mut x, how);
            stats.viscous_iterations += self.charge(Phase::ViscousSolve, solve)?;
            stats.viscous_solves += 1;
            comps[c] = self.local(&x)?;
            values[c] = vals;
        }
        Ok(WallVelocity { comps, values })
    }

    /// (5.2) with the pinned pressure matrix (assembled once per configuration), the right
    /// side `-(1/dt) source` plus the images' shift made compatible, from `guess`; `phi` with
    /// its ghosts. Collective.
    fn potential(
        &mut self,
        source: &[f64],
        guess: Vec<f64>,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Vec<f64>> {
        let m = &self.model;
        let vals = self.conf.phi_values(&m.boundaries);
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        if self.pressure.is_none() {
            let singular = Neighbourhood::phi_is_singular(&m.boundaries);
            let how = (coefficients, singular);
            let params = m.params.linear_solve;
            let build = || (self.ranks).pressure(&self.numbering, &self.conf, &vals, how, params);
            let system = self.charge(Phase::Setup, build)?;
            self.pressure = Some(system);
        }
        let points = (&self.conf.list, self.conf.n());
        let shift = rhs_shift(points, &vals, 2.0, coefficients);
        let dt = self.dt;
        let mut rhs: Vec<f64> = source
            .iter()
            .zip(&shift)
            .map(|(d, s)| -d / dt + s)
            .collect();
        let pressure = self.pressure.as_ref().expect("assembled above");
        pressure.make_compatible(self.ranks.comm, self.numbering.n(), &mut rhs);
        let mut phi = guess;
        let how = (m.params.linear_solve, step, "pressure");
        let solve = || self.ranks.solve(&pressure.system, &rhs, &mut phi, how);
        stats.pressure_iterations += self.charge(Phase::PressureSolve, solve)?;
        stats.pressure_solves += 1;
        self.local(&phi)
    }

    /// `chi` of (A.6): `[lap chi] = [div grad q]`, `grad q` (owned) the midpoint gradient
    /// (5.1) used, seen through the linear part of `u*`'s image maps, with (5.2)'s matrix and
    /// compatibility, from `q`. Collective.
    fn pressure_of_grad_q(
        &mut self,
        start: &Start,
        (dt_gphi, grad_q): (&[Vec2], &[Vec2]),
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Vec<f64>> {
        let m = &self.model;
        let set = FieldSet::Intermediate(self.t + self.dt);
        let maps = self
            .conf
            .velocity_maps(&m.boundaries, set, |_, p| dt_gphi[p]);
        let g = self.local_vec(grad_q)?;
        let div = div_through_maps(m, &self.conf, &maps, &g);
        let source: Vec<f64> = div.iter().map(|d| d * self.dt).collect();
        let guess = start.q.clone().expect("PMII");
        let chi = self.potential(&source, guess, step, stats)?;
        Ok(chi[..self.owned.len()].to_vec())
    }

    /// (5.4) `p^{n+1/2} = q + Re phi - (1/2) div + Re g . x^{n+1/2}`, its mean removed over
    /// all ranks when no boundary fixes `phi`. Collective when it removes the mean.
    fn pressure(&self, start: &Start, q: Option<&Vec<f64>>, phi: &[f64], div: &[f64]) -> Vec<f64> {
        let m = &self.model;
        let moving = !m.params.motion.is_fixed();
        let mut p: Vec<f64> = (0..self.owned.len())
            .map(|i| {
                let x = self.owned.pos[i];
                let mid = match moving {
                    true => x - m.domain.min_image(x, start.pos_n[i]) * 0.5,
                    false => x,
                };
                let q = q.map_or(0.0, |q| q[i]);
                q + m.re * phi[i] - 0.5 * div[i] + m.gravity_pressure(mid)
            })
            .collect();
        if Neighbourhood::phi_is_singular(&m.boundaries) {
            subtract_mean(self.ranks.comm, self.numbering.n(), &mut p);
        }
        p
    }

    /// `max |[div u^{n+1}]|` over all ranks, with the walls' values of `u^{n+1}` at `t^{n+1}`
    /// (as `time::step`'s). Collective.
    fn max_divergence(&self, vel: &[Vec2]) -> Result<f64> {
        let (m, conf) = (&self.model, &self.conf);
        let u = conf.velocity_with_walls(&m.boundaries, &self.local_vec(vel)?, self.t + self.dt);
        let [ux, uy] = u.fields(conf);
        let div = conf.divergence(m.params.operators, ux, uy);
        let mine = div.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        Ok(comm::max(self.ranks.comm, mine))
    }
}
