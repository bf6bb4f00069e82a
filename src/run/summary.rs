//! A run's `summary.json`: what it measured (errors, iterations, timings) and the settings it ran
//! with.

use crate::case::settings::CaseSettings;
use crate::case::settings::Units;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::flows::loads::WallLoad;
use crate::flows::metrics::{PressureError, VelocityError};
use crate::linalg::krylov::Preconditioner;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{Motion, Scheme, StepStats};
use crate::time::position::PositionRule;
use crate::time::step::Simulation;
use crate::timings::Timings;

use super::{errors_now, loads_now};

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
    /// Solve attempts after a Krylov method stagnated or broke down (GMRES, a rebuilt factor,
    /// the other preconditioner family).
    pub solve_retries: usize,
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
    /// RMS error of `u_x` alone at `t_end` (null without an exact solution).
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
    /// Every setting of the case as it ran: the case file's sections and keys with every
    /// default written in (`CaseSettings::resolved`).
    pub settings: toml::Table,
}

/// The summary of a run that did `done` steps in `wall` seconds.
pub(super) fn summarize(
    cfg: &CaseSettings,
    solver: &Simulation,
    exact: Option<&dyn ExactSolution>,
    total: &StepStats,
    done: usize,
    wall: f64,
) -> Result<Summary> {
    let errors = exact.map(|e| errors_now(solver, e)).transpose()?;
    let nan = f64::NAN;
    let pr = &solver.particles.pressure;
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(Summary {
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
        solve_retries: total.solve_retries,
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
        settings: crate::io::settings_record::all_settings(cfg),
    })
}
