//! Per-step tables of a run: `errors.csv` (errors against the exact solution) and `steps.csv`
//! (time, step size, free-surface particles, fastest particle, extent of the fluid).

use crate::error::Result;
use crate::flows::metrics::FieldErrors;
use crate::io::output::write_atomic;
use std::path::Path;

/// `errors.csv`.
pub const ERRORS: (&str, &str) = (
    "errors.csv",
    "step,t,velocity_rms,velocity_rms_relative,velocity_max,pressure_rms,pressure_max,\
     max_divergence",
);

/// `steps.csv` (`x_min`, `x_max`, `y_max`: extent of the fluid particles; `kinetic_energy`:
/// `sum V |u|^2 / 2`; `potential_energy`: `-sum V g . x`, dimensionless).
pub const STEPS: (&str, &str) = (
    "steps.csv",
    "step,t,dt,surface_particles,max_speed,x_min,x_max,y_max,max_divergence,kinetic_energy,\
     potential_energy",
);

/// The rows of the CSV in `path` (header skipped) whose first column, a step, is at most `step`,
/// with that step; none if there is no such file. A restarted run continues its tables from
/// them.
pub fn rows_up_to(path: &Path, step: usize) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let s: usize = l.split(',').next()?.parse().ok()?;
            (s <= step).then(|| (s, l.to_string()))
        })
        .collect()
}

/// Rows of one per-step CSV, kept in memory and rewritten whole (atomically).
#[derive(Debug, Clone)]
pub struct StepTable {
    header: &'static str,
    rows: Vec<(usize, String)>,
}

impl StepTable {
    /// The rows of an earlier run in `path` up to `step` (none if there is no such file), so a
    /// restarted run continues its history; `header` names the columns.
    pub fn resume(path: &Path, header: &'static str, step: usize) -> Self {
        let rows = rows_up_to(path, step);
        Self { header, rows }
    }

    /// Adds the errors of step `step` at time `t`.
    pub fn push_errors(&mut self, step: usize, t: f64, e: &FieldErrors, max_divergence: f64) {
        let v = &e.velocity;
        let (prms, pmax) = e.pressure.map_or((f64::NAN, f64::NAN), |p| (p.rms, p.max));
        let rel = v.rms_relative.unwrap_or(f64::NAN);
        self.push(step, &[t, v.rms, rel, v.max, prms, pmax, max_divergence]);
    }

    /// Adds the row of step `step`.
    pub fn push(&mut self, step: usize, nums: &[f64]) {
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
        let mut text = String::from(self.header);
        text.push('\n');
        for (_, l) in &self.rows {
            text.push_str(l);
            text.push('\n');
        }
        write_atomic(path, text.as_bytes())
    }
}
