//! A whole run: set up a case, step to `t_end`, measure errors, write outputs (`writer`), and
//! summarise it (`summary`).

#[cfg(feature = "mpi")]
pub mod distributed;
mod run_loop;
mod summary;
mod writer;

use crate::geometry::vec2::Vec2;
use run_loop::RunLoop;
pub use summary::{RanksReport, Summary};

use crate::case::settings::CaseSettings;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::flows::loads::{volume_loads, wall_loads, Balance, FluidState, WallLoad};
use crate::flows::metrics::{field_errors, FieldErrors};
use crate::time::step::Simulation;
use crate::time::step_size::{AdaptiveStep, StepInputs};
use std::path::PathBuf;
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

/// Errors of every field of `solver` against `exact` (pressure half a step back).
pub fn errors_now(solver: &Simulation, exact: &dyn ExactSolution) -> Result<FieldErrors> {
    let t = solver.t;
    let t_half = t - 0.5 * solver.dt;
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
        last: (!p.last_velocity.is_empty()).then_some((&p.last_velocity[..], solver.last_dt)),
        t: solver.t,
    };
    let m = &solver.model;
    let (walls, markers) = (&cfg.flow.walls, &cfg.flow.markers);
    let mut loads = wall_loads(walls, markers, &fluid, &m.domain, &m.kernel);
    let t = solver.t;
    let force = |x: Vec2| {
        let f = m.body_force.at(x, t);
        f + m.gravity
    };
    let balance = Balance {
        re: m.re,
        force: &force,
    };
    volume_loads(&mut loads, markers, &fluid, &m.domain, &m.kernel, &balance);
    if let Some(r) = cfg.load_reference {
        let scale = 2.0 / (m.re * r.speed * r.speed * r.length);
        for l in &mut loads {
            l.drag_coefficient = Some(scale * l.force.x);
            l.lift_coefficient = Some(scale * l.force.y);
            l.volume_drag_coefficient = Some(scale * l.volume_force.x);
            l.volume_lift_coefficient = Some(scale * l.volume_force.y);
        }
    }
    loads
}

/// Stops a diverging run: the step where some particle's speed first exceeds `limit`.
fn check_speed(solver: &Simulation, limit: f64) -> Result<()> {
    let p = &solver.particles;
    let fastest = p
        .vel
        .iter()
        .enumerate()
        .map(|(i, u)| (i, u.x.hypot(u.y)))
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
pub(crate) const STEADY_WINDOW: f64 = 1.0;

/// `|KE(t) - KE(t - window)| / window` from the history `(t, KE)`; infinite before `window`.
fn energy_rate(history: &[(f64, f64)], window: f64) -> f64 {
    let &(t, e) = history.last().expect("at least the start");
    let Some(&(t0, e0)) = history.iter().rev().find(|(s, _)| t - s >= window - 1e-12) else {
        return f64::INFINITY;
    };
    (e - e0).abs() / (t - t0)
}

/// Runs the case to `t_end` (from `opts.restart` if given), on a pool of `solver.threads`.
pub fn run(cfg: &CaseSettings, opts: &RunOptions) -> Result<Summary> {
    in_pool(cfg.threads, || run_here(cfg, opts))
}

/// Calls `f` on a new pool of `threads` threads (0: on the current pool). Call it once, from
/// outside any parallel loop: a worker of one pool waiting in another's `install` steals work
/// from its own pool meanwhile, so a pool per job of a parallel loop nests on the stack.
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    if threads == 0 {
        return f();
    }
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        Err(e) => {
            tracing::warn!(
                "solver.threads = {threads}: no thread pool ({e}); using the current one"
            );
            f()
        }
    }
}

/// [`run`] on the current thread pool, whatever `solver.threads` says.
pub fn run_here(cfg: &CaseSettings, opts: &RunOptions) -> Result<Summary> {
    let start = Instant::now();
    let mut run = RunLoop::start(cfg, opts)?;
    let n_steps = cfg.n_steps();
    let bar = opts.progress.then(|| progress_bar(n_steps, run.first - 1));
    let mut step = run.first;
    while !finished(cfg, run.solver.t, step) {
        run.advance(step)?;
        if let Some(b) = &bar {
            match cfg.adaptive {
                None => b.inc(1),
                Some(_) => b.set_position((run.solver.t / cfg.t_end * n_steps as f64) as u64),
            }
        }
        if run.steady_at.is_some() {
            break;
        }
        step += 1;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    run.finish(start.elapsed().as_secs_f64())
}

/// True when the checkpoint `restart` lies in the run's output folder: the restart continues
/// that folder's histories.
fn in_folder(restart: &std::path::Path, opts: &RunOptions) -> bool {
    let folder = restart.parent().map(|p| match p.as_os_str().is_empty() {
        true => std::path::Path::new("."),
        false => p,
    });
    match (folder, opts.out.as_deref()) {
        (Some(a), Some(b)) => {
            let (a, b) = (std::fs::canonicalize(a), std::fs::canonicalize(b));
            matches!((a, b), (Ok(a), Ok(b)) if a == b)
        }
        _ => false,
    }
}

/// True before step `step` when the run is over: `t_end` reached (adaptive steps) or the
/// fixed number of steps done.
fn finished(cfg: &CaseSettings, t: f64, step: usize) -> bool {
    match cfg.adaptive {
        Some(_) => t >= cfg.t_end * (1.0 - 1e-12),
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
