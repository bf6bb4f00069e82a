//! `isph run`: one case to its final time, and its one-line summary on the console.

use crate::cli::make_output_dir;
use anyhow::Context;
use isph::case::settings::CaseSettings;
use isph::io::console::{number, Console};
use isph::run::{RunOptions, Summary};
use std::path::{Path, PathBuf};

/// Runs `case` with the `--set` overrides `set` into `out` (default `out/<case name>`),
/// from `restart` if given, and prints its summary line.
pub fn run(
    case: &Path,
    out: Option<PathBuf>,
    set: &[String],
    restart: Option<PathBuf>,
    progress: bool,
    console: &mut Console,
) -> anyhow::Result<()> {
    let cfg = CaseSettings::load(case, set)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&cfg.name));
    #[cfg(feature = "mpi")]
    {
        let mpi = isph::parallel::comm::Mpi::init()?;
        if mpi.size() > 1 {
            let how = (restart, progress);
            return run_on_ranks(&mpi, (case, &cfg, dir), how, console);
        }
    }
    make_output_dir(&dir)?;
    let opts = RunOptions {
        out: Some(dir.clone()),
        progress,
        restart,
    };
    tracing::info!(case = %case.display(), n = cfg.n, k = cfg.k, "starting");
    let s = isph::run::run(&cfg, &opts).with_context(|| format!("running {}", case.display()))?;
    console.line(summary_line(&s, &cfg, &dir))?;
    Ok(())
}

/// `isph run` under `mpirun` with several ranks (feature `mpi`): `run::distributed`; rank 0
/// makes the output folder, writes the outputs and prints the summary line.
#[cfg(feature = "mpi")]
fn run_on_ranks(
    mpi: &isph::parallel::comm::Mpi,
    (case, cfg, dir): (&Path, &CaseSettings, PathBuf),
    (restart, progress): (Option<PathBuf>, bool),
    console: &mut Console,
) -> anyhow::Result<()> {
    let root = mpi.rank() == 0;
    let made = if root {
        make_output_dir(&dir).err()
    } else {
        None
    };
    let problem = made.as_ref().map(ToString::to_string);
    isph::parallel::comm::agree(mpi.world(), problem)?;
    let opts = RunOptions {
        out: root.then(|| dir.clone()),
        progress: progress && root,
        restart,
    };
    // solver.threads per rank (0: this node's cores shared among its ranks), in the global
    // pool, whose loops this thread (MPI's) starts: MPI is called from this thread only
    let threads = mpi.threads_per_rank(cfg.threads);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads);
    if let Err(e) = pool.build_global() {
        tracing::warn!("solver.threads = {threads} on each rank: no thread pool ({e})");
    }
    let hypre = mpi.hypre()?;
    let ranks = isph::parallel::systems::Ranks {
        hypre: &hypre,
        comm: mpi.world(),
    };
    tracing::info!(case = %case.display(), ranks = mpi.size(), "starting on several ranks");
    let summary = isph::run::distributed::run_distributed(cfg, &opts, ranks)
        .with_context(|| format!("running {} on {} ranks", case.display(), mpi.size()))?;
    if let Some(s) = summary {
        console.line(summary_line(&s, cfg, &dir))?;
    }
    Ok(())
}

/// The line printed at the end of a run, the measured quantities under their summary.json
/// names.
fn summary_line(s: &Summary, cfg: &CaseSettings, dir: &Path) -> String {
    format!(
        "{}: {} {} N={} k={} n_particles={} n_steps={} velocity_error_rms={} (relative {}) \
         pressure_error_rms={} max_divergence={:.1e} mean_viscous_iterations={:.1} \
         mean_pressure_iterations={:.1} mean_position_iterations={:.2} wall_seconds={:.2} -> {}",
        cfg.name,
        format!("{:?}", cfg.scheme).to_lowercase(),
        format!("{:?}", cfg.motion).to_lowercase(),
        cfg.n,
        cfg.k,
        s.n_particles,
        s.n_steps,
        sci(s.velocity_error_rms),
        sci(s.velocity_error_rms_relative),
        sci(s.pressure_error_rms),
        s.max_divergence,
        s.mean_viscous_iterations,
        s.mean_pressure_iterations,
        s.mean_position_iterations,
        s.wall_seconds,
        dir.display()
    )
}

/// A number on the console (`1.234e-5`); a missing one is `n/a` (an empty field in CSV files,
/// `null` in JSON).
fn sci(x: Option<f64>) -> String {
    number(x, |v| format!("{v:.3e}"))
}
