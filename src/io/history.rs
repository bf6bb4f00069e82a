//! Per-step tables of a run: `errors.csv` (errors against the exact solution) and `steps.csv`
//! (time, step size, free-surface particles, fastest particle, extent of the fluid).

use crate::error::Result;
use crate::flows::metrics::FieldErrors;
use crate::io::output::write_atomic;
use std::path::Path;

/// A value of a per-step table: a count is written as an integer, a number by [`csv_field`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// An integer (a step, a number of particles).
    Count(usize),
    /// A number; `None` (or a non-finite one) is an empty field.
    Number(Option<f64>),
}

impl Field {
    fn text(self) -> String {
        match self {
            Field::Count(n) => n.to_string(),
            Field::Number(x) => csv_field(x),
        }
    }
}

/// A row of a per-step table: its file, and its columns as `(name, value)` in order, so the
/// header and the values come from the same place.
pub trait TableRow: Default {
    /// The file the rows are written to.
    const FILE: &'static str;
    /// The step of the row (its first column).
    fn step(&self) -> usize;
    /// `(column name, value)` in the file's order, the step first.
    fn columns(&self) -> Vec<(&'static str, Field)>;
    /// The file's header line (no newline).
    fn header() -> String {
        let names: Vec<&str> = Self::default().columns().iter().map(|c| c.0).collect();
        names.join(",")
    }
    /// The row as a line of the file (no newline).
    fn line(&self) -> String {
        let fields: Vec<String> = self.columns().iter().map(|c| c.1.text()).collect();
        fields.join(",")
    }
}

/// A row of `errors.csv`: the errors against the exact solution after a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ErrorRow {
    /// Steps done.
    pub step: usize,
    /// Time reached.
    pub t: f64,
    /// The errors at `t` (the pressure's at `t - dt/2`).
    pub errors: Option<FieldErrors>,
    /// `max |div u^{n+1}|` of the step.
    pub max_divergence: f64,
}

impl TableRow for ErrorRow {
    const FILE: &'static str = "errors.csv";
    fn step(&self) -> usize {
        self.step
    }
    fn columns(&self) -> Vec<(&'static str, Field)> {
        let v = self.errors.map(|e| e.velocity);
        let p = self.errors.and_then(|e| e.pressure);
        let n = Field::Number;
        vec![
            ("step", Field::Count(self.step)),
            ("t", n(Some(self.t))),
            ("velocity_error_rms", n(v.map(|v| v.rms))),
            (
                "velocity_error_rms_relative",
                n(v.and_then(|v| v.rms_relative)),
            ),
            ("velocity_error_max", n(v.map(|v| v.max))),
            ("pressure_error_rms", n(p.map(|p| p.rms))),
            ("pressure_error_max", n(p.map(|p| p.max))),
            ("max_divergence", n(Some(self.max_divergence))),
        ]
    }
}

/// A row of `steps.csv`: the state after a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepRow {
    /// Steps done.
    pub step: usize,
    /// Time reached.
    pub t: f64,
    /// The step's size.
    pub dt: f64,
    /// Free-surface particles found on the step's `x^n` (0 without a free surface).
    pub surface_particles: usize,
    /// Largest `|u|`.
    pub max_speed: f64,
    /// Extent of the fluid particles: smallest and largest `x`, largest `y`.
    pub x_min: f64,
    /// See `x_min`.
    pub x_max: f64,
    /// See `x_min`.
    pub y_max: f64,
    /// `max |div u^{n+1}|` of the step.
    pub max_divergence: f64,
    /// `sum V |u|^2 / 2` (dimensionless).
    pub kinetic_energy: f64,
    /// `-sum V g . x` (dimensionless; zero without gravity).
    pub potential_energy: f64,
    /// Fluid particles at the step's end (they change with open boundaries and moving
    /// particles).
    pub particles: usize,
}

impl TableRow for StepRow {
    const FILE: &'static str = "steps.csv";
    fn step(&self) -> usize {
        self.step
    }
    fn columns(&self) -> Vec<(&'static str, Field)> {
        let n = |x: f64| Field::Number(Some(x));
        vec![
            ("step", Field::Count(self.step)),
            ("t", n(self.t)),
            ("dt", n(self.dt)),
            ("surface_particles", Field::Count(self.surface_particles)),
            ("max_speed", n(self.max_speed)),
            ("x_min", n(self.x_min)),
            ("x_max", n(self.x_max)),
            ("y_max", n(self.y_max)),
            ("max_divergence", n(self.max_divergence)),
            ("kinetic_energy", n(self.kinetic_energy)),
            ("potential_energy", n(self.potential_energy)),
            ("particles", Field::Count(self.particles)),
        ]
    }
}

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
pub struct StepTable<R: TableRow> {
    rows: Vec<(usize, String)>,
    row: std::marker::PhantomData<R>,
}

impl<R: TableRow> Default for StepTable<R> {
    fn default() -> Self {
        Self {
            rows: Vec::new(),
            row: std::marker::PhantomData,
        }
    }
}

impl<R: TableRow> StepTable<R> {
    /// No rows yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The rows of an earlier run in `path` up to `step`, kept as they were written (none if
    /// there is no such file), so a restarted run continues its history.
    pub fn resume(path: &Path, step: usize) -> Self {
        Self {
            rows: rows_up_to(path, step),
            row: std::marker::PhantomData,
        }
    }

    /// Adds a row.
    pub fn push(&mut self, row: &R) {
        self.rows.push((row.step(), row.line()));
    }

    /// True before the first row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Writes the CSV, `R::FILE` in `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let mut text = R::header();
        text.push('\n');
        for (_, l) in &self.rows {
            text.push_str(l);
            text.push('\n');
        }
        write_atomic(&dir.join(R::FILE), text.as_bytes())
    }
}

/// The columns `names` (in that order) of a CSV this program wrote (`steps.csv`,
/// `probe_*.csv`) read back for a comparison: one row of numbers per line, `None` where a value
/// is missing (an empty field, or a non-finite one as older versions wrote `NaN`). A file
/// without one of the columns, or cut short, is refused (an input error naming the file, and
/// the column or the line): every write ends with a newline and gives each row the header's
/// fields.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<Option<f64>>>> {
    read_columns_where(path, None, names)
}

/// [`read_columns`] of the rows whose text column `key` holds `value` (quotes removed), as
/// `walls.csv`'s rows of one wall piece: `read_columns_where(path, Some(("wall", name)), ..)`.
pub fn read_columns_where(
    path: &Path,
    key: Option<(&str, &str)>,
    names: &[&str],
) -> Result<Vec<Vec<Option<f64>>>> {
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
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("empty (no header)".into()))?
        .split(',')
        .collect();
    let missing: Vec<&str> = names
        .iter()
        .chain(key.as_ref().map(|k| &k.0))
        .filter(|n| !header.contains(n))
        .copied()
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!("no column {}", missing.join(", "))));
    }
    let wanted: Vec<usize> = names
        .iter()
        .filter_map(|n| header.iter().position(|h| h == n))
        .collect();
    let key = key.map(|(name, value)| (header.iter().position(|h| *h == name), value));
    let columns = header.len();
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != columns {
            let n = fields.len();
            let msg = format!("line {} has {n} of {columns} fields: a damaged file", k + 2);
            return Err(bad(msg));
        }
        if let Some((Some(at), value)) = key {
            if fields[at].trim().trim_matches('"') != value {
                continue;
            }
        }
        let row: Result<Vec<Option<f64>>> = wanted
            .iter()
            .map(|&i| field(fields[i], k + 2, &bad))
            .collect();
        rows.push(row?);
    }
    Ok(rows)
}

/// One field of [`read_columns`]: `None` when empty or not finite.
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
        let names: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let p = std::env::temp_dir().join(format!("isph-table-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        let t = read_columns(&p, &names);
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
            u_error_rms: 0.5,
            u_error_max: 1.0,
            max_abs_v: 0.0,
            pressure: None,
        };
        let row = ErrorRow {
            step: 3,
            t: 0.25,
            errors: Some(e),
            max_divergence: 2.0,
        };
        assert_eq!(
            row.line(),
            "3,2.500000000e-1,5.000000000e-1,,1.000000000e0,,,2.000000000e0"
        );
        assert_eq!(ErrorRow::header().split(',').count(), 8);
    }

    /// Counts are integers, the header has a name per value.
    #[test]
    fn step_rows_write_counts_as_integers() {
        let row = StepRow {
            step: 7,
            surface_particles: 12,
            dt: 0.5,
            ..StepRow::default()
        };
        let line = row.line();
        assert!(
            line.starts_with("7,0.000000000e0,5.000000000e-1,12,"),
            "{line}"
        );
        assert_eq!(
            StepRow::header(),
            "step,t,dt,surface_particles,max_speed,x_min,x_max,y_max,max_divergence,\
             kinetic_energy,potential_energy,particles"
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

    #[test]
    fn columns_are_read_by_name() {
        let p = std::env::temp_dir().join(format!("isph-table-{}-named", std::process::id()));
        std::fs::write(&p, "a,b,c\n1,2,3\n").unwrap();
        let t = read_columns(&p, &["c", "a"]);
        let missing = read_columns(&p, &["a", "d"]).unwrap_err().to_string();
        let _ = std::fs::remove_file(&p);
        assert_eq!(t.unwrap(), vec![vec![Some(3.0), Some(1.0)]]);
        assert!(missing.contains("no column d"), "{missing}");
    }
}
