//! The scaling benchmark (`isph bench`): the Poiseuille half channel at several particle counts,
//! preconditioners and thread counts, each a separate `isph run` process (so that its peak
//! memory is its own), a few steps each; s/step, its split by phase, iterations, memory.

use crate::case::settings::CaseSettings;
use crate::error::{Error, Result};
use crate::io::console::number;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One configuration of the benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// `resolution.n`.
    pub n: usize,
    /// `solver.preconditioner`.
    pub preconditioner: String,
    /// `solver.threads`.
    pub threads: usize,
    /// MPI ranks (`mpirun -np`; 1: one process, no MPI).
    pub ranks: usize,
    /// Further `--set KEY=VALUE` of every run (before the benchmark's own keys).
    pub sets: Vec<String>,
}

/// What one configuration measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// `resolution.n`.
    pub n: usize,
    /// Particles (`n_particles` of the run's summary.json).
    pub n_particles: usize,
    /// `solver.preconditioner`.
    pub preconditioner: String,
    /// Threads used (per rank).
    pub threads: usize,
    /// MPI ranks.
    pub ranks: usize,
    /// Steps run.
    pub n_steps: usize,
    /// Seconds per step (wall clock of the steps, outputs excluded).
    pub s_per_step: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// Seconds per step in each phase: neighbours, assembly, setup, viscous, pressure,
    /// position, exchange (on several ranks: the slowest rank's).
    pub phases: [f64; 7],
    /// On several ranks: the largest owned particle count over the mean.
    pub imbalance: Option<f64>,
    /// Mean Krylov iterations per viscous solve.
    pub mean_viscous_iterations: f64,
    /// Mean Krylov iterations per pressure solve.
    pub mean_pressure_iterations: f64,
    /// Mean outer position iterations per step.
    pub mean_position_iterations: f64,
    /// Peak resident memory (MB); `None` where the system does not say (`null` in bench.json,
    /// `n/a` in bench.md).
    pub peak_memory_mb: Option<f64>,
}

/// Runs `config` for `steps` steps of `case` with `exe run`, in `out/<label>`.
pub fn measure(
    exe: &Path,
    case: &Path,
    config: &BenchConfig,
    steps: usize,
    out: &Path,
) -> Result<BenchRow> {
    let label = format!(
        "n{}-{}-t{}-r{}",
        config.n, config.preconditioner, config.threads, config.ranks
    );
    let dir = out.join(&label);
    // the case's own step at this resolution (a `dt` or a `cfl`), `steps` of it
    let resolution = format!("resolution.n={}", config.n);
    let mut given = config.sets.clone();
    given.push(resolution.clone());
    let dt = CaseSettings::load(case, &given)?.dt;
    let own = [
        resolution,
        format!("time.t_end={}", steps as f64 * dt),
        "output.vtk=false".to_string(),
        format!("solver.preconditioner=\"{}\"", config.preconditioner),
        format!("solver.threads={}", config.threads),
    ];
    let sets = config.sets.iter().chain(&own);
    let mut cmd = launcher(exe, config.ranks);
    cmd.arg("run").arg(case).arg("--out").arg(&dir);
    sets.for_each(|s| {
        cmd.arg("--set").arg(s);
    });
    let status = cmd.output().map_err(|e| Error::Io {
        path: exe.to_path_buf(),
        source: e,
    })?;
    if !status.status.success() {
        let message = String::from_utf8_lossy(&status.stderr).trim().to_string();
        let failure = Error::Argument {
            flag: format!("isph bench ({label})"),
            message,
        };
        // bad input stays bad input (exit 2); a run that failed is a failed study run (exit 1)
        return Err(if status.status.code() == Some(2) {
            failure
        } else {
            Error::Study {
                job: label,
                source: Box::new(failure),
            }
        });
    }
    row(config, &dir.join("summary.json"))
}

/// `exe` itself for one rank; for several, Open MPI's `mpirun -np` (allowed as root and with
/// more ranks than cores, as on CI) with one hypre thread per rank.
fn launcher(exe: &Path, ranks: usize) -> Command {
    if ranks <= 1 {
        return Command::new(exe);
    }
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-np"])
        .arg(ranks.to_string())
        .arg(exe)
        .env("OMP_NUM_THREADS", "1");
    cmd
}

fn row(config: &BenchConfig, summary: &Path) -> Result<BenchRow> {
    let text = std::fs::read_to_string(summary).map_err(|e| Error::Io {
        path: PathBuf::from(summary),
        source: e,
    })?;
    let s: Value = serde_json::from_str(&text).map_err(|e| Error::Argument {
        flag: summary.display().to_string(),
        message: format!("not a summary: {e}"),
    })?;
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    // `exchange` is absent from the summaries of earlier versions: nothing exchanged
    let missing = |k: &str| if k == "exchange" { 0.0 } else { f64::NAN };
    let t = |k: &str| s["timings"][k].as_f64().unwrap_or(missing(k));
    let steps = s["n_steps"].as_u64().unwrap_or(0) as usize;
    let per = |v: f64| v / steps.max(1) as f64;
    let phases = [
        "neighbours",
        "assembly",
        "setup",
        "viscous_solve",
        "pressure_solve",
        "position_update",
        "exchange",
    ]
    .map(|k| per(t(k)));
    let particles = s["n_particles"].as_u64().unwrap_or(0) as usize;
    let s_per_step = per(f("step_seconds"));
    Ok(BenchRow {
        n: config.n,
        n_particles: particles,
        preconditioner: config.preconditioner.clone(),
        threads: s["threads"].as_u64().unwrap_or(0) as usize,
        ranks: config.ranks,
        imbalance: s["ranks"]["imbalance"].as_f64(),
        n_steps: steps,
        s_per_step,
        particle_steps_per_second: particles as f64 / s_per_step,
        phases,
        mean_viscous_iterations: f("mean_viscous_iterations"),
        mean_pressure_iterations: f("mean_pressure_iterations"),
        mean_position_iterations: f("mean_position_iterations"),
        peak_memory_mb: s["peak_memory_mb"].as_f64(),
    })
}

/// The exponent `b` of `cost ~ N^b` between two rows.
pub fn exponent(a: &BenchRow, b: &BenchRow) -> f64 {
    (b.s_per_step / a.s_per_step).ln() / (b.n_particles as f64 / a.n_particles as f64).ln()
}

/// `x` to three significant digits (`0.0143`, `2.48`, `35.3`, `209`): the seconds of a
/// small case's phases are milliseconds.
pub fn significant(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// A Markdown table of the rows (times to three significant digits).
pub fn table(rows: &[BenchRow]) -> String {
    let mut s = String::from(
        "| particles | preconditioner | threads | ranks | s/step | particle-steps/s | neighbours | assembly | setup | viscous | pressure | position | exchange | its visc/pres | outer | imbalance | peak MB | B/particle |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let p = r.phases;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {} | {} | {} | {} | {} | {} | {} | {:.1}/{:.1} | {:.2} | {} | {} | {} |\n",
            r.n_particles, r.preconditioner, r.threads, r.ranks, significant(r.s_per_step), r.particle_steps_per_second,
            significant(p[0]), significant(p[1]), significant(p[2]), significant(p[3]),
            significant(p[4]), significant(p[5]), significant(p[6]), r.mean_viscous_iterations, r.mean_pressure_iterations, r.mean_position_iterations,
            number(r.imbalance, |m| format!("{m:.3}")),
            number(r.peak_memory_mb, |m| format!("{m:.0}")),
            number(r.peak_memory_mb.map(|m| m * 1048576.0 / r.n_particles.max(1) as f64), |b| format!("{b:.0}"))
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Times keep three significant digits, so that a small case's phases (milliseconds per
    /// step) are not rounded to 0.000.
    #[test]
    fn times_have_three_significant_digits() {
        let cases = [(0.0143, "0.0143"), (0.002714, "0.00271"), (2.48, "2.48")];
        for (x, text) in cases
            .into_iter()
            .chain([(35.3, "35.3"), (209.4, "209"), (0.0, "0")])
        {
            assert_eq!(significant(x), text);
        }
    }

    /// A summary without peak memory (no /proc) gave `NaN` in bench.md; it is `n/a`, `null` in
    /// bench.json.
    #[test]
    fn a_missing_peak_memory_is_n_a_and_null() {
        let dir = std::env::temp_dir().join(format!("isph-bench-row-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let summary = dir.join("summary.json");
        let text = r#"{"n_steps": 2, "n_particles": 50, "threads": 1, "step_seconds": 0.5,
            "mean_viscous_iterations": 3.0, "mean_pressure_iterations": 4.0,
            "mean_position_iterations": 2.0, "peak_memory_mb": null, "timings": {"neighbours": 0.1,
            "assembly": 0.1, "setup": 0.1, "viscous_solve": 0.1, "pressure_solve": 0.1,
            "position_update": 0.1}}"#;
        std::fs::write(&summary, text).unwrap();
        let config = BenchConfig {
            n: 10,
            preconditioner: "ic0".into(),
            threads: 1,
            ranks: 1,
            sets: Vec::new(),
        };
        let r = row(&config, &summary).unwrap();
        assert_eq!(r.peak_memory_mb, None);
        let md = table(std::slice::from_ref(&r));
        assert!(
            md.ends_with("| 2.00 | n/a | n/a | n/a |\n") && !md.contains("NaN"),
            "{md}"
        );
        let json = serde_json::to_value(&r).unwrap();
        assert!(json["peak_memory_mb"].is_null());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
