//! A whole run: set up a case, step to `t_end`, measure errors, write outputs.

use crate::case::settings::CaseSettings;
use crate::case::settings::Units;
use crate::case::setup::setup;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::flows::loads::{
    loads_csv_rows, steady_volume_loads, wall_loads, Balance, FluidState, WallLoad, LOADS_HEADER,
};
use crate::flows::metrics::{field_errors, FieldErrors, PressureError, VelocityError};
use crate::io::checkpoint::Checkpoint;
use crate::io::history::{StepTable, ERRORS, STEPS};
use crate::io::markers_vtk::markers_vtu;
use crate::io::output::{profile_csv, write_atomic};
use crate::io::probes::{probe_rows, sample, PROBE_HEADER};
use crate::io::run_folder::RunFolder;
use crate::io::surface::{resume as resume_surface, surface_rows};
use crate::io::units::Scales;
use crate::io::vtk::Series;
use crate::linalg::krylov::Preconditioner;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{Motion, Scheme, StepStats};
use crate::time::position::PositionRule;
use crate::time::step::Simulation;
use crate::time::step_size::{AdaptiveStep, StepInputs};
use crate::timings::Timings;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder; `None` writes nothing (studies, tests).
    pub out: Option<PathBuf>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Continue from this checkpoint file.
    pub restart: Option<PathBuf>,
}

/// What a run measured; written as `summary.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Case name.
    pub case: String,
    /// PMIII or PMII.
    pub scheme: Scheme,
    /// Lagrangian or frozen particles.
    pub motion: Motion,
    /// Position-update rule of §6.
    pub position_update: PositionRule,
    /// Preconditioner of the linear solves.
    pub preconditioner: Preconditioner,
    /// `solver.pressure_preconditioner`.
    pub pressure_preconditioner: Preconditioner,
    /// `standard` (METHOD.md §4) or `corrected` operators.
    pub operators: Operators,
    /// `pcg` (IC(0) or MIC(0), symmetric matrices), `bicgstab` (ILU(0), non-symmetric: corrected
    /// operators, or images weighted per particle on curved walls), or `pcg+bicgstab`.
    pub linear_solver: &'static str,
    /// Particles put back at the minimum distance from a wall over the run (marker walls).
    pub wall_corrections: usize,
    /// Viscous solves over both components at once (symmetry on inclined or curved walls).
    pub coupled_viscous_solves: usize,
    /// Solves done by PCG over the run (factor builds choose; a factor serves one step).
    pub pcg_solves: usize,
    /// Solves done by BiCGSTAB.
    pub bicgstab_solves: usize,
    /// Preconditioners built over the run (with `solver.reuse_hierarchy` an AMG hierarchy
    /// serves several steps).
    pub preconditioner_builds: usize,
    /// `solver.reuse_hierarchy`.
    pub reuse_hierarchy: bool,
    /// Threads of the parallel loops (`solver.threads`, 0: all cores).
    pub threads: usize,
    /// Peak resident memory of the process (MB; absent where `/proc` is not available).
    pub peak_memory_mb: Option<f64>,
    /// `particles.sort_interval`.
    pub sort_interval: usize,
    /// `particles.neighbour_skin` (units of `dx`).
    pub neighbour_skin: f64,
    /// Neighbour candidate searches in this invocation (with a skin).
    pub neighbour_searches: usize,
    /// Neighbour lists built from the candidates without a search.
    pub neighbour_reuses: usize,
    /// Re-sorts of the particle memory order over the run.
    pub resorts: usize,
    /// Largest `max |A_ij - A_ji| / max |A_ij|` of the viscous matrices over the run.
    pub viscous_matrix_asymmetry: f64,
    /// Largest final relative residual of any linear solve of the run.
    pub max_linear_residual: f64,
    /// Largest `max |B_ij - B_ji| / max |B_ij|` of the pressure matrix over the run.
    pub pressure_matrix_asymmetry: f64,
    /// Fickian shifting coefficient `A` (`None`: no shifting).
    pub shifting_coefficient: Option<f64>,
    /// `particles.shifting_wall_gap` (dx; `None`: no shift towards a wall within the support).
    pub shifting_wall_gap: Option<f64>,
    /// Units of the ParaView series and `profile.csv` (the numbers here are dimensionless).
    pub output_units: Units,
    /// Particles per reference length.
    pub n: usize,
    /// Number of fluid particles.
    pub n_particles: usize,
    /// Steps done (in all, counting those before a restart).
    pub n_steps: usize,
    /// The step this run started from (0 unless restarted).
    pub restarted_from_step: usize,
    /// Reynolds number.
    pub re: f64,
    /// `k = h / dx`.
    pub k: f64,
    /// Smoothing length.
    pub h: f64,
    /// Initial spacing.
    pub dx: f64,
    /// Time step (`time.dt` or the step of `time.cfl`; with `time.adaptive` the largest allowed).
    pub dt: f64,
    /// Smallest step taken in this invocation.
    pub dt_min: f64,
    /// Largest step taken in this invocation.
    pub dt_max: f64,
    /// `time.adaptive`.
    pub adaptive: bool,
    /// `physics.gravity` (m/s^2, along `-y`).
    pub gravity: f64,
    /// Froude number `U / sqrt(g H)` (absent without gravity).
    pub froude: Option<f64>,
    /// Particles near the surface given `p = 0` for a negative pressure, over the run
    /// (`free_surface.positive_pressure`).
    pub positivity_fixes: usize,
    /// Largest number of free-surface particles in a step (0 without a free surface).
    pub surface_particles: usize,
    /// What the case set-up warned about (also printed).
    pub warnings: Vec<String>,
    /// Final time.
    pub t_end: f64,
    /// Error of the velocity vector at `t_end` (absent without an exact solution).
    pub velocity_error: Option<VelocityError>,
    /// Error of `p^{n+1/2}` against the exact pressure at `t_end - dt/2`, means removed.
    pub pressure_error: Option<PressureError>,
    /// RMS error of `u_x` alone at `t_end` (NaN without an exact solution).
    pub rms_error_ux: f64,
    /// Largest error of `u_x`.
    pub max_error_ux: f64,
    /// Largest `|u_y|` (spurious cross-stream velocity of flows along x).
    pub max_abs_uy: f64,
    /// `max |div u^{n+1}|` of the last step.
    pub max_divergence: f64,
    /// `max p - min p` at `t_end` (0 for uniform pressure).
    pub pressure_range: f64,
    /// Mean PCG iterations per viscous solve (over all steps, those before a restart too).
    pub mean_cg_iterations_viscous: f64,
    /// Mean PCG iterations per pressure solve.
    pub mean_cg_iterations_pressure: f64,
    /// Mean outer position iterations per step.
    pub mean_position_iterations: f64,
    /// Largest Broyden iteration count of any particle.
    pub max_broyden_iterations: usize,
    /// Wall-clock time of the run.
    pub wall_seconds: f64,
    /// Wall-clock time of the steps alone (no setup, errors or outputs) of this invocation.
    pub step_seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// Time split of the steps.
    pub timings: Timings,
    /// The time the run stopped at because `|d KE / dt| < time.steady_tolerance`.
    pub steady_at: Option<f64>,
    /// Force and torque on each wall piece at the end (walls with markers; dimensionless, units
    /// `eta U` per unit depth for forces, `eta U L` for torques).
    pub wall_loads: Vec<WallLoad>,
    /// Every setting of the case, by key (those that change the solution and the output ones).
    pub settings: std::collections::BTreeMap<String, String>,
}

/// Errors of every field of `solver` against `exact` (pressure half a step back).
pub fn errors_now(solver: &Simulation, exact: &dyn ExactSolution) -> FieldErrors {
    let t = solver.t;
    let t_half = t - 0.5 * solver.model.params.dt;
    field_errors(&solver.particles, exact, t, t_half)
}

/// Force and torque on every wall piece with markers (dimensionless).
pub fn loads_now(cfg: &CaseSettings, solver: &Simulation) -> Vec<WallLoad> {
    let p = &solver.particles;
    let fluid = FluidState {
        pos: &p.pos,
        vel: &p.vel,
        pressure: &p.pressure,
        volume: p.volume,
    };
    let m = &solver.model;
    let (walls, markers) = (&cfg.flow.walls, &cfg.flow.markers);
    let mut loads = wall_loads(walls, markers, &fluid, &m.domain, &m.kernel);
    let t = solver.t;
    let force = |x: [f64; 2]| {
        let f = m.body_force.at(x, t);
        [f[0] + m.gravity[0], f[1] + m.gravity[1]]
    };
    let balance = Balance {
        re: m.re,
        force: &force,
    };
    steady_volume_loads(&mut loads, markers, &fluid, &m.domain, &m.kernel, &balance);
    loads
}

/// Stops a diverging run: the step where some particle's speed first exceeds `limit`.
fn check_speed(solver: &Simulation, limit: f64) -> Result<()> {
    let p = &solver.particles;
    let fastest = p
        .vel
        .iter()
        .enumerate()
        .map(|(i, u)| (i, u[0].hypot(u[1])))
        .fold((0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
    if fastest.1 > limit {
        return Err(crate::error::Error::Diverged {
            step: solver.steps,
            quantity: "speed |u|".into(),
            value: fastest.1,
            limit,
            particle: fastest.0,
        });
    }
    Ok(())
}

/// The time over which the kinetic energy must change by less than `time.steady_tolerance`
/// per unit time (dimensionless): one step's change can vanish while the energy oscillates.
const STEADY_WINDOW: f64 = 1.0;

/// `|KE(t) - KE(t - window)| / window` from the history `(t, KE)`; infinite before `window`.
fn energy_rate(history: &[(f64, f64)], window: f64) -> f64 {
    let &(t, e) = history.last().expect("at least the start");
    let Some(&(t0, e0)) = history.iter().rev().find(|(s, _)| t - s >= window - 1e-12) else {
        return f64::INFINITY;
    };
    (e - e0).abs() / (t - t0)
}

/// `row_<i>.vtu` of the current configuration, `i` a particle identity.
fn write_row(solver: &Simulation, id: usize, dir: &Path, length: f64) -> Result<()> {
    let p = &solver.particles;
    let m = &solver.model;
    let i = p.id.iter().position(|&k| k as usize == id).unwrap_or(id);
    let conf = crate::sph::neighbourhood::Neighbourhood::new(
        p.pos.clone(),
        &m.domain,
        &m.boundaries,
        &m.images,
        &m.kernel,
        p.volume,
    );
    let text = crate::io::markers_vtk::row_vtu(&conf, &p.id, i, length);
    write_atomic(&dir.join(format!("row_{id}.vtu")), text.as_bytes())
}

/// `sum_i V |u_i|^2 / 2` (dimensionless).
fn kinetic_energy(solver: &Simulation) -> f64 {
    let p = &solver.particles;
    0.5 * p.volume * p.vel.iter().map(|u| u[0] * u[0] + u[1] * u[1]).sum::<f64>()
}

/// Where a run writes, and in which units.
struct Writer {
    _folder: RunFolder,
    dir: PathBuf,
    series: Option<Series>,
    scales: Scales,
    history: StepTable,
    /// `steps.csv` so far.
    steps: StepTable,
    /// `walls.csv` so far (walls with markers only).
    loads: Option<String>,
    /// Each probe's CSV so far.
    probes: Vec<String>,
    /// `surface.csv` so far (free-surface cases only).
    surface: Option<String>,
}

impl Writer {
    fn new(dir: &Path, cfg: &CaseSettings, restart_step: usize) -> Result<Self> {
        let folder = RunFolder::claim(dir, &cfg.name, restart_step > 0)?;
        let scales = Scales::of(cfg);
        if !cfg.flow.markers.markers.is_empty() {
            let text = markers_vtu(&cfg.flow.markers, scales.length, scales.velocity);
            write_atomic(&dir.join("markers.vtu"), text.as_bytes())?;
        }
        let series = cfg.vtk.then(|| Series::new(dir, &cfg.name, cfg.vtk_format));
        Ok(Self {
            _folder: folder,
            dir: dir.to_path_buf(),
            series,
            scales,
            history: StepTable::resume(&dir.join(ERRORS.0), ERRORS.1, restart_step),
            steps: StepTable::resume(&dir.join(STEPS.0), STEPS.1, restart_step),
            loads: (!cfg.flow.markers.markers.is_empty()).then(|| LOADS_HEADER.to_string()),
            probes: vec![PROBE_HEADER.to_string(); cfg.probes.len()],
            surface: cfg
                .free_surface
                .map(|_| resume_surface(&dir.join("surface.csv"), restart_step)),
        })
    }

    /// A ParaView frame, the error history so far and the restart file.
    fn frame(&mut self, cfg: &CaseSettings, solver: &Simulation, totals: &StepStats) -> Result<()> {
        // the particles in output units, copied only when a frame or the surface needs them
        let scaled = (self.series.is_some() || self.surface.is_some())
            .then(|| self.scales.particles(&solver.particles));
        let t = solver.t * self.scales.time;
        if let (Some(ser), Some(scaled)) = (self.series.as_mut(), &scaled) {
            ser.write(solver.steps, t, scaled)?;
        }
        if let (Some(csv), Some(scaled)) = (self.surface.as_mut(), &scaled) {
            let reach = solver.model.kernel.support() * self.scales.length;
            csv.push_str(&surface_rows(solver.steps, t, scaled, reach));
            write_atomic(&self.dir.join("surface.csv"), csv.as_bytes())?;
        }
        self.write_tables()?;
        for (probe, csv) in cfg.probes.iter().zip(&mut self.probes) {
            let p = &solver.particles;
            let (m, t) = (&solver.model, solver.t);
            let values = sample(probe, &p.pos, &p.vel, &p.pressure, &m.domain, &m.kernel);
            csv.push_str(&probe_rows(solver.steps, t, probe, &values));
            let file = self.dir.join(format!("probe_{}.csv", probe.name));
            write_atomic(&file, csv.as_bytes())?;
        }
        if let Some(csv) = self.loads.as_mut() {
            csv.push_str(&loads_csv_rows(
                solver.steps,
                solver.t,
                &loads_now(cfg, solver),
            ));
            write_atomic(&self.dir.join("walls.csv"), csv.as_bytes())?;
        }
        Checkpoint::of(cfg, solver, totals).write(&self.dir.join("checkpoint.json"))
    }

    /// `errors.csv` and `steps.csv` so far.
    fn write_tables(&self) -> Result<()> {
        if !self.history.is_empty() {
            self.history.write(&self.dir.join(ERRORS.0))?;
        }
        if !self.steps.is_empty() {
            self.steps.write(&self.dir.join(STEPS.0))?;
        }
        Ok(())
    }

    /// `profile.csv` and `summary.json`.
    fn finish(
        &self,
        summary: &Summary,
        solver: &Simulation,
        exact: Option<&dyn ExactSolution>,
    ) -> Result<()> {
        if let Some(e) = exact {
            let (l, v) = (self.scales.length, self.scales.velocity);
            let p = &solver.particles.in_id_order();
            let rows: Vec<_> = p
                .pos
                .iter()
                .zip(&p.vel)
                .map(|(x, u)| {
                    [
                        x[0] * l,
                        x[1] * l,
                        u[0] * v,
                        e.velocity(*x, solver.t)[0] * v,
                    ]
                })
                .collect();
            write_atomic(&self.dir.join("profile.csv"), &profile_csv(&rows))?;
        }
        let json = serde_json::to_string_pretty(summary).expect("summary serialises");
        write_atomic(&self.dir.join("summary.json"), json.as_bytes())
    }
}

/// Runs the case to `t_end` (from `opts.restart` if given).
pub fn run(cfg: &CaseSettings, opts: &RunOptions) -> Result<Summary> {
    if cfg.threads == 0 {
        return run_here(cfg, opts);
    }
    match rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
    {
        Ok(pool) => pool.install(|| run_here(cfg, opts)),
        Err(e) => {
            tracing::warn!(
                "solver.threads = {}: no thread pool ({e}); using the current one",
                cfg.threads
            );
            run_here(cfg, opts)
        }
    }
}

/// [`run`] on the current thread pool.
fn run_here(cfg: &CaseSettings, opts: &RunOptions) -> Result<Summary> {
    let start = Instant::now();
    let s = setup(cfg);
    let exact = s.exact;
    for w in &cfg.warnings {
        tracing::warn!("{}: {w}", cfg.name);
    }
    let mut solver = Simulation::new(s.model, s.particles);
    let mut total = StepStats::default();
    if let Some(path) = &opts.restart {
        total = Checkpoint::read(path)?.restore(cfg, &mut solver, path)?;
    }
    solver.find_surface();
    let first = solver.steps + 1;
    let n_steps = cfg.n_steps();
    let mut writer = opts
        .out
        .as_deref()
        .map(|d| Writer::new(d, cfg, first - 1))
        .transpose()?;
    if let Some(w) = writer.as_mut() {
        w.frame(cfg, &solver, &total)?;
        if let Some(i) = cfg.images_of_particle {
            write_row(&solver, i, &w.dir, w.scales.length)?;
        }
    }
    let bar = opts.progress.then(|| progress_bar(n_steps, first - 1));
    let mut energy = vec![(solver.t, kinetic_energy(&solver))];
    let mut steady_at = None;
    let mut step_seconds = 0.0;
    let mut dt_range = (f64::INFINITY, 0.0f64);
    let mut step = first;
    while !finished(cfg, &solver, step) {
        if let Some(rule) = cfg.adaptive {
            solver.model.params.dt = next_step_size(&rule, cfg, &solver);
        }
        let dt = solver.model.params.dt;
        dt_range = (dt_range.0.min(dt), dt_range.1.max(dt));
        let clock = Instant::now();
        // a step that fails leaves the per-step tables written up to the step before it
        let st = solver
            .step()
            .and_then(|st| check_speed(&solver, cfg.max_speed).map(|()| st))
            .inspect_err(|_| {
                if let Some(w) = &writer {
                    // the step's own error is what the user needs; a failed write here adds
                    // nothing to it
                    let _ = w.write_tables();
                }
            })?;
        step_seconds += clock.elapsed().as_secs_f64();
        accumulate(&mut total, &st);
        energy.push((solver.t, kinetic_energy(&solver)));
        if cfg
            .steady_tolerance
            .is_some_and(|tol| energy_rate(&energy, STEADY_WINDOW) < tol)
        {
            steady_at = Some(solver.t);
        }
        if let Some(w) = writer.as_mut() {
            if let Some(e) = exact.as_deref() {
                let errors = errors_now(&solver, e);
                w.history
                    .push_errors(step, solver.t, &errors, st.max_divergence);
            }
            w.steps.push(step, &step_row(&solver, dt, &st));
        }
        let last = finished(cfg, &solver, step + 1) || steady_at.is_some();
        let frame = last || (cfg.output_interval > 0 && step.is_multiple_of(cfg.output_interval));
        if let (Some(w), true) = (writer.as_mut(), frame) {
            w.frame(cfg, &solver, &total)?;
        }
        tracing::info!(
            step,
            t = solver.t,
            dt,
            viscous_cg = st.viscous_iterations,
            pressure_cg = st.pressure_iterations,
            outer = st.position_iterations,
            surface = st.surface_particles,
            max_div = st.max_divergence,
            "step done"
        );
        if let Some(b) = &bar {
            match cfg.adaptive {
                None => b.inc(1),
                Some(_) => b.set_position((solver.t / cfg.t_end * n_steps as f64) as u64),
            }
        }
        if steady_at.is_some() {
            break;
        }
        step += 1;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let done = solver.steps + 1 - first;
    let wall = start.elapsed().as_secs_f64();
    let mut summary = summarize(cfg, &solver, exact.as_deref(), &total, done, wall);
    summary.steady_at = steady_at;
    summary.step_seconds = step_seconds;
    if done > 0 {
        summary.dt_min = dt_range.0;
        summary.dt_max = dt_range.1;
    }
    if let Some(w) = &writer {
        w.finish(&summary, &solver, exact.as_deref())?;
    }
    Ok(summary)
}

/// True before step `step` when the run is over: `t_end` reached (adaptive steps) or the
/// fixed number of steps done.
fn finished(cfg: &CaseSettings, solver: &Simulation, step: usize) -> bool {
    match cfg.adaptive {
        Some(_) => solver.t >= cfg.t_end * (1.0 - 1e-12),
        None => step > cfg.n_steps(),
    }
}

/// The adaptive step from the current state (`time::step_size`), at most the case's step.
pub fn next_step_size(rule: &AdaptiveStep, cfg: &CaseSettings, solver: &Simulation) -> f64 {
    let (p, m) = (&solver.particles, &solver.model);
    let inputs = StepInputs {
        pos: &p.pos,
        vel: &p.vel,
        force: &m.body_force,
        gravity: m.gravity,
        t: solver.t,
        dx: m.dx,
        h: m.kernel.h(),
    };
    rule.next(&inputs, cfg.dt, cfg.t_end)
}

/// The row of `steps.csv` after a step of size `dt`.
fn step_row(solver: &Simulation, dt: f64, st: &StepStats) -> Vec<f64> {
    let p = &solver.particles;
    let speed = p.vel.iter().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
    let (x_min, x_max, y_max) = p.pos.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
        |(a, b, c), x| (a.min(x[0]), b.max(x[0]), c.max(x[1])),
    );
    let surface = st.surface_particles as f64;
    vec![
        solver.t,
        dt,
        surface,
        speed,
        x_min,
        x_max,
        y_max,
        st.max_divergence,
        kinetic_energy(solver),
        potential_energy(solver),
    ]
}

/// `-sum_i V g . x_i` (dimensionless, like the kinetic energy; zero without gravity): with the
/// kinetic energy, the energy budget of a free-surface flow.
fn potential_energy(solver: &Simulation) -> f64 {
    let (p, g) = (&solver.particles, solver.model.gravity);
    -p.volume * p.pos.iter().map(|x| g[0] * x[0] + g[1] * x[1]).sum::<f64>()
}

/// The summary of a run that did `done` steps in `wall` seconds.
fn summarize(
    cfg: &CaseSettings,
    solver: &Simulation,
    exact: Option<&dyn ExactSolution>,
    total: &StepStats,
    done: usize,
    wall: f64,
) -> Summary {
    let errors = exact.map(|e| errors_now(solver, e));
    let nan = f64::NAN;
    let pr = &solver.particles.pressure;
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Summary {
        case: cfg.name.clone(),
        scheme: cfg.scheme,
        motion: cfg.motion,
        position_update: cfg.position_rule,
        preconditioner: cfg.preconditioner,
        pressure_preconditioner: cfg.pressure_preconditioner,
        shifting_coefficient: cfg.shifting.map(|s| s.coefficient),
        shifting_wall_gap: cfg.shifting.and_then(|s| s.wall_gap),
        operators: cfg.operators,
        linear_solver: match (total.pcg_solves > 0, total.bicgstab_solves > 0) {
            (true, true) => "pcg+bicgstab",
            (false, true) => "bicgstab",
            _ => "pcg",
        },
        pcg_solves: total.pcg_solves,
        coupled_viscous_solves: total.coupled_viscous_solves,
        wall_corrections: total.wall_corrections,
        bicgstab_solves: total.bicgstab_solves,
        preconditioner_builds: total.preconditioner_builds,
        reuse_hierarchy: cfg.reuse_hierarchy,
        threads: rayon::current_num_threads(),
        peak_memory_mb: crate::timings::peak_memory_mb(),
        sort_interval: cfg.sort_interval,
        neighbour_skin: cfg.neighbour_skin,
        neighbour_searches: solver.neighbour_searches().0,
        neighbour_reuses: solver.neighbour_searches().1,
        resorts: total.resorts,
        pressure_matrix_asymmetry: total.pressure_matrix_asymmetry,
        viscous_matrix_asymmetry: total.viscous_matrix_asymmetry,
        max_linear_residual: total.max_residual,
        output_units: cfg.units,
        n: cfg.n,
        n_particles: solver.particles.len(),
        n_steps: solver.steps,
        restarted_from_step: solver.steps - done,
        re: cfg.re(),
        k: cfg.k,
        h: cfg.k * cfg.dx(),
        dx: cfg.dx(),
        dt: cfg.dt,
        dt_min: cfg.dt,
        dt_max: cfg.dt,
        adaptive: cfg.adaptive.is_some(),
        gravity: cfg.gravity,
        froude: cfg.froude(),
        surface_particles: total.surface_particles,
        positivity_fixes: total.positivity_fixes,
        warnings: cfg.warnings.clone(),
        t_end: solver.t,
        velocity_error: errors.map(|e| e.velocity),
        pressure_error: errors.and_then(|e| e.pressure),
        rms_error_ux: errors.map_or(nan, |e| e.rms_ux),
        max_error_ux: errors.map_or(nan, |e| e.max_ux),
        max_abs_uy: errors.map_or(nan, |e| e.max_abs_uy),
        max_divergence: total.max_divergence,
        pressure_range: pr.iter().copied().fold(f64::MIN, f64::max)
            - pr.iter().copied().fold(f64::MAX, f64::min),
        mean_cg_iterations_viscous: ratio(total.viscous_iterations, total.viscous_solves),
        mean_cg_iterations_pressure: ratio(total.pressure_iterations, total.pressure_solves),
        mean_position_iterations: ratio(total.position_iterations, solver.steps),
        max_broyden_iterations: total.broyden_iterations,
        wall_seconds: wall,
        step_seconds: wall,
        particle_steps_per_second: (solver.particles.len() * done) as f64 / wall,
        timings: solver.timings,
        steady_at: None,
        wall_loads: if cfg.flow.markers.markers.is_empty() {
            Vec::new()
        } else {
            loads_now(cfg, solver)
        },
        settings: all_settings(cfg),
    }
}

/// The settings recorded in `summary.json`.
fn all_settings(cfg: &CaseSettings) -> std::collections::BTreeMap<String, String> {
    let mut s = crate::io::checkpoint::solution_settings(cfg);
    s.insert("time.t_end".into(), format!("{:e}", cfg.t_end));
    s.insert(
        "time.steady_tolerance".into(),
        format!("{:?}", cfg.steady_tolerance),
    );
    s.insert("solver.max_speed".into(), format!("{:e}", cfg.max_speed));
    s.insert("probes".into(), format!("{:?}", cfg.probes));
    let row = format!("{:?}", cfg.images_of_particle);
    s.insert("output.images_of_particle".into(), row);
    s.insert("time.cfl".into(), format!("{:?}", cfg.cfl));
    s.insert("output.interval".into(), cfg.output_interval.to_string());
    s.insert("output.vtk".into(), cfg.vtk.to_string());
    s.insert("output.vtk_format".into(), format!("{:?}", cfg.vtk_format));
    s.insert("output.units".into(), format!("{:?}", cfg.units));
    s
}

fn accumulate(total: &mut StepStats, st: &StepStats) {
    total.viscous_iterations += st.viscous_iterations;
    total.viscous_solves += st.viscous_solves;
    total.pressure_iterations += st.pressure_iterations;
    total.pressure_solves += st.pressure_solves;
    total.position_iterations += st.position_iterations;
    total.broyden_iterations = total.broyden_iterations.max(st.broyden_iterations);
    // the last step's, and the largest
    total.max_divergence = st.max_divergence;
    total.max_residual = total.max_residual.max(st.max_residual);
    total.pressure_matrix_asymmetry = total
        .pressure_matrix_asymmetry
        .max(st.pressure_matrix_asymmetry);
    total.viscous_matrix_asymmetry = total
        .viscous_matrix_asymmetry
        .max(st.viscous_matrix_asymmetry);
    total.pcg_solves += st.pcg_solves;
    total.coupled_viscous_solves += st.coupled_viscous_solves;
    total.wall_corrections += st.wall_corrections;
    total.bicgstab_solves += st.bicgstab_solves;
    total.preconditioner_builds += st.preconditioner_builds;
    total.resorts += st.resorts;
    total.surface_particles = total.surface_particles.max(st.surface_particles);
    total.positivity_fixes += st.positivity_fixes;
}

fn progress_bar(n: usize, done: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(n as u64);
    bar.set_position(done as u64);
    let style = indicatif::ProgressStyle::with_template(
        "{bar:40} step {pos}/{len} [{elapsed_precise} < {eta_precise}]",
    )
    .expect("valid template");
    bar.set_style(style);
    bar
}
