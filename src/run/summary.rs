//! A run's `summary.json`: what it measured (errors, iterations, timings) and the settings it ran
//! with. The settings are only in `settings` (the case file's keys); the other fields are
//! measured or derived, named as in docs/outputs.md ("The names used throughout").

use crate::case::settings::CaseSettings;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::flows::loads::WallLoad;
use crate::time::model::StepStats;
use crate::time::step::Simulation;
use crate::timings::Timings;

use super::{errors_now, loads_now};

/// What a run measured; written as `summary.json`. A value the run could not measure (an error
/// without an exact solution) is `None`, `null` in JSON.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// RMS over the particles of `|u - u_exact|` at `t`.
    pub velocity_error_rms: Option<f64>,
    /// `velocity_error_rms` over the RMS of `|u_exact|` (absent too when that is zero).
    pub velocity_error_rms_relative: Option<f64>,
    /// Largest `|u - u_exact|`.
    pub velocity_error_max: Option<f64>,
    /// RMS of `p^{n+1/2} - p_exact(t - dt/2)`, both means removed.
    pub pressure_error_rms: Option<f64>,
    /// Largest of the same.
    pub pressure_error_max: Option<f64>,
    /// `pressure_error_rms / max |p_exact - mean|` (absent too for a uniform exact pressure).
    pub pressure_error_rms_relative: Option<f64>,
    /// `pressure_error_max / max |p_exact - mean|` (likewise).
    pub pressure_error_max_relative: Option<f64>,
    /// RMS error of the x component `u` alone (unidirectional flows).
    pub u_error_rms: Option<f64>,
    /// Largest error of `u`.
    pub u_error_max: Option<f64>,
    /// Largest `|v|` (spurious cross-stream velocity of flows along x).
    pub max_abs_v: Option<f64>,
    /// `max |div u^{n+1}|` of the last step.
    pub max_divergence: f64,
    /// `max p - min p` at `t` (0 for uniform pressure).
    pub pressure_range: f64,
    /// Number of fluid particles.
    pub n_particles: usize,
    /// Steps done (in all, counting those before a restart).
    pub n_steps: usize,
    /// The step this run started from (0 unless restarted).
    pub restarted_from_step: usize,
    /// The time reached.
    pub t: f64,
    /// The time the run stopped at because `|d KE / dt| < time.steady_tolerance`.
    pub steady_at: Option<f64>,
    /// The case's step: `time.dt`, or the step `time.cfl` gives for `time.t_end`; with
    /// `time.adaptive` the largest allowed.
    pub dt_case: f64,
    /// Smallest step taken in this invocation (`steps.csv` `dt`).
    pub dt_min: f64,
    /// Largest step taken in this invocation.
    pub dt_max: f64,
    /// Reynolds number `rho U L / eta` of `[physics]`.
    pub re: f64,
    /// Smoothing length `h = k dx`.
    pub h: f64,
    /// Initial spacing `1 / resolution.n`.
    pub dx: f64,
    /// Froude number `U / sqrt(g L)` (absent without gravity).
    pub froude: Option<f64>,
    /// Largest number of free-surface particles in a step (0 without a free surface; each
    /// step's in `steps.csv` `surface_particles`).
    pub max_surface_particles: usize,
    /// Particles near the surface given `p = 0` for a negative pressure, over the run
    /// (`free_surface.positive_pressure`).
    pub positivity_fixes: usize,
    /// Particles put back at the minimum distance from a wall over the run (marker walls).
    pub wall_corrections: usize,
    /// Particles created at the inflows over the run (moving particles, open boundaries).
    pub particles_created: usize,
    /// Particles removed past the open boundaries over the run.
    pub particles_removed: usize,
    /// What the case set-up warned about (also printed).
    pub warnings: Vec<String>,
    /// The Krylov methods the solves used: `pcg` (symmetric matrices, whatever the
    /// preconditioner), `bicgstab` (non-symmetric: corrected operators, or images weighted per
    /// particle on curved walls), or `pcg+bicgstab`.
    pub linear_solver: &'static str,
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
    /// Viscous solves over both components at once (symmetry on inclined or curved walls).
    pub coupled_viscous_solves: usize,
    /// Mean Krylov iterations per viscous solve (PCG or BiCGSTAB; of the attempt that converged,
    /// GMRES after a fallback), over all steps (those before a restart too).
    pub mean_viscous_iterations: f64,
    /// Mean Krylov iterations per pressure solve.
    pub mean_pressure_iterations: f64,
    /// Mean outer position iterations per step.
    pub mean_position_iterations: f64,
    /// Largest Broyden iteration count of any particle.
    pub max_broyden_iterations: usize,
    /// Largest final relative residual of any linear solve of the run.
    pub max_linear_residual: f64,
    /// Largest `max |A_ij - A_ji| / max |A_ij|` of the viscous matrices over the run.
    pub viscous_matrix_asymmetry: f64,
    /// Largest `max |B_ij - B_ji| / max |B_ij|` of the pressure matrix over the run.
    pub pressure_matrix_asymmetry: f64,
    /// Largest `|l . b| / l . l` removed from the right side of the singular non-symmetric
    /// pressure problem along its left null vector `l` over the run (`time::compatibility`):
    /// 0 when the problem is not singular or its matrix's columns sum to zero.
    pub pressure_incompatibility: f64,
    /// Neighbour candidate searches in this invocation (with a skin).
    pub neighbour_searches: usize,
    /// Neighbour lists built from the candidates without a search.
    pub neighbour_reuses: usize,
    /// Re-sorts of the particle memory order over the run.
    pub resorts: usize,
    /// Wall-clock time of the run.
    pub wall_seconds: f64,
    /// Wall-clock time of the steps alone (no setup, errors or outputs) of this invocation.
    pub step_seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// Time split of the steps.
    pub timings: Timings,
    /// Peak resident memory of the process (MB; absent where `/proc` is not available).
    pub peak_memory_mb: Option<f64>,
    /// Threads of the parallel loops used (`solver.threads`, 0: all cores).
    pub threads: usize,
    /// A run on several ranks (feature `mpi`): how it was spread (`null` in one process);
    /// `timings` are then each phase's on the slowest rank.
    pub ranks: Option<RanksReport>,
    /// Force and torque on each wall piece at the end (walls with markers; dimensionless, units
    /// `eta U` per unit depth for forces, `eta U L` for torques).
    pub wall_loads: Vec<WallLoad>,
    /// Every setting of the case as it ran: the case file's sections and keys with every
    /// default written in (`CaseSettings::resolved`). The only record of the settings.
    pub settings: toml::Table,
}

/// How a run on several ranks was spread (summary.json `ranks`).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct RanksReport {
    /// MPI ranks.
    pub ranks: usize,
    /// The largest owned particle count over the mean, at the end (1: balanced).
    pub imbalance: f64,
    /// Times moving particles' cuts were balanced again (imbalance above 1.1 at a step's
    /// start).
    pub rebalances: usize,
    /// The largest peak resident memory of any rank (MB; absent without `/proc`).
    pub peak_memory_mb_per_rank: Option<f64>,
    /// Ghosts received per rank over owned particles, the largest at the end.
    pub ghost_fraction: f64,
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
    let (v, p) = (errors.map(|e| e.velocity), errors.and_then(|e| e.pressure));
    let pr = &solver.particles.pressure;
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(Summary {
        linear_solver: match (total.pcg_solves > 0, total.bicgstab_solves > 0) {
            (true, true) => "pcg+bicgstab",
            (false, true) => "bicgstab",
            _ => "pcg",
        },
        pcg_solves: total.pcg_solves,
        coupled_viscous_solves: total.coupled_viscous_solves,
        wall_corrections: total.wall_corrections,
        particles_created: total.particles_created,
        particles_removed: total.particles_removed,
        bicgstab_solves: total.bicgstab_solves,
        preconditioner_builds: total.preconditioner_builds,
        solve_retries: total.solve_retries,
        threads: rayon::current_num_threads(),
        peak_memory_mb: crate::timings::peak_memory_mb(),
        neighbour_searches: solver.neighbour_searches().0,
        neighbour_reuses: solver.neighbour_searches().1,
        resorts: total.resorts,
        pressure_matrix_asymmetry: total.pressure_matrix_asymmetry,
        pressure_incompatibility: total.incompatibility,
        viscous_matrix_asymmetry: total.viscous_matrix_asymmetry,
        max_linear_residual: total.max_residual,
        n_particles: solver.particles.len(),
        n_steps: solver.steps,
        restarted_from_step: solver.steps - done,
        re: cfg.re(),
        h: cfg.k * cfg.dx(),
        dx: cfg.dx(),
        dt_case: cfg.dt,
        dt_min: cfg.dt,
        dt_max: cfg.dt,
        froude: cfg.froude(),
        max_surface_particles: total.surface_particles,
        positivity_fixes: total.positivity_fixes,
        warnings: cfg.warnings.clone(),
        t: solver.t,
        velocity_error_rms: v.map(|v| v.rms),
        velocity_error_rms_relative: v.and_then(|v| v.rms_relative),
        velocity_error_max: v.map(|v| v.max),
        pressure_error_rms: p.map(|p| p.rms),
        pressure_error_max: p.map(|p| p.max),
        pressure_error_rms_relative: p.and_then(|p| p.rms_relative),
        pressure_error_max_relative: p.and_then(|p| p.max_relative),
        u_error_rms: errors.map(|e| e.u_error_rms),
        u_error_max: errors.map(|e| e.u_error_max),
        max_abs_v: errors.map(|e| e.max_abs_v),
        max_divergence: total.max_divergence,
        pressure_range: pr.iter().copied().fold(f64::MIN, f64::max)
            - pr.iter().copied().fold(f64::MAX, f64::min),
        mean_viscous_iterations: ratio(total.viscous_iterations, total.viscous_solves),
        mean_pressure_iterations: ratio(total.pressure_iterations, total.pressure_solves),
        mean_position_iterations: ratio(total.position_iterations, solver.steps),
        max_broyden_iterations: total.broyden_iterations,
        wall_seconds: wall,
        step_seconds: wall,
        particle_steps_per_second: (solver.particles.len() * done) as f64 / wall,
        timings: solver.timings,
        ranks: None,
        steady_at: None,
        wall_loads: if cfg.flow.markers.markers.is_empty() {
            Vec::new()
        } else {
            loads_now(cfg, solver)
        },
        settings: crate::io::settings_record::all_settings(cfg),
    })
}
