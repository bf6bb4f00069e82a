//! The error history of a run: one CSV row per step against the exact solution.

use crate::error::Result;
use crate::flows::metrics::FieldErrors;
use crate::io::output::write_atomic;
use std::path::Path;

const HEADER: &str = "step,t,velocity_rms,velocity_rms_relative,velocity_max,\
                      pressure_rms,pressure_max,max_divergence";

/// Rows of `errors.csv`, kept in memory and rewritten whole (atomically).
#[derive(Debug, Clone, Default)]
pub struct ErrorHistory {
    rows: Vec<(usize, String)>,
}

impl ErrorHistory {
    /// The file name in the output folder.
    pub const FILE: &'static str = "errors.csv";

    /// The rows of an earlier run in `path` up to `step` (none if there is no such file), so a
    /// restarted run continues its history.
    pub fn resume(path: &Path, step: usize) -> Self {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let rows = text
            .lines()
            .skip(1)
            .filter_map(|l| {
                let s: usize = l.split(',').next()?.parse().ok()?;
                (s <= step).then(|| (s, l.to_string()))
            })
            .collect();
        Self { rows }
    }

    /// Adds step `step` at time `t`.
    pub fn push(&mut self, step: usize, t: f64, e: &FieldErrors, max_divergence: f64) {
        let v = &e.velocity;
        let (prms, pmax) = e.pressure.map_or((f64::NAN, f64::NAN), |p| (p.rms, p.max));
        let rel = v.rms_relative.unwrap_or(f64::NAN);
        let nums = [t, v.rms, rel, v.max, prms, pmax, max_divergence];
        let line = std::iter::once(step.to_string())
            .chain(nums.iter().map(|x| format!("{x:.9e}")))
            .collect::<Vec<_>>()
            .join(",");
        self.rows.push((step, line));
    }

    /// True before the first row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Writes the CSV.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut text = String::from(HEADER);
        text.push('\n');
        for (_, l) in &self.rows {
            text.push_str(l);
            text.push('\n');
        }
        write_atomic(path, text.as_bytes())
    }
}
