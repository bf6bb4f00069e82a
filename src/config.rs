//! Case files: TOML read once, overridden by `--set key=value`, validated into [`CaseConfig`].
//!
//! Every key is named in errors with the file (or the `--set` flag) it came from; unknown keys
//! are rejected. See `cases/poiseuille.toml` for the full list of keys.

use crate::error::{Error, Result};
use crate::step::{Motion, Scheme};
use std::collections::HashSet;
use std::path::Path;

/// The flow a case sets up (geometry, boundaries and exact solution).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Flow {
    /// METHOD.md §9: half channel driven by a body force.
    Poiseuille,
    /// Start-up Couette flow: fixed wall at `y = 0`, wall moving at `U` at `y = 1`.
    Couette,
}

/// A validated case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseConfig {
    /// Case name (`case.name`, default: the flow's name).
    pub name: String,
    /// `case.flow`.
    pub flow: Flow,
    /// `physics.rho` (kg/m^3).
    pub rho: f64,
    /// `physics.eta` (Pa s).
    pub eta: f64,
    /// `physics.length`: the reference length `H` (m).
    pub length: f64,
    /// The reference velocity `U` (m/s): `physics.velocity`, or from `physics.body_force`.
    pub velocity: f64,
    /// `resolution.n`: particles per reference length.
    pub n: usize,
    /// `kernel.k = h / dx`.
    pub k: f64,
    /// `time.dt` (dimensionless).
    pub dt: f64,
    /// `time.t_end` (dimensionless).
    pub t_end: f64,
    /// `time.scheme`.
    pub scheme: Scheme,
    /// `particles.motion`.
    pub motion: Motion,
    /// `solver.tolerance`: relative residual of both linear solves.
    pub tolerance: f64,
    /// `solver.max_iterations`.
    pub max_iterations: usize,
    /// `solver.position_tolerance` (in units of dx).
    pub position_tolerance: f64,
    /// `solver.max_position_iterations`.
    pub max_position_iterations: usize,
    /// `solver.broyden_tolerance` (in units of dx).
    pub broyden_tolerance: f64,
    /// `solver.broyden_max_iterations`.
    pub broyden_max_iterations: usize,
    /// `output.interval`: steps between ParaView frames (0: first and last only).
    pub output_interval: usize,
    /// `output.vtk`: write the ParaView series.
    pub vtk: bool,
}

impl CaseConfig {
    /// Reynolds number `rho U H / eta`.
    pub fn re(&self) -> f64 {
        self.rho * self.velocity * self.length / self.eta
    }

    /// Number of steps to reach `t_end`.
    pub fn n_steps(&self) -> usize {
        (self.t_end / self.dt).round() as usize
    }

    /// Initial spacing `dx = 1 / n`.
    pub fn dx(&self) -> f64 {
        1.0 / self.n as f64
    }

    /// Reads `path`, applies `overrides` (`key=value`) and validates.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::CaseFile {
            path: path.into(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &source, overrides)
    }

    /// Parses case-file text named `source` and validates it.
    pub fn parse(text: &str, source: &str, overrides: &[String]) -> Result<Self> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            Error::config(source, "(file)", format!("not valid TOML: {}", e.message()))
        })?;
        let mut set = HashSet::new();
        for o in overrides {
            set.insert(apply_override(&mut table, o)?);
        }
        let root = Reader {
            source,
            set: &set,
            prefix: String::new(),
            table: &table,
            used: HashSet::new(),
        };
        read(root)
    }
}

/// Applies `key=value` to `table`; returns the key.
fn apply_override(table: &mut toml::Table, arg: &str) -> Result<String> {
    let bad = |m: String| Error::Argument {
        flag: format!("--set {arg}"),
        message: m,
    };
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE, e.g. resolution.n=80".into()))?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad(format!("`{key}` is not a dotted key like section.key")));
    }
    let value = match format!("v = {}", value.trim()).parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => toml::Value::String(value.trim().to_string()),
    };
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| bad(format!("`{p}` is not a section")))?;
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(key.to_string())
}

/// A view on one table that names keys in errors and tracks which were read.
struct Reader<'a> {
    source: &'a str,
    set: &'a HashSet<String>,
    prefix: String,
    table: &'a toml::Table,
    used: HashSet<String>,
}

impl<'a> Reader<'a> {
    fn key(&self, k: &str) -> String {
        if self.prefix.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.prefix)
        }
    }

    fn err(&self, k: &str, message: impl Into<String>) -> Error {
        let key = self.key(k);
        let source = if self.set.contains(&key) {
            "--set"
        } else {
            self.source
        };
        Error::config(source, &key, message)
    }

    fn get(&mut self, k: &str) -> Option<&'a toml::Value> {
        self.used.insert(k.to_string());
        self.table.get(k)
    }

    fn section(&mut self, k: &str, required: bool) -> Result<Reader<'a>> {
        static EMPTY: std::sync::OnceLock<toml::Table> = std::sync::OnceLock::new();
        let table = match self.get(k) {
            Some(toml::Value::Table(t)) => t,
            Some(v) => {
                return Err(self.err(k, format!("expected a section, found {}", v.type_str())))
            }
            None if required => return Err(self.err(k, "missing section")),
            None => EMPTY.get_or_init(toml::Table::new),
        };
        Ok(Reader {
            source: self.source,
            set: self.set,
            prefix: self.key(k),
            table,
            used: HashSet::new(),
        })
    }

    fn opt_f64(&mut self, k: &str) -> Result<Option<f64>> {
        match self.get(k) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(self.err(k, format!("expected a number, found {} {v}", v.type_str()))),
        }
    }

    /// A number that must satisfy `ok`, described by `what` (e.g. "positive").
    fn f64(
        &mut self,
        k: &str,
        default: Option<f64>,
        what: &str,
        ok: impl Fn(f64) -> bool,
    ) -> Result<f64> {
        let x = match (self.opt_f64(k)?, default) {
            (Some(x), _) => x,
            (None, Some(d)) => d,
            (None, None) => return Err(self.err(k, "missing key")),
        };
        if !x.is_finite() || !ok(x) {
            return Err(self.err(k, format!("must be {what}, got {x}")));
        }
        Ok(x)
    }

    fn usize(&mut self, k: &str, default: Option<usize>, min: usize) -> Result<usize> {
        let n = match (self.get(k), default) {
            (Some(toml::Value::Integer(i)), _) => *i,
            (Some(v), _) => {
                return Err(self.err(
                    k,
                    format!("expected an integer, found {} {v}", v.type_str()),
                ))
            }
            (None, Some(d)) => d as i64,
            (None, None) => return Err(self.err(k, "missing key")),
        };
        if n < min as i64 {
            return Err(self.err(k, format!("must be at least {min}, got {n}")));
        }
        Ok(n as usize)
    }

    fn string(&mut self, k: &str) -> Result<Option<String>> {
        match self.get(k) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.err(k, format!("expected a string, found {} {v}", v.type_str()))),
        }
    }

    fn choice<T: Copy>(&mut self, k: &str, default: Option<T>, options: &[(&str, T)]) -> Result<T> {
        let names: Vec<&str> = options.iter().map(|o| o.0).collect();
        match (self.string(k)?, default) {
            (Some(s), _) => options
                .iter()
                .find(|o| o.0 == s)
                .map(|o| o.1)
                .ok_or_else(|| {
                    self.err(
                        k,
                        format!(
                            "unknown value \"{s}\", expected one of: {}",
                            names.join(", ")
                        ),
                    )
                }),
            (None, Some(d)) => Ok(d),
            (None, None) => Err(self.err(k, format!("missing key (one of: {})", names.join(", ")))),
        }
    }

    fn bool(&mut self, k: &str, default: bool) -> Result<bool> {
        match self.get(k) {
            None => Ok(default),
            Some(toml::Value::Boolean(b)) => Ok(*b),
            Some(v) => Err(self.err(
                k,
                format!("expected true or false, found {} {v}", v.type_str()),
            )),
        }
    }

    /// Rejects keys that were never read.
    fn finish(self) -> Result<()> {
        let mut unknown: Vec<&String> = self
            .table
            .keys()
            .filter(|k| !self.used.contains(*k))
            .collect();
        unknown.sort();
        match unknown.first() {
            Some(k) => Err(self.err(k, "unknown key")),
            None => Ok(()),
        }
    }
}

fn positive(x: f64) -> bool {
    x > 0.0
}

fn fraction(x: f64) -> bool {
    x > 0.0 && x < 1.0
}

fn read(mut root: Reader) -> Result<CaseConfig> {
    let mut case = root.section("case", true)?;
    let flow = case.choice(
        "flow",
        None,
        &[("poiseuille", Flow::Poiseuille), ("couette", Flow::Couette)],
    )?;
    let name = case
        .string("name")?
        .unwrap_or_else(|| format!("{flow:?}").to_lowercase());
    case.finish()?;

    let mut phys = root.section("physics", true)?;
    let rho = phys.f64("rho", None, "positive", positive)?;
    let eta = phys.f64("eta", None, "positive", positive)?;
    let length = phys.f64("length", None, "positive", positive)?;
    let velocity = match (flow, phys.opt_f64("velocity")?, phys.opt_f64("body_force")?) {
        (_, Some(_), Some(_)) => {
            return Err(phys.err(
                "body_force",
                "give either physics.velocity or physics.body_force, not both",
            ))
        }
        (Flow::Couette, None, Some(_)) => {
            return Err(phys.err(
                "body_force",
                "Couette flow is driven by the wall: give physics.velocity",
            ))
        }
        (_, Some(_), None) => phys.f64("velocity", None, "positive", positive)?,
        // U = f H^2 / (8 nu)
        (Flow::Poiseuille, None, Some(_)) => {
            phys.f64("body_force", None, "positive", positive)? * length * length * rho
                / (8.0 * eta)
        }
        (_, None, None) => {
            return Err(phys.err("velocity", "missing key (or give physics.body_force)"))
        }
    };
    phys.finish()?;

    let mut res = root.section("resolution", true)?;
    let n = res.usize("n", None, 2)?;
    if flow == Flow::Poiseuille && n % 2 == 1 {
        return Err(res.err(
            "n",
            format!("must be even for the half channel (N/2 rows), got {n}"),
        ));
    }
    res.finish()?;

    let mut kern = root.section("kernel", true)?;
    let k = kern.f64("k", None, "positive", positive)?;
    // the support 2h = 2 k / n must fit in the unit period along x
    if 2.0 * k > n as f64 {
        return Err(kern.err(
            "k",
            format!(
                "support 2h = {:.3} exceeds the periodic length 1 at n = {n}",
                2.0 * k / n as f64
            ),
        ));
    }
    kern.finish()?;

    let mut time = root.section("time", true)?;
    let dt = time.f64("dt", None, "positive", positive)?;
    let t_end = time.f64("t_end", None, "positive", positive)?;
    let steps = (t_end / dt).round();
    if steps < 1.0 || ((steps * dt - t_end) / t_end).abs() > 1e-9 {
        return Err(time.err(
            "t_end",
            format!("must be a whole number of steps dt = {dt}, got {t_end}"),
        ));
    }
    let scheme = time.choice(
        "scheme",
        None,
        &[("pmiii", Scheme::Pmiii), ("pmii", Scheme::Pmii)],
    )?;
    time.finish()?;

    let mut parts = root.section("particles", false)?;
    let motion = parts.choice(
        "motion",
        Some(Motion::Lagrangian),
        &[
            ("lagrangian", Motion::Lagrangian),
            ("frozen", Motion::Frozen),
        ],
    )?;
    parts.finish()?;

    let mut sol = root.section("solver", false)?;
    let tolerance = sol.f64("tolerance", Some(1e-10), "in (0, 1)", fraction)?;
    let max_iterations = sol.usize("max_iterations", Some(2000), 1)?;
    let position_tolerance = sol.f64("position_tolerance", Some(1e-9), "positive", positive)?;
    let max_position_iterations = sol.usize("max_position_iterations", Some(20), 1)?;
    let broyden_tolerance = sol.f64("broyden_tolerance", Some(1e-12), "positive", positive)?;
    let broyden_max_iterations = sol.usize("broyden_max_iterations", Some(50), 1)?;
    sol.finish()?;

    let mut out = root.section("output", false)?;
    let output_interval = out.usize("interval", Some(10), 0)?;
    let vtk = out.bool("vtk", true)?;
    out.finish()?;
    root.finish()?;

    Ok(CaseConfig {
        name,
        flow,
        rho,
        eta,
        length,
        velocity,
        n,
        k,
        dt,
        t_end,
        scheme,
        motion,
        tolerance,
        max_iterations,
        position_tolerance,
        max_position_iterations,
        broyden_tolerance,
        broyden_max_iterations,
        output_interval,
        vtk,
    })
}
