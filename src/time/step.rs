//! One time step of METHOD.md §2, §5 and §6: PMIII or PMII projection with Crank–Nicolson
//! viscosity and the implicit position update.

use crate::boundary::tangents::ImageMethod;
use crate::error::{Error, Result};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::free_surface::{along_surface, Surface};
use crate::sph::neighbourhood::Reuse;
use crate::sph::neighbourhood::{ImageChoices, Neighbourhood};
use crate::sph::particles::Particles;
use crate::sph::skin::SkinList;
use crate::time::ale::{advanced_positions, transported_volumes};
use crate::time::model::{AdvectionScheme, Model, Motion, ParticleVolumes, StepStats};
use crate::time::open_flux::InflowState;
use crate::time::position::{update_positions, Trajectory};
use crate::time::preconditioners::FactorStore;
use crate::time::projection::{check_finite, KeptMatrices, Projected, Projection, StepStart};
use crate::time::shifting::{carry, limit_at_walls, shifts, ShiftParams};
use crate::timings::{Phase, Timings};

/// A simulation: the model, the particles and the time reached (the linear solver settings are
/// `[solver]`, `StepParams::linear_solve`).
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Fixed data.
    pub model: Model,
    /// Particle state at `t`.
    pub particles: Particles,
    /// Current time.
    pub t: f64,
    /// Steps done.
    pub steps: usize,
    /// Time spent per phase.
    pub timings: Timings,
    /// The `dt` of the last step (0 before the first): the Adams–Bashforth weights of (E.3).
    pub last_dt: f64,
    /// The step the next [`Simulation::step`] takes: `time.dt` (`StepParams::dt`), or with
    /// `time.adaptive` the step the run sets before each step (run state: the model is not
    /// written to).
    pub dt: f64,
    frozen: Option<Neighbourhood>,
    /// Factors of the viscous x, viscous y and pressure matrices (`time::preconditioners`).
    factors: FactorStore,
    /// Verlet candidates of the neighbour search (`particles.neighbour_skin > 0`): one for the
    /// configurations `x^n`, one for the outer iterations (whose images follow the choices made
    /// on `x^n`, in another order).
    skins: Option<[SkinList; 2]>,
    /// `free_surface.positive_pressure`: particles given `p = 0` for a negative pressure in
    /// this step's projections, kept for its later outer iterations.
    held_at_zero: Vec<bool>,
    /// The matrices of the kept configuration (fixed particles without a free surface).
    kept_matrices: KeptMatrices,
    /// Where the inflows' next particles stand (`time::open_flux`; empty without them).
    pub inflow: InflowState,
}

impl Simulation {
    /// A simulation at `t = 0` for `particles`.
    pub fn new(model: Model, particles: Particles) -> Self {
        let dt = model.params.dt;
        let inflow = (model.open.as_ref())
            .map_or_else(InflowState::default, |o| o.initial_state(&particles.pos));
        Self {
            inflow,
            factors: FactorStore::new(model.params.reuse_hierarchy),
            skins: (model.params.neighbour_skin > 0.0).then(|| {
                [0, 1].map(|_| SkinList::new(model.params.neighbour_skin * model.dx, model.domain))
            }),
            model,
            particles,
            t: 0.0,
            steps: 0,
            timings: Timings::default(),
            last_dt: 0.0,
            dt,
            frozen: None,
            held_at_zero: Vec::new(),
            kept_matrices: KeptMatrices::default(),
        }
    }

    /// The configuration of `pos`, its images chosen on `like` if given (outer iterations),
    /// the particles carrying the volumes of `particles.volumes` (A.7).
    fn configure(&mut self, pos: Vec<Vec2>, like: Option<&ImageChoices>) -> Neighbourhood {
        match self.model.params.volumes {
            ParticleVolumes::Uniform => self.configure_with(pos, like, None),
            ParticleVolumes::Transported => {
                let volumes = std::mem::take(&mut self.particles.volumes);
                let own = (!volumes.is_empty()).then_some(volumes.as_slice());
                let conf = self.configure_with(pos, like, own);
                self.particles.volumes = volumes;
                conf
            }
            ParticleVolumes::NumberDensity => {
                let mut conf = self.configure_with(pos, like, None);
                conf.use_number_density_volumes();
                conf
            }
        }
    }

    /// [`Simulation::configure`] with the particles' own volumes `volumes` (`None`: uniform).
    fn configure_with(
        &mut self,
        pos: Vec<Vec2>,
        like: Option<&ImageChoices>,
        volumes: Option<&[f64]>,
    ) -> Neighbourhood {
        let m = &self.model;
        let v = self.particles.volume;
        let (d, b, i, k) = (&m.domain, &m.boundaries, &m.images, &m.kernel);
        let slot = usize::from(like.is_some());
        let reuse = Reuse {
            choices: like,
            skin: self.skins.as_mut().map(|s| &mut s[slot]),
            volumes,
        };
        self.timings.time(Phase::Neighbours, || {
            Neighbourhood::build(pos, d, b, i, k, v, reuse)
        })
    }

    /// The free-surface flags of the current particles (METHOD.md §8; for the first frame: each
    /// step finds them again on its `x^n`).
    pub fn find_surface(&mut self) {
        let Some(params) = self.model.free_surface else {
            return;
        };
        let conf = self.configure(self.particles.pos.clone(), None);
        self.particles.surface = Surface::find(&conf.list, &self.model.kernel, params).on;
    }

    /// A checkpoint's step: forgets the state a checkpoint does not store and a restart could
    /// not rebuild (the multigrid hierarchies kept across steps, built on earlier matrices), so
    /// the run continues as one restarted here does, bit for bit.
    pub fn at_checkpoint(&mut self) {
        self.factors.drop_kept_hierarchies();
    }

    /// Neighbour candidate searches and lists built from candidates without one, so far.
    pub fn neighbour_searches(&self) -> (usize, usize) {
        self.skins.as_ref().map_or((0, 0), |s| {
            (s[0].searches + s[1].searches, s[0].reuses + s[1].reuses)
        })
    }

    /// Advances from `t^n` to `t^{n+1}`.
    pub fn step(&mut self) -> Result<StepStats> {
        let step = self.steps + 1;
        let mut stats = StepStats::default();
        check_finite(
            step,
            "u^n",
            2,
            self.particles.vel.iter().flat_map(|v| v.to_array()),
        )?;
        // (0) memory order along the Morton curve, every `sort_interval` steps
        self.resort(&mut stats);
        // (0') moving particles: the inflows' new particles of the last step created, those
        // about to leave through an open boundary removed
        self.exchange_at_open_boundaries(&mut stats);
        // transported volumes (A.7) start from the lattice's
        let transported = self.model.params.volumes == ParticleVolumes::Transported;
        if transported && self.particles.volumes.is_empty() {
            self.particles.volumes = vec![self.particles.volume; self.particles.len()];
        }
        // (1) configuration at t^n (kept, with its preconditioners, when particles are fixed;
        // for ALE particles the last step's end configuration)
        let conf_n = match self.frozen.take() {
            Some(c) => c,
            None => {
                self.factors.new_configuration();
                self.kept_matrices.clear();
                self.configure(self.particles.pos.clone(), None)
            }
        };
        // (S.6) before the first step: the initial velocity made to meet the stabilisation
        self.start_consistently(&conf_n, step, &mut stats)?;
        // (2) the explicit half of Crank–Nicolson (5.1), with Eulerian particles N^n (E.2) and
        // N^{n+1/2} (E.3); (3) dt grad phi^n (§8) and q^{n+1/2} (§2)
        // f^{n+1/2} at x^n, checked finite (a case expression may not be, later in time)
        let t_half = self.t + 0.5 * self.dt;
        let force = self
            .model
            .body_force
            .checked_at(&self.particles.pos, t_half)?;
        let mut start = self.step_start(&conf_n, force);
        let advection_n = start.advection_n.take();
        let transport_n = start.transport_n.take();
        let volume_rate_n = start.volume_rate_n.take();
        // the step's positivity set starts empty (its buffer is kept across steps)
        self.held_at_zero.clear();
        self.held_at_zero.resize(self.particles.len(), false);
        stats.surface_particles = start.surface.as_ref().map_or(0, Surface::count);
        let (pos, out) = match self.model.params.motion {
            Motion::Frozen | Motion::Eulerian => {
                let advection = advection_n.as_deref();
                self.advance_fixed(conf_n, &mut start, advection, step, &mut stats)?
            }
            Motion::Ale => {
                drop(conf_n);
                let rates = (transport_n.as_deref(), volume_rate_n.as_deref());
                self.advance_ale(rates, &start, step, &mut stats)?
            }
            Motion::Lagrangian => self.advance_lagrangian(conf_n, &start, step, &mut stats)?,
        };
        // (6) accept x^{n+1}, u^{n+1}, phi^{n+1}, p^{n+1/2}
        self.accept(pos, out, start.surface, advection_n, transport_n);
        if let Some(rate) = volume_rate_n {
            self.particles.volume_rate = rate;
        }
        self.last_dt = self.dt;
        self.t += self.dt;
        self.steps = step;
        Ok(stats)
    }

    /// (0') of the step, with moving particles and open boundaries: the particles that would
    /// leave the fluid through one in this step are removed and those the inflows' flux
    /// brought in over the last step are created (`time::open_flux`); a changed set drops
    /// what a re-sort drops.
    fn exchange_at_open_boundaries(&mut self, stats: &mut StepStats) {
        let Some(open) = &self.model.open else {
            return;
        };
        // one step ahead: no particle crosses an open boundary within the step's
        // configurations (ALE's x^{n+1}, the outer iterations'), which stopped their solves
        let span = ((self.t - self.last_dt, self.last_dt), self.dt);
        let (removed, created) = open.exchange(&mut self.particles, &mut self.inflow, span);
        if removed + created > 0 {
            self.forget_configuration();
            self.factors.clear();
        }
        stats.particles_removed += removed;
        stats.particles_created += created;
    }

    /// Drops the kept configuration, its matrices and neighbour candidates (the particles'
    /// order or number changed; the caller decides what becomes of the factors).
    fn forget_configuration(&mut self) {
        self.frozen = None;
        self.kept_matrices.clear();
        self.skins.iter_mut().flatten().for_each(SkinList::forget);
    }

    /// Fixed particles: (4) (5.1)-(5.4) once on `x^n`, whose configuration serves the next step;
    /// with Heun's advection (E.5) first a predictor projection with `N^n`, then the corrector's
    /// from `N(u~^{n+1})`, warm-started by the predictor.
    fn advance_fixed(
        &mut self,
        conf_n: Neighbourhood,
        start: &mut StepStart,
        advection_n: Option<&[Vec2]>,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<(Vec<Vec2>, Projected)> {
        let heun = self.model.params.advection == AdvectionScheme::Heun;
        let out = match advection_n {
            Some(n_now) if heun => {
                let predicted = self.project(&conf_n, start, None, step, stats)?;
                self.heun_corrected_rhs(&conf_n, start, n_now, &predicted.vel);
                self.project_once(conf_n, (start, Some(&predicted)), step, stats)?
            }
            _ => self.project_once(conf_n, (start, None), step, stats)?,
        };
        Ok((self.particles.pos.clone(), out))
    }

    /// (4) (5.1)-(5.4) once on `conf` (from the guess of an earlier projection of the step, if
    /// any), which is kept as the next step's `x^n`.
    fn project_once(
        &mut self,
        conf: Neighbourhood,
        (start, guess): (&StepStart, Option<&Projected>),
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Projected> {
        let out = self.project(&conf, start, guess, step, stats)?;
        stats.max_divergence = self.max_divergence(&conf, &out.vel, start);
        self.frozen = Some(conf);
        Ok(out)
    }

    /// ALE particles: x^{n+1} by (A.3) from the transport velocities (and with transported
    /// volumes V^{n+1} by (A.7) from the rates `div du`), then (4) (5.1)-(5.4) once on
    /// x^{n+1}; its configuration is the next step's x^n.
    fn advance_ale(
        &mut self,
        (transport_n, volume_rate_n): (Option<&[Vec2]>, Option<&[f64]>),
        start: &StepStart,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<(Vec<Vec2>, Projected)> {
        let pos = self.ale_positions(transport_n, stats);
        let p = &self.particles;
        let volumes = volume_rate_n.map(|now| {
            let rates = (now, p.volume_rate.as_slice());
            transported_volumes(&p.volumes, rates, self.dt, self.last_dt)
        });
        self.factors.new_configuration();
        let conf = match &volumes {
            Some(v) => self.configure_with(pos.clone(), None, Some(v)),
            None => self.configure(pos.clone(), None),
        };
        let out = self.project_once(conf, (start, None), step, stats)?;
        // the step can no longer fail: x^{n+1}'s volumes are the particles'
        let kept = self.frozen.as_ref().and_then(Neighbourhood::own_volumes);
        if let Some(v) = kept {
            self.particles.volumes = v.to_vec();
        }
        Ok((pos, out))
    }

    /// Lagrangian particles: (4) the outer iterations of (5.1)-(5.4) and §6 on the images
    /// chosen on `x^n`, (5) the optional shifting, and the wall distance kept.
    fn advance_lagrangian(
        &mut self,
        conf_n: Neighbourhood,
        start: &StepStart,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<(Vec<Vec2>, Projected)> {
        let choices = conf_n.image_choices();
        // x^n's configuration has served: freed before the outer iterations build theirs
        drop(conf_n);
        let (pos, out, conf) = self.iterate_positions(start, choices.as_ref(), step, stats)?;
        stats.max_divergence = self.max_divergence(&conf, &out.vel, start);
        let (pos, out) = match self.model.params.shifting {
            // (5) optional Fickian shifting on the last configuration (time::shifting)
            Some(sp) => self.shift(&conf, pos, out, sp, start.surface.as_ref()),
            None => (pos, out),
        };
        check_finite(step, "position", 2, pos.iter().flat_map(|p| p.to_array()))?;
        Ok((self.keep_inside(pos, stats), out))
    }

    /// (6) The step's fields become the particles' (and the histories of (E.3) and (A.3)).
    fn accept(
        &mut self,
        pos: Vec<Vec2>,
        out: Projected,
        surface: Option<Surface>,
        advection_n: Option<Vec<Vec2>>,
        transport_n: Option<Vec<Vec2>>,
    ) {
        self.particles.pos = pos;
        let last = std::mem::replace(&mut self.particles.vel, out.vel);
        if self.model.params.keep_last_velocity {
            self.particles.last_velocity = last;
        }
        self.particles.phi = out.phi;
        self.particles.pressure = out.pressure;
        self.particles.surface = surface.map(|s| s.on).unwrap_or_default();
        if let Some(a) = advection_n {
            self.particles.advection = a;
        }
        if let Some(v) = transport_n {
            self.particles.transport = v;
        }
    }

    /// Re-sorts the particles by cell (Morton order) when the step count is a multiple of
    /// `sort_interval`; a changed order drops the kept configuration and its matrices and
    /// carries the multigrid hierarchies over to the new order.
    fn resort(&mut self, stats: &mut StepStats) {
        let every = self.model.params.sort_interval;
        if every == 0 || !self.steps.is_multiple_of(every) {
            return;
        }
        let (lo, cell) = (self.model.domain.lo, self.model.kernel.support());
        if let Some(order) = self.particles.sort_by_cells(lo, cell) {
            self.forget_configuration();
            self.factors.renumber(&order);
            stats.resorts += 1;
        }
    }

    /// ALE particles' `x^{n+1}` by (A.3) from `v^n` and the last step's `v^{n-1}`, kept off
    /// the walls as every step's end positions are ([`Self::keep_inside`]).
    fn ale_positions(&self, v_n: Option<&[Vec2]>, stats: &mut StepStats) -> Vec<Vec2> {
        let p = &self.particles;
        let v_n = v_n.unwrap_or(&p.vel);
        let (dt, last_dt) = (self.dt, self.last_dt);
        let pos = advanced_positions(&self.model.domain, &p.pos, v_n, &p.transport, dt, last_dt);
        self.keep_inside(pos, stats)
    }

    /// [`kept_inside`] of the step's end positions `pos`, counted in the step's statistics.
    fn keep_inside(&self, pos: Vec<Vec2>, stats: &mut StepStats) -> Vec<Vec2> {
        let (pos, corrections) = kept_inside(&self.model, &self.particles.pos, pos);
        stats.wall_corrections += corrections;
        pos
    }

    /// The outer iterations of METHOD.md §6.
    fn iterate_positions(
        &mut self,
        start: &StepStart,
        choices: Option<&ImageChoices>,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<(Vec<Vec2>, Projected, Neighbourhood)> {
        let (dt, dx) = (self.dt, self.model.dx);
        // (4) x^{n,[0]} = x^n + dt u^n
        let first = self.particles.pos.iter().zip(&self.particles.vel);
        let first = first.map(|(&x, &u)| self.model.domain.wrap(x + u * dt));
        let mut conf = self.configure(first.collect(), choices);
        let mut previous: Option<Projected> = None;
        loop {
            // (4.1-4.4) eqs. (5.1)-(5.4) on x^{n,[k]}, warm-started from iteration k-1
            let out = self.project(&conf, start, previous.as_ref(), step, stats)?;
            // (4.5) Broyden per particle: x^{n,[k+1]} from g_i(z) = 0
            let next = self.move_particles(&conf, &out.vel, step, stats)?;
            let change = max_displacement(&self.model.domain, &next, &conf.pos);
            if tracing::enabled!(tracing::Level::DEBUG) {
                self.log_largest_move(step, stats.position_iterations, &conf, &next, &out);
            }
            if change <= self.model.params.position_tolerance * dx {
                return Ok((next, out, conf));
            }
            if stats.position_iterations >= self.model.params.max_position_iterations {
                let n = stats.position_iterations;
                let message = format!("{n} outer iterations, last change {:.3e} dx", change / dx);
                return Err(Error::PositionDiverged { step, message });
            }
            // the old configuration is freed before the next one is built (peak memory)
            drop(conf);
            conf = self.configure(next, choices);
            previous = Some(out);
        }
    }

    /// `-vv`: the particle that moved most in outer iteration `k` (where a step that does not
    /// converge is stuck).
    fn log_largest_move(
        &self,
        step: usize,
        k: usize,
        conf: &Neighbourhood,
        to: &[Vec2],
        out: &Projected,
    ) {
        let (domain, from) = (&self.model.domain, &conf.pos);
        let (i, d) = (0..to.len())
            .map(|i| (i, max_displacement(domain, &to[i..=i], &from[i..=i])))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let change_dx = d / self.model.dx;
        let row = conf.list.row(i);
        let images = row.iter().filter(|p| p.j as usize >= conf.n()).count();
        let (u, phi) = (out.vel[i], out.phi[i]);
        tracing::debug!(step, k, particle = i, at = ?from[i], to = ?to[i], change_dx,
            neighbours = row.len() - images, images, u = ?u, phi);
    }

    /// `max_i |[div u^{n+1}]_i|` on the configuration the last projection ran on, with the wall
    /// values of `u^{n+1}`, over the particles that are not on a free surface (whose `phi` is
    /// fixed by §8, not by `div u = 0`).
    fn max_divergence(&mut self, conf: &Neighbourhood, vel: &[Vec2], start: &StepStart) -> f64 {
        let mut timings = std::mem::take(&mut self.timings);
        let max = timings.time(Phase::Assembly, || self.divergence_of(conf, vel, start));
        self.timings = timings;
        max
    }

    fn divergence_of(&self, conf: &Neighbourhood, vel: &[Vec2], start: &StepStart) -> f64 {
        let div = self.divergence_field(conf, vel);
        let on = start.surface.as_ref().map(|s| s.on.as_slice());
        div.iter()
            .enumerate()
            .filter(|(i, _)| on.is_none_or(|on| !on[*i]))
            .fold(0.0, |a, (_, d)| a.max(d.abs()))
    }

    /// `[div u]_i` on `conf` with the wall values of `vel`.
    fn divergence_field(&self, conf: &Neighbourhood, vel: &[Vec2]) -> Vec<f64> {
        let m = &self.model;
        let u = conf.velocity_with_walls(&m.boundaries, vel, self.t + self.dt);
        let [ux, uy] = u.fields(conf);
        conf.divergence(m.params.operators, ux, uy)
    }

    /// Shifts the accepted particles and carries `u`, `p` and `phi` with them.
    fn shift(
        &mut self,
        conf: &Neighbourhood,
        pos: Vec<Vec2>,
        mut out: Projected,
        params: ShiftParams,
        surface: Option<&Surface>,
    ) -> (Vec<Vec2>, Projected) {
        let m = &self.model;
        let (kernel, dx, dt) = (m.kernel, m.dx, self.dt);
        self.timings.time(Phase::PositionUpdate, || {
            let mut dr = shifts(&conf.list, &kernel, (dx, dt), &out.vel, params, &|_| 1.0);
            limit_at_walls(&m.images, params, (dx, kernel.support()), &pos, &mut dr);
            // nor through the free surface: near it only the part along it is kept
            if let Some(s) = surface {
                for (i, d) in dr.iter_mut().enumerate().filter(|(i, _)| s.near[*i]) {
                    *d = along_surface(&conf.list, s, i, *d);
                }
            }
            let u = conf.velocity_with_walls(&m.boundaries, &out.vel, self.t + self.dt);
            let carried = u.fields(conf).map(|f| carry(&conf.list, f, &dr));
            out.vel = carried[0]
                .iter()
                .zip(&carried[1])
                .map(|(&a, &b)| Vec2::new(a, b))
                .collect();
            let phi_vals = conf.phi_values(&m.boundaries);
            out.pressure = carry(&conf.list, conf.extend(&out.pressure, &phi_vals), &dr);
            out.phi = carry(&conf.list, conf.extend(&out.phi, &phi_vals), &dr);
            let pos = pos
                .iter()
                .zip(&dr)
                .map(|(&x, &d)| m.domain.wrap(x + d))
                .collect();
            (pos, out)
        })
    }

    fn project(
        &mut self,
        conf: &Neighbourhood,
        start: &StepStart,
        guess: Option<&Projected>,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Projected> {
        let keep = self.model.params.motion.is_fixed() && self.model.free_surface.is_none();
        let mut projection = Projection {
            kept_matrices: keep.then_some(&mut self.kept_matrices),
            model: &self.model,
            conf,
            timings: &mut self.timings,
            factors: &mut self.factors,
            stats,
            step,
            dt: self.dt,
            held_at_zero: &mut self.held_at_zero,
            pressure_matrix: None,
        };
        projection.run(start, guess)
    }

    /// (S.6) (docs/eulerian.md): with `time.pressure_stabilization`, before the first step and
    /// with a given initial pressure, `u^0` gains the gradient that makes it meet (S.1).
    fn start_consistently(
        &mut self,
        conf: &Neighbourhood,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<()> {
        let p = &self.particles;
        let given = p.pressure.iter().any(|&v| v != 0.0);
        if self.steps != 0 || self.model.params.pressure_stabilization.is_none() || !given {
            return Ok(());
        }
        let m = &self.model;
        let p0: Vec<f64> = p
            .pressure
            .iter()
            .zip(&p.pos)
            .map(|(q, x)| q - m.gravity_pressure(*x))
            .collect();
        let keep = m.params.motion.is_fixed() && m.free_surface.is_none();
        let mut projection = Projection {
            kept_matrices: keep.then_some(&mut self.kept_matrices),
            model: &self.model,
            conf,
            timings: &mut self.timings,
            factors: &mut self.factors,
            stats,
            step,
            dt: self.dt,
            held_at_zero: &mut self.held_at_zero,
            pressure_matrix: None,
        };
        self.particles.vel = projection.consistent_start(&p0, &self.particles.vel, self.t)?;
        Ok(())
    }

    /// METHOD.md §6 for every particle on configuration `conf`.
    fn move_particles(
        &mut self,
        conf: &Neighbourhood,
        vel: &[Vec2],
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Vec<Vec2>> {
        let m = &self.model;
        let u_next = conf.velocity_with_walls(&m.boundaries, vel, self.t + self.dt);
        let traj = Trajectory {
            x_n: &self.particles.pos,
            u_n: &self.particles.vel,
            u_next: u_next.fields(conf),
            dt: self.dt,
            rule: m.params.position_rule,
        };
        let params = m.params.broyden;
        let (domain, dx) = (m.domain, m.dx);
        let update = self.timings.time(Phase::PositionUpdate, || {
            update_positions(conf, &domain, &traj, dx, params)
        });
        let update = update.map_err(|i| Error::PositionDiverged {
            step,
            message: format!(
                "Broyden did not converge for particle {i} in {} iterations",
                params.max_iterations
            ),
        })?;
        stats.position_iterations += 1;
        stats.broyden_iterations = stats.broyden_iterations.max(update.max_iterations);
        Ok(update.pos)
    }
}

fn max_displacement(domain: &Domain, a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&p, &q)| domain.min_image(p, q).norm())
        .fold(0.0, f64::max)
}

/// A safeguard beyond METHOD.md, for walls with markers: a particle may not end a step closer
/// to the tangent of its nearest marker than `boundary.min_wall_distance` dx (or than it
/// started the step at `start`, if the lattice put it closer); one that does is put back at
/// that distance along the marker's normal. Returns the positions and how many were put back.
pub(crate) fn kept_inside(model: &Model, start: &[Vec2], mut pos: Vec<Vec2>) -> (Vec<Vec2>, usize) {
    let ImageMethod::Tangents(walls) = &model.images else {
        return (pos, 0);
    };
    let (dx, reach) = (model.dx, model.kernel.support());
    let mut corrections = 0;
    for (p, start) in pos.iter_mut().zip(start) {
        // an open boundary lets the particle out (removed at the next step's start, (0'))
        let Some((d, n)) = walls.closed_wall_distance(*p, reach) else {
            continue;
        };
        let before = (walls.closed_wall_distance(*start, reach)).map_or(f64::MAX, |b| b.0);
        let least = (model.params.min_wall_distance * dx).min(before.max(1e-3 * dx));
        if d < least {
            let push = least - d;
            *p = model.domain.wrap(*p - n * push);
            corrections += 1;
        }
    }
    (pos, corrections)
}
