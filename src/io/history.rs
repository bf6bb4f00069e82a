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

/// A number of an output CSV (9 significant digits after the point); a missing value, or one
/// that is not finite, is an empty field (the convention of every CSV a run writes; JSON has
/// `null`, the console `n/a`).
pub fn csv_field(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.9e}"),
        _ => String::new(),
    }
}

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

/// A per-frame CSV (`header` and its newline, then rows starting with the step) of an earlier
/// run in `path`, up to and including `step`: a run restarted in its own folder from the
/// checkpoint of `step` continues it (the header alone if there is no such file).
pub fn resume_csv(path: &Path, header: &str, step: usize) -> String {
    let mut s = header.to_string();
    for (_, line) in rows_up_to(path, step) {
        s.push_str(&line);
        s.push('\n');
    }
    s
}

/// Rows of one per-step CSV, kept in memory and rewritten whole (atomically).
#[derive(Debug, Clone)]
pub struct StepTable {
    header: &'static str,
    rows: Vec<(usize, String)>,
}

impl StepTable {
    /// No rows yet; `header` names the columns.
    pub fn new(header: &'static str) -> Self {
        Self {
            header,
            rows: Vec::new(),
        }
    }

    /// The rows of an earlier run in `path` up to `step` (none if there is no such file), so a
    /// restarted run continues its history; `header` names the columns.
    pub fn resume(path: &Path, header: &'static str, step: usize) -> Self {
        let rows = rows_up_to(path, step);
        Self { header, rows }
    }

    /// Adds the errors of step `step` at time `t`; a missing value (no exact pressure, a zero
    /// exact velocity for the relative error) is an empty field.
    pub fn push_errors(&mut self, step: usize, t: f64, e: &FieldErrors, max_divergence: f64) {
        let v = &e.velocity;
        let (prms, pmax) = (e.pressure.map(|p| p.rms), e.pressure.map(|p| p.max));
        let row = [
            Some(t),
            Some(v.rms),
            v.rms_relative,
            Some(v.max),
            prms,
            pmax,
            Some(max_divergence),
        ];
        self.push_fields(step, &row);
    }

    /// Adds the row of step `step`.
    pub fn push(&mut self, step: usize, nums: &[f64]) {
        let fields: Vec<Option<f64>> = nums.iter().map(|&x| Some(x)).collect();
        self.push_fields(step, &fields);
    }

    /// Adds the row of step `step`, `None` as an empty field.
    pub fn push_fields(&mut self, step: usize, fields: &[Option<f64>]) {
        let line = std::iter::once(step.to_string())
            .chain(fields.iter().map(|&x| csv_field(x)))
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

/// A CSV this program wrote (`steps.csv`, `probe_*.csv`) read back for a comparison: one row of
/// numbers per line, `None` where a value is missing (an empty field, or a non-finite one as
/// older versions wrote `NaN`). A file cut short is refused (an input error naming the file
/// and the line): every write ends with a newline and gives each row the header's fields.
pub fn read_table(path: &Path) -> Result<Vec<Vec<Option<f64>>>> {
    let bad = |message: String| crate::error::Error::Argument {
        flag: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(bad(
            "the last line is cut short (no newline): a truncated file".into(),
        ));
    }
    let mut lines = text.lines();
    let columns = lines
        .next()
        .ok_or_else(|| bad("empty (no header)".into()))?
        .split(',')
        .count();
    lines
        .enumerate()
        .map(|(k, line)| {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != columns {
                let n = fields.len();
                let msg = format!("line {} has {n} of {columns} fields: a damaged file", k + 2);
                return Err(bad(msg));
            }
            fields.iter().map(|f| field(f, k + 2, &bad)).collect()
        })
        .collect()
}

/// One field of [`read_table`]: `None` when empty or not finite.
fn field(
    text: &str,
    line: usize,
    bad: &dyn Fn(String) -> crate::error::Error,
) -> Result<Option<f64>> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(None);
    }
    match t.parse::<f64>() {
        Ok(v) => Ok(v.is_finite().then_some(v)),
        Err(_) => Err(bad(format!("line {line}: `{t}` is not a number"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(name: &str, text: &str) -> Result<Vec<Vec<Option<f64>>>> {
        let p = std::env::temp_dir().join(format!("isph-table-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        let t = read_table(&p);
        let _ = std::fs::remove_file(&p);
        t
    }

    /// Missing errors (no exact pressure, no relative error) are empty fields, not `NaN`.
    #[test]
    fn missing_errors_are_empty_fields() {
        let e = FieldErrors {
            velocity: crate::flows::metrics::VelocityError {
                rms: 0.5,
                rms_relative: None,
                max: 1.0,
            },
            rms_ux: 0.5,
            max_ux: 1.0,
            max_abs_uy: 0.0,
            pressure: None,
        };
        let mut t = StepTable::new(ERRORS.1);
        t.push_errors(3, 0.25, &e, 2.0);
        assert_eq!(
            t.rows[0].1,
            "3,2.500000000e-1,5.000000000e-1,,1.000000000e0,,,2.000000000e0"
        );
    }

    #[test]
    fn missing_values_are_none_and_cut_files_are_refused() {
        let t = table("ok", "a,b,c\n1,,NaN\n2,3.5,inf\n").unwrap();
        assert_eq!(t[0], vec![Some(1.0), None, None]);
        assert_eq!(t[1], vec![Some(2.0), Some(3.5), None]);
        let cut = table("cut", "a,b,c\n1,2,3\n4,5.2").unwrap_err().to_string();
        assert!(cut.contains("truncated"), "{cut}");
        let short = table("short", "a,b,c\n1,2,3\n4,5\n")
            .unwrap_err()
            .to_string();
        assert!(short.contains("line 3 has 2 of 3 fields"), "{short}");
        let word = table("word", "a,b\n1,x\n").unwrap_err().to_string();
        assert!(word.contains("line 2: `x` is not a number"), "{word}");
    }
}
