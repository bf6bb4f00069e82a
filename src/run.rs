//! A whole run: set up a case, step to `t_end`, measure errors, write outputs.

use crate::cases::setup;
use crate::config::{CaseConfig, Flow};
use crate::error::Result;
use crate::exact::ExactSolution;
use crate::ic0::Preconditioner;
use crate::output::{create_dir, profile_csv, write_atomic};
use crate::particles::Particles;
use crate::position::PositionRule;
use crate::step::{Motion, Scheme, Solver, StepStats};
use crate::timings::Timings;
use crate::units::{Scales, Units};
use crate::vtk::Series;
use std::path::PathBuf;
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder; `None` writes nothing (studies, tests).
    pub out: Option<PathBuf>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

/// What a run measured; written as `summary.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Case name.
    pub case: String,
    /// The flow.
    pub flow: Flow,
    /// PMIII or PMII.
    pub scheme: Scheme,
    /// Lagrangian or frozen particles.
    pub motion: Motion,
    /// Position-update rule of §6.
    pub position_update: PositionRule,
    /// Preconditioner of the linear solves.
    pub preconditioner: Preconditioner,
    /// Units of the ParaView series and `profile.csv` (the numbers here are dimensionless).
    pub output_units: Units,
    /// Particles per reference length.
    pub n: usize,
    /// Number of fluid particles.
    pub n_particles: usize,
    /// Steps done.
    pub n_steps: usize,
    /// Reynolds number.
    pub re: f64,
    /// `k = h / dx`.
    pub k: f64,
    /// Smoothing length.
    pub h: f64,
    /// Initial spacing.
    pub dx: f64,
    /// Time step.
    pub dt: f64,
    /// Final time.
    pub t_end: f64,
    /// RMS of `u - u_exact` over the particles at `t_end`.
    pub rms_error_u: f64,
    /// Largest `|u - u_exact|`.
    pub max_error_u: f64,
    /// Largest spurious cross-stream velocity `|v|`.
    pub max_abs_v: f64,
    /// `max p - min p` at `t_end` (0 for uniform pressure).
    pub pressure_range: f64,
    /// Mean PCG iterations per viscous solve.
    pub mean_cg_iterations_viscous: f64,
    /// Mean PCG iterations per pressure solve.
    pub mean_cg_iterations_pressure: f64,
    /// Mean outer position iterations per step.
    pub mean_position_iterations: f64,
    /// Largest Broyden iteration count of any particle.
    pub max_broyden_iterations: usize,
    /// Wall-clock time of the run.
    pub wall_seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// Time split of the steps.
    pub timings: Timings,
}

/// Errors of `u` against the exact solution: `(rms, max, max |v|)`.
pub fn velocity_errors(p: &Particles, exact: &dyn ExactSolution, t: f64) -> (f64, f64, f64) {
    let (mut s2, mut mx, mut mv) = (0.0, 0.0f64, 0.0f64);
    for (x, u) in p.pos.iter().zip(&p.vel) {
        let e = u[0] - exact.velocity(*x, t)[0];
        s2 += e * e;
        mx = mx.max(e.abs());
        mv = mv.max(u[1].abs());
    }
    ((s2 / p.len() as f64).sqrt(), mx, mv)
}

/// Runs the case to `t_end`.
pub fn run(cfg: &CaseConfig, opts: &RunOptions) -> Result<Summary> {
    let start = Instant::now();
    let s = setup(cfg);
    let exact = s.exact;
    let mut solver = Solver::new(s.model, s.particles);
    let n_steps = cfg.n_steps();
    let mut series = None;
    let scales = Scales::of(cfg);
    if let Some(dir) = &opts.out {
        create_dir(dir)?;
        if cfg.vtk {
            let mut ser = Series::new(dir, &cfg.name);
            ser.write(0, 0.0, &scales.particles(&solver.particles))?;
            series = Some(ser);
        }
    }
    let bar = opts.progress.then(|| progress_bar(n_steps));
    let mut total = StepStats::default();
    for step in 1..=n_steps {
        let st = solver.step()?;
        accumulate(&mut total, &st);
        let frame = step == n_steps || (cfg.output_interval > 0 && step % cfg.output_interval == 0);
        if let (Some(ser), true) = (series.as_mut(), frame) {
            ser.write(
                step,
                solver.t * scales.time,
                &scales.particles(&solver.particles),
            )?;
        }
        tracing::debug!(
            step,
            viscous = st.viscous_iterations,
            pressure = st.pressure_iterations,
            outer = st.position_iterations,
            "step done"
        );
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (rms, max, max_v) = exact
        .as_deref()
        .map_or((f64::NAN, f64::NAN, f64::NAN), |e| {
            velocity_errors(&solver.particles, e, solver.t)
        });
    let pr = &solver.particles.pressure;
    let wall = start.elapsed().as_secs_f64();
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let summary = Summary {
        case: cfg.name.clone(),
        flow: cfg.flow,
        scheme: cfg.scheme,
        motion: cfg.motion,
        position_update: cfg.position_rule,
        preconditioner: cfg.preconditioner,
        output_units: cfg.units,
        n: cfg.n,
        n_particles: solver.particles.len(),
        n_steps,
        re: cfg.re(),
        k: cfg.k,
        h: cfg.k * cfg.dx(),
        dx: cfg.dx(),
        dt: cfg.dt,
        t_end: solver.t,
        rms_error_u: rms,
        max_error_u: max,
        max_abs_v: max_v,
        pressure_range: pr.iter().copied().fold(f64::MIN, f64::max)
            - pr.iter().copied().fold(f64::MAX, f64::min),
        mean_cg_iterations_viscous: ratio(total.viscous_iterations, total.viscous_solves),
        mean_cg_iterations_pressure: ratio(total.pressure_iterations, total.pressure_solves),
        mean_position_iterations: ratio(total.position_iterations, n_steps),
        max_broyden_iterations: total.broyden_iterations,
        wall_seconds: wall,
        particle_steps_per_second: (solver.particles.len() * n_steps) as f64 / wall,
        timings: solver.timings,
    };
    if let (Some(dir), Some(e)) = (&opts.out, exact.as_deref()) {
        let rows: Vec<_> = solver
            .particles
            .pos
            .iter()
            .zip(&solver.particles.vel)
            .map(|(x, u)| (x[1], u[0], e.velocity(*x, solver.t)[0]))
            .map(|(y, u, ue)| (y * scales.length, u * scales.velocity, ue * scales.velocity))
            .collect();
        write_atomic(&dir.join("profile.csv"), &profile_csv(&rows))?;
    }
    if let Some(dir) = &opts.out {
        let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
        write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    }
    Ok(summary)
}

fn accumulate(total: &mut StepStats, st: &StepStats) {
    total.viscous_iterations += st.viscous_iterations;
    total.viscous_solves += st.viscous_solves;
    total.pressure_iterations += st.pressure_iterations;
    total.pressure_solves += st.pressure_solves;
    total.position_iterations += st.position_iterations;
    total.broyden_iterations = total.broyden_iterations.max(st.broyden_iterations);
}

fn progress_bar(n: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(n as u64);
    let style = indicatif::ProgressStyle::with_template(
        "{bar:40} step {pos}/{len} [{elapsed_precise} < {eta_precise}]",
    )
    .expect("valid template");
    bar.set_style(style);
    bar
}
