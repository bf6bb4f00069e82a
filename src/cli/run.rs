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
    make_output_dir(&dir)?;
    let opts = RunOptions {
        out: Some(dir.clone()),
        progress,
        restart,
    };
    tracing::info!(case = %case.display(), n = cfg.n, k = cfg.k, "starting");
    let s = isph::run::run(&cfg, &opts).with_context(|| format!("running {}", case.display()))?;
    console.line(summary_line(&s, &dir))?;
    Ok(())
}

/// The line printed at the end of a run.
fn summary_line(s: &Summary, dir: &Path) -> String {
    let (vel, pres) = (s.velocity_error, s.pressure_error);
    format!(
        "{}: {} {} N={} k={} particles={} steps={} velocity_rms={} (relative {}) \
         pressure_rms={} max|div u|={:.1e} cg(visc/pres)={:.1}/{:.1} outer={:.2} \
         wall={:.2}s -> {}",
        s.case,
        format!("{:?}", s.scheme).to_lowercase(),
        format!("{:?}", s.motion).to_lowercase(),
        s.n,
        s.k,
        s.n_particles,
        s.n_steps,
        sci(vel.map(|e| e.rms)),
        sci(vel.and_then(|e| e.rms_relative)),
        sci(pres.map(|e| e.rms)),
        s.max_divergence,
        s.mean_cg_iterations_viscous,
        s.mean_cg_iterations_pressure,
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
