//! `isph study`: the error study's jobs validated, run in parallel with a progress bar, and
//! their files and lines.

use crate::cli::make_output_dir;
use crate::cli::study_args::StudyKind;
use isph::case::settings::CaseSettings;
use isph::io::console::{warn_line, Console};
use isph::study::jobs::{
    distinct, parse_k, parse_list, parse_n, prepare, require_metric, run_all, Job, Metric, Point,
};
use std::path::PathBuf;

/// Runs the study `kind` and prints its lines.
pub fn study(kind: StudyKind, progress: bool, console: &mut Console) -> anyhow::Result<()> {
    let (name, common, k, n) = kind.parts();
    let metric = Metric::parse(&common.metric)?;
    let ks = parse_k(&k)?;
    let ns = parse_n(&n)?;
    let base = CaseSettings::load(&common.case, &common.set)?;
    let schemes = values("--scheme", &common.scheme, || format!("{:?}", base.scheme))?;
    let motions = values("--motion", &common.motion, || format!("{:?}", base.motion))?;
    let jobs = Job::grid(&schemes, &motions, &ns, &ks)?;
    let prepared = prepare(&common.case, &common.set, &jobs)?;
    if let Some((_, cfg)) = prepared.first() {
        require_metric(&common.case, cfg, metric)?;
    }
    let out = common
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{name}-{}", base.name)));
    make_output_dir(&out)?;
    let start = std::time::Instant::now();
    let points = with_progress(progress, jobs.len(), |tick| run_all(prepared, metric, tick))?;
    warn_failures(&points);
    let lines = if name == "kscan" {
        isph::study::report::kscan(&out, &points, metric)?
    } else {
        isph::study::report::convergence(&out, &points, metric)?
    };
    lines.iter().try_for_each(|l| console.line(l))?;
    console.line(format_args!(
        "{} runs in {:.1} s -> {}",
        points.len(),
        start.elapsed().as_secs_f64(),
        out.display()
    ))?;
    Ok(())
}

/// The distinct values of a comma-list flag (`--scheme`, `--motion`), or the case's own
/// (`default`, lower-cased) without it.
fn values(
    flag: &str,
    given: &Option<String>,
    default: impl Fn() -> String,
) -> isph::Result<Vec<String>> {
    match given {
        Some(s) => parse_list(flag, s).and_then(|v| distinct(flag, s, &v).map(|_| v)),
        None => Ok(vec![default().to_lowercase()]),
    }
}

/// Calls `work` with a tick to call after each of `count` runs: a progress bar if `progress`.
fn with_progress<T>(
    progress: bool,
    count: usize,
    work: impl FnOnce(&(dyn Fn() + Sync + Send)) -> T,
) -> T {
    let bar = progress.then(|| indicatif::ProgressBar::new(count as u64));
    let result = work(&|| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    result
}

/// A warning on standard error for each run that failed, with its reason.
fn warn_failures(points: &[Point]) {
    for p in points.iter().filter(|p| p.failure.is_some()) {
        let j = &p.job;
        let why = p.failure.as_deref().unwrap_or_default();
        warn_line(format_args!(
            "warning: run {} {} N={} k={} failed: {why}",
            j.scheme, j.motion, j.n, j.k
        ));
    }
}
