//! The loop of a run, step by step: what it carries between steps (totals, the kinetic-energy
//! history, the writer, the steady-state time) and what it records after each step.

use super::summary::summarize;
use super::writer::{kinetic_energy, step_row, write_row, Writer};
use super::{
    check_speed, energy_rate, errors_now, finished, in_folder, next_step_size, RunOptions, Summary,
    STEADY_WINDOW,
};
use crate::case::settings::CaseSettings;
use crate::case::setup::setup;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::io::checkpoint::Checkpoint;
use crate::io::history::ErrorRow;
use crate::time::model::StepStats;
use crate::time::step::Simulation;
use crate::time::step_size::check_resolved;
use std::time::Instant;

/// A run between two steps.
pub(super) struct RunLoop<'a> {
    cfg: &'a CaseSettings,
    exact: Option<Box<dyn ExactSolution>>,
    pub solver: Simulation,
    /// Counts summed over the steps done (with a restart: since the run began).
    total: StepStats,
    /// `(t, KE)` after every step, for the steady-state test.
    energy: Vec<(f64, f64)>,
    writer: Option<Writer>,
    pub steady_at: Option<f64>,
    /// Wall time inside the steps.
    step_seconds: f64,
    /// The smallest and largest `dt` taken.
    dt_range: (f64, f64),
    /// The first step this run takes.
    pub first: usize,
}

impl<'a> RunLoop<'a> {
    /// The case set up (or restored from `opts.restart`), its first frame written.
    pub fn start(cfg: &'a CaseSettings, opts: &RunOptions) -> Result<Self> {
        Self::start_with_pieces(cfg, opts, 1)
    }

    /// [`Self::start`] for a run whose ParaView frames are `pieces` pieces, one per rank
    /// (`run::distributed`: each frame's pieces are due after it, [`Self::pending_frame`]).
    pub fn start_with_pieces(
        cfg: &'a CaseSettings,
        opts: &RunOptions,
        pieces: usize,
    ) -> Result<Self> {
        let s = setup(cfg);
        for w in &cfg.warnings {
            tracing::warn!("{}: {w}", cfg.name);
        }
        let mut solver = Simulation::new(s.model, s.particles);
        let (mut total, mut energy) = (StepStats::default(), Vec::new());
        if let Some(path) = &opts.restart {
            let checkpoint = Checkpoint::read(path)?;
            energy = checkpoint.energy.clone();
            total = checkpoint.restore(cfg, &mut solver, path)?;
        }
        if energy.last().is_none_or(|e| e.0 != solver.t) {
            energy = vec![(solver.t, kinetic_energy(&solver))];
        }
        solver.find_surface();
        let first = solver.steps + 1;
        let in_place = opts.restart.as_deref().is_some_and(|r| in_folder(r, opts));
        let mut writer = opts
            .out
            .as_deref()
            .map(|d| Writer::new(d, cfg, in_place.then_some(first - 1), pieces))
            .transpose()?;
        // restarted in its own folder, the frame of the checkpoint's step is there already (its
        // surface flags were found on the positions before it): written again it would differ
        if let (Some(w), false) = (writer.as_mut(), in_place) {
            w.frame(cfg, &solver, &total, &energy)?;
            if let Some(i) = cfg.images_of_particle {
                write_row(&solver, i, &w.dir, w.scales.length)?;
            }
        }
        Ok(Self {
            cfg,
            exact: s.exact,
            solver,
            total,
            energy,
            writer,
            steady_at: None,
            step_seconds: 0.0,
            dt_range: (f64::INFINITY, 0.0),
            first,
        })
    }

    /// The output folder when a frame's pieces are due (written by every rank, then
    /// [`Self::commit_frame`]).
    #[cfg(feature = "mpi")]
    pub fn pending_frame(&self) -> Option<&std::path::Path> {
        let w = self.writer.as_ref()?;
        w.series.as_ref()?.pending()?;
        Some(&w.dir)
    }

    /// The pending frame's pieces are written: the `.pvd` lists it.
    #[cfg(feature = "mpi")]
    pub fn commit_frame(&mut self) -> Result<()> {
        match self.writer.as_mut().and_then(|w| w.series.as_mut()) {
            Some(series) => series.commit(),
            None => Ok(()),
        }
    }

    /// Takes step `step` and records it; a step that fails leaves the per-step tables written
    /// up to the step before it.
    pub fn advance(&mut self, step: usize) -> Result<()> {
        self.advance_with(step, Simulation::step)
    }

    /// [`Self::advance`] with the step taken by `take` (on several ranks: the distributed
    /// step, its fields gathered into the solver, `run::distributed`).
    pub fn advance_with(
        &mut self,
        step: usize,
        take: impl FnOnce(&mut Simulation) -> Result<StepStats>,
    ) -> Result<()> {
        let cfg = self.cfg;
        if let Some(rule) = cfg.adaptive {
            self.solver.dt = next_step_size(&rule, cfg, &self.solver);
        }
        let dt = self.solver.dt;
        self.dt_range = (self.dt_range.0.min(dt), self.dt_range.1.max(dt));
        let clock = Instant::now();
        let resolved = match cfg.adaptive {
            Some(_) => check_resolved(step, self.solver.t, dt, cfg.t_end),
            None => Ok(()),
        };
        let solver = &mut self.solver;
        let writer = &self.writer;
        let st = resolved
            .and_then(|()| take(solver))
            .and_then(|st| check_speed(solver, cfg.max_speed).map(|()| st))
            .inspect_err(|_| {
                if let Some(w) = writer {
                    // the step's own error is what the user needs; a failed write here adds
                    // nothing to it
                    let _ = w.write_tables();
                }
            })?;
        self.step_seconds += clock.elapsed().as_secs_f64();
        self.record(step, dt, &st)
    }

    /// After step `step`: totals, the energy history and steady-state test, the per-step rows,
    /// a frame when one is due, the log line.
    fn record(&mut self, step: usize, dt: f64, st: &StepStats) -> Result<()> {
        let (cfg, solver) = (self.cfg, &mut self.solver);
        self.total.add(st);
        self.energy.push((solver.t, kinetic_energy(solver)));
        if cfg
            .steady_tolerance
            .is_some_and(|tol| energy_rate(&self.energy, STEADY_WINDOW) < tol)
        {
            self.steady_at = Some(solver.t);
        }
        if let Some(w) = self.writer.as_mut() {
            if let Some(e) = self.exact.as_deref() {
                w.history.push(&ErrorRow {
                    step,
                    t: solver.t,
                    errors: Some(errors_now(solver, e)?),
                    max_divergence: st.max_divergence,
                });
            }
            w.steps.push(&step_row(solver, step, dt, st));
        }
        let last = finished(cfg, solver.t, step + 1) || self.steady_at.is_some();
        let frame = last || (cfg.output_interval > 0 && step.is_multiple_of(cfg.output_interval));
        if let (Some(w), true) = (self.writer.as_mut(), frame) {
            w.frame(cfg, solver, &self.total, &self.energy)?;
        }
        if frame {
            // with or without outputs, so a study's run gives what `isph run` writes
            solver.at_checkpoint();
        }
        log_step(step, solver, dt, st);
        Ok(())
    }

    /// The summary of the run after its last step (`wall`: seconds since the run began), written
    /// with the run's last outputs.
    pub fn finish(self, wall: f64) -> Result<Summary> {
        self.finish_with(wall, |_| {})
    }

    /// [`Self::finish`] with the summary completed by `complete` before it is written (a run
    /// on several ranks: how it was spread).
    pub fn finish_with(self, wall: f64, complete: impl FnOnce(&mut Summary)) -> Result<Summary> {
        let done = self.solver.steps + 1 - self.first;
        let exact = self.exact.as_deref();
        let mut summary = summarize(self.cfg, &self.solver, exact, &self.total, done, wall)?;
        complete(&mut summary);
        summary.steady_at = self.steady_at;
        summary.step_seconds = self.step_seconds;
        if done > 0 {
            summary.dt_min = self.dt_range.0;
            summary.dt_max = self.dt_range.1;
        }
        if let Some(w) = &self.writer {
            w.finish(&summary, &self.solver, exact)?;
        }
        Ok(summary)
    }
}

fn log_step(step: usize, solver: &Simulation, dt: f64, st: &StepStats) {
    tracing::info!(
        step,
        t = solver.t,
        dt,
        viscous_iterations = st.viscous_iterations,
        pressure_iterations = st.pressure_iterations,
        position_iterations = st.position_iterations,
        surface_particles = st.surface_particles,
        max_divergence = st.max_divergence,
        "step done"
    );
}
