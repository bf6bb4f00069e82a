//! The error study of METHOD.md §10: many runs of one case over `k = h/dx`, `N`, scheme and
//! particle motion, in parallel, with the error of each against the exact solution.

use crate::case::settings::CaseSettings;
use crate::case::setup::{setup, Setup};
use crate::error::{Error, Result};
use crate::run::{in_pool, run_here, RunOptions};
use rayon::prelude::*;
use std::path::Path;

/// One run of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// `time.scheme`.
    pub scheme: String,
    /// `particles.motion`.
    pub motion: String,
    /// `resolution.n`.
    pub n: usize,
    /// `kernel.k`.
    pub k: f64,
}

impl Job {
    /// Every combination of scheme, motion, N and k, in that nesting order; more than
    /// [`MAX_RUNS`] are refused before any is built.
    pub fn grid(
        schemes: &[String],
        motions: &[String],
        ns: &[usize],
        ks: &[f64],
    ) -> Result<Vec<Job>> {
        let count = [schemes.len(), motions.len(), ns.len(), ks.len()]
            .iter()
            .map(|&l| l as f64)
            .product::<f64>();
        if count > MAX_RUNS as f64 {
            return Err(Error::Argument {
                flag: "--k/--n/--scheme/--motion".into(),
                message: format!("{count:.3e} runs; a study runs at most {MAX_RUNS}"),
            });
        }
        let mut jobs = Vec::with_capacity(count as usize);
        for scheme in schemes {
            for motion in motions {
                for &n in ns {
                    let job = |k| Job {
                        scheme: scheme.clone(),
                        motion: motion.clone(),
                        n,
                        k,
                    };
                    jobs.extend(ks.iter().map(|&k| job(k)));
                }
            }
        }
        Ok(jobs)
    }

    fn label(&self) -> String {
        format!("{} {} N={} k={}", self.scheme, self.motion, self.n, self.k)
    }
}

/// Which error a study measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Metric {
    /// The velocity vector: RMS and max of `|u - u_exact|`.
    #[default]
    Velocity,
    /// The pressure, means removed: RMS and max.
    Pressure,
}

impl Metric {
    /// Parses `--metric`.
    pub fn parse(text: &str) -> Result<Self> {
        match text {
            "velocity" => Ok(Metric::Velocity),
            "pressure" => Ok(Metric::Pressure),
            _ => Err(Error::Argument {
                flag: format!("--metric {text}"),
                message: "expected velocity or pressure".into(),
            }),
        }
    }

    /// `velocity` or `pressure`.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Velocity => "velocity",
            Metric::Pressure => "pressure",
        }
    }

    /// `(rms, max)` of this metric in a run's summary (`None` where the run has none).
    fn of(self, s: &crate::run::Summary) -> (Option<f64>, Option<f64>) {
        match self {
            Metric::Velocity => (s.velocity_error_rms, s.velocity_error_max),
            Metric::Pressure => (s.pressure_error_rms, s.pressure_error_max),
        }
    }

    /// The names of its RMS and largest error, as in summary.json and errors.csv
    /// (`velocity_error_rms`, `velocity_error_max`; `pressure_error_*`): the study's CSV
    /// columns.
    pub fn columns(self) -> [&'static str; 2] {
        match self {
            Metric::Velocity => ["velocity_error_rms", "velocity_error_max"],
            Metric::Pressure => ["pressure_error_rms", "pressure_error_max"],
        }
    }
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The run.
    pub job: Job,
    /// Initial spacing.
    pub dx: f64,
    /// Smoothing length.
    pub h: f64,
    /// RMS error of the study's metric at `t_end` (`None` if the run failed).
    pub error_rms: Option<f64>,
    /// Largest error of the metric (`None` if the run failed).
    pub error_max: Option<f64>,
    /// Steps done (`None` if the run failed).
    pub n_steps: Option<usize>,
    /// The time the errors are measured at (`t_end`).
    pub t_end: f64,
    /// Wall-clock time of the run (`None` if the run failed).
    pub wall_seconds: Option<f64>,
    /// Why the run stopped early, if it did (its errors, steps and time are then `None`: empty
    /// fields in the study's CSV files, `n/a` on the console).
    pub failure: Option<String>,
}

/// At most this many values of `k` in one study.
pub const MAX_K_VALUES: usize = 2000;

/// At most this many runs in one study.
pub const MAX_RUNS: usize = 5000;

/// Parses `--k`: `START:STOP:STEP` (inclusive) or a comma list; every k must be positive.
pub fn parse_k(text: &str) -> Result<Vec<f64>> {
    let bad = |m: String| Error::Argument {
        flag: format!("--k {text}"),
        message: m,
    };
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| bad(format!("`{s}` is not a number")))
    };
    let ks = if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        let [a, b, s] = parts[..] else {
            return Err(bad("expected START:STOP:STEP, e.g. 1.0:3.0:0.02".into()));
        };
        let (a, b, s) = (num(a)?, num(b)?, num(s)?);
        if !(a.is_finite() && b.is_finite() && s.is_finite()) {
            return Err(bad("START, STOP and STEP must be finite".into()));
        }
        if s.is_nan() || s <= 0.0 || b < a {
            return Err(bad("empty range: need STOP >= START and STEP > 0".into()));
        }
        let count = ((b - a) / s + 1e-9).floor() + 1.0;
        if count.is_nan() || count > MAX_K_VALUES as f64 {
            let msg = format!("gives {count:.3e} values of k; at most {MAX_K_VALUES}");
            return Err(bad(msg));
        }
        let count = count as usize;
        (0..count)
            .map(|i| a + i as f64 * s)
            .map(|k| (k * 1e9).round() / 1e9)
            .collect()
    } else {
        text.split(',').map(num).collect::<Result<Vec<_>>>()?
    };
    if ks.is_empty() {
        return Err(bad("no value given".into()));
    }
    if let Some(k) = ks.iter().find(|k| k.is_nan() || **k <= 0.0) {
        return Err(bad(format!("k must be positive, got {k}")));
    }
    distinct("--k", text, &ks)?;
    Ok(ks)
}

/// Refuses a value given twice for `flag` (two runs that cannot be told apart in the tables).
pub fn distinct<T: PartialEq + std::fmt::Display>(
    flag: &str,
    text: &str,
    values: &[T],
) -> Result<()> {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(Error::Argument {
                flag: format!("{flag} {text}"),
                message: format!("{v} is given twice: each value is one run"),
            });
        }
    }
    Ok(())
}

/// Parses `--n`: distinct resolutions in increasing order.
pub fn parse_n(text: &str) -> Result<Vec<usize>> {
    let ns: Vec<usize> = parse_list("--n", text)?;
    if ns.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::Argument {
            flag: format!("--n {text}"),
            message: "resolutions must be distinct and increasing, e.g. 10,20,40".into(),
        });
    }
    Ok(ns)
}

/// Parses a comma list for `flag`.
pub fn parse_list<T: std::str::FromStr>(flag: &str, text: &str) -> Result<Vec<T>> {
    text.split(',')
        .map(|s| {
            s.trim().parse().map_err(|_| Error::Argument {
                flag: format!("{flag} {text}"),
                message: format!("`{s}` is not a valid value"),
            })
        })
        .collect()
}

/// Validates every job on `case` with `sets` before anything runs; errors name the study flag.
pub fn prepare(case: &Path, sets: &[String], jobs: &[Job]) -> Result<Vec<(Job, CaseSettings)>> {
    if jobs.len() > MAX_RUNS {
        return Err(Error::Argument {
            flag: "--k/--n/--scheme/--motion".into(),
            message: format!("{} runs; a study runs at most {MAX_RUNS}", jobs.len()),
        });
    }
    let mut out = Vec::with_capacity(jobs.len());
    for job in jobs {
        let mut all = sets.to_vec();
        all.extend([
            format!("time.scheme=\"{}\"", job.scheme),
            format!("particles.motion=\"{}\"", job.motion),
            format!("resolution.n={}", job.n),
            format!("kernel.k={}", job.k),
        ]);
        let cfg = CaseSettings::load(case, &all).map_err(|e| to_flag(e, job))?;
        require_exact(case, &setup(&cfg))?;
        out.push((job.clone(), cfg));
    }
    Ok(out)
}

/// A study measures errors: the case must provide an exact solution.
pub fn require_exact(case: &Path, setup: &Setup) -> Result<()> {
    match setup.exact {
        Some(_) => Ok(()),
        None => Err(Error::Argument {
            flag: case.display().to_string(),
            message: "this case has no exact solution to measure errors against".into(),
        }),
    }
}

/// A pressure study needs an exact pressure.
pub fn require_metric(case: &Path, cfg: &CaseSettings, metric: Metric) -> Result<()> {
    let s = setup(cfg);
    let has_pressure = s.exact.as_ref().is_some_and(|e| {
        s.particles
            .pos
            .first()
            .is_some_and(|x| e.pressure(*x, 0.0).is_some())
    });
    if metric == Metric::Pressure && !has_pressure {
        return Err(Error::Argument {
            flag: format!("--metric pressure ({})", case.display()),
            message: "this case's exact solution has no pressure (exact.p)".into(),
        });
    }
    Ok(())
}

/// Maps a case error on a key the study sets to the flag that set it.
fn to_flag(e: Error, job: &Job) -> Error {
    let Error::Config {
        ref key,
        ref message,
        ..
    } = e
    else {
        return e;
    };
    let (flag, value) = match key.as_str() {
        "resolution.n" => ("--n", job.n.to_string()),
        "kernel.k" => ("--k", job.k.to_string()),
        "time.scheme" => ("--scheme", job.scheme.clone()),
        "particles.motion" => ("--motion", job.motion.clone()),
        _ => return e,
    };
    Error::Argument {
        flag: flag.into(),
        message: format!("{value}: {message}"),
    }
}

/// Runs all prepared jobs in parallel (largest first); `tick` is called after each. A run that
/// diverges is recorded with its reason and no errors (`None`), and the study goes on; it fails only
/// if every run does. `solver.threads` (the same for every job) sizes one pool for the whole
/// study, and every run's loops share it.
pub fn run_all(
    prepared: Vec<(Job, CaseSettings)>,
    metric: Metric,
    tick: impl Fn() + Sync + Send,
) -> Result<Vec<Point>> {
    let threads = prepared.first().map_or(0, |(_, cfg)| cfg.threads);
    in_pool(threads, || run_jobs(prepared, metric, tick))
}

/// [`run_all`] on the current pool.
fn run_jobs(
    prepared: Vec<(Job, CaseSettings)>,
    metric: Metric,
    tick: impl Fn() + Sync,
) -> Result<Vec<Point>> {
    let mut prepared = prepared;
    prepared.sort_by(|a, b| cost(&b.1).total_cmp(&cost(&a.1)));
    let results: Vec<(Point, Option<Error>)> = prepared
        .into_par_iter()
        .map(|(job, cfg)| {
            let result = run_here(&cfg, &RunOptions::default());
            tick();
            let (dx, h) = (cfg.dx(), cfg.k * cfg.dx());
            match result {
                Ok(s) => {
                    let (error_rms, error_max) = metric.of(&s);
                    let point = Point {
                        dx,
                        h,
                        error_rms,
                        error_max,
                        n_steps: Some(s.n_steps),
                        t_end: s.t,
                        wall_seconds: Some(s.wall_seconds),
                        failure: None,
                        job,
                    };
                    (point, None)
                }
                Err(e) => {
                    let point = Point {
                        dx,
                        h,
                        error_rms: None,
                        error_max: None,
                        n_steps: None,
                        t_end: cfg.t_end,
                        wall_seconds: None,
                        failure: Some(e.to_string()),
                        job,
                    };
                    (point, Some(e))
                }
            }
        })
        .collect();
    if results.iter().all(|r| r.1.is_some()) {
        if let Some((p, Some(e))) = results.into_iter().next() {
            return Err(Error::Study {
                job: p.job.label(),
                source: Box::new(e),
            });
        }
        return Ok(Vec::new());
    }
    let mut points: Vec<Point> = results.into_iter().map(|r| r.0).collect();
    points.sort_by(|a, b| {
        (&a.job.scheme, &a.job.motion, a.job.n)
            .cmp(&(&b.job.scheme, &b.job.motion, b.job.n))
            .then(a.job.k.total_cmp(&b.job.k))
    });
    Ok(points)
}

/// Relative cost of a run: particles x neighbours x steps.
fn cost(cfg: &CaseSettings) -> f64 {
    (cfg.n * cfg.n) as f64 * cfg.k * cfg.k * cfg.n_steps() as f64
}

/// The curves of a study: points grouped by `(scheme, motion, key)` in order of first
/// appearance, each keeping the points' order.
pub fn curves<K: PartialEq>(points: &[Point], key: impl Fn(&Job) -> K) -> Vec<Vec<&Point>> {
    let mut out: Vec<Vec<&Point>> = Vec::new();
    for p in points {
        let same = |c: &&mut Vec<&Point>| {
            let j = &c[0].job;
            j.scheme == p.job.scheme && j.motion == p.job.motion && key(j) == key(&p.job)
        };
        match out.iter_mut().find(same) {
            Some(c) => c.push(p),
            None => out.push(vec![p]),
        }
    }
    out
}

/// Index of the global minimum of `e` (`None` if no value is there) and the indices of its
/// interior local minima; a missing or non-finite value is no minimum and bounds none.
pub fn minima(e: &[Option<f64>]) -> (Option<usize>, Vec<usize>) {
    let at = |i: usize| e[i].filter(|v| v.is_finite());
    let global = (0..e.len())
        .filter_map(|i| at(i).map(|v| (i, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i);
    let below = |i: usize, j: usize| matches!((at(i), at(j)), (Some(a), Some(b)) if a < b);
    let local = (1..e.len().saturating_sub(1))
        .filter(|&i| below(i, i - 1) && below(i, i + 1))
        .collect();
    (global, local)
}

/// Observed orders `log(e_{i-1}/e_i) / log(dx_{i-1}/dx_i)`; `None` for the first point and
/// wherever an error is missing or the order is not finite.
pub fn orders(dx: &[f64], e: &[Option<f64>]) -> Vec<Option<f64>> {
    (0..e.len())
        .map(|i| {
            let (a, b) = (e[i.checked_sub(1)?]?, e[i]?);
            Some((a / b).ln() / (dx[i - 1] / dx[i]).ln()).filter(|o| o.is_finite())
        })
        .collect()
}

#[cfg(test)]
mod tests;
