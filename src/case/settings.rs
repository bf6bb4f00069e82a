//! Case files: TOML read once, overridden by `--set key=value`, validated into [`CaseSettings`].
//!
//! Every key is named in errors with the file (or the `--set` flag) it came from; unknown keys
//! are rejected. See `cases/poiseuille.toml` for the full list of keys.

use crate::case::toml_reader::{apply_override, Reader};
use crate::error::{Error, Result};
use crate::linalg::ic0::Preconditioner;
use crate::time::model::{Motion, Scheme};
use crate::time::position::PositionRule;
use std::collections::HashSet;
use std::path::Path;

/// The flow a case sets up (geometry, boundaries and exact solution).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Flow {
    /// METHOD.md §9: half channel driven by a body force.
    #[default]
    Poiseuille,
    /// Start-up Couette flow: fixed wall at `y = 0`, wall moving at `U` at `y = 1`.
    Couette,
}

/// The unit system of the written fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// `x*, u*, t*, p*, phi*` as the solver has them.
    #[default]
    Dimensionless,
    /// SI: `x = H x*`, `u = U u*`, `t = (H/U) t*`, `p = (eta U / H) p*`, `phi = U^2 phi*`.
    Physical,
}

/// A validated case. (`Default` is only the blank that the reader fills: every required key is
/// checked to be present.)
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CaseSettings {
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
    /// `particles.position_update`: `interpolated` (METHOD.md §6) or `anchored`.
    pub position_rule: PositionRule,
    /// `solver.tolerance`: relative residual of both linear solves.
    pub tolerance: f64,
    /// `solver.preconditioner`: `ic0` (METHOD.md §5) or `mic0`.
    pub preconditioner: Preconditioner,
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
    /// `output.units`: units of the ParaView series and the profile.
    pub units: Units,
}

impl CaseSettings {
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
        read(Reader::root(source, &set, &table))
    }
}

fn positive(x: f64) -> bool {
    x > 0.0
}

fn fraction(x: f64) -> bool {
    x > 0.0 && x < 1.0
}

fn read(mut root: Reader) -> Result<CaseSettings> {
    let mut cfg = CaseSettings::default();
    read_case(&mut root, &mut cfg)?;
    read_physics(&mut root, &mut cfg)?;
    read_resolution(&mut root, &mut cfg)?;
    read_time(&mut root, &mut cfg)?;
    read_numerics(&mut root, &mut cfg)?;
    root.finish()?;
    Ok(cfg)
}

fn read_case(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut case = root.section("case", true)?;
    let flows = [("poiseuille", Flow::Poiseuille), ("couette", Flow::Couette)];
    cfg.flow = case.choice("flow", None, &flows)?;
    cfg.name = case
        .string("name")?
        .unwrap_or_else(|| format!("{:?}", cfg.flow).to_lowercase());
    case.finish()
}

fn read_physics(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut phys = root.section("physics", true)?;
    cfg.rho = phys.f64("rho", None, "positive", positive)?;
    cfg.eta = phys.f64("eta", None, "positive", positive)?;
    cfg.length = phys.f64("length", None, "positive", positive)?;
    let (v, f) = (phys.opt_f64("velocity")?, phys.opt_f64("body_force")?);
    cfg.velocity = match (cfg.flow, v, f) {
        (_, Some(_), Some(_)) => {
            let msg = "give either physics.velocity or physics.body_force, not both";
            return Err(phys.err("body_force", msg));
        }
        (Flow::Couette, None, Some(_)) => {
            let msg = "Couette flow is driven by the wall: give physics.velocity";
            return Err(phys.err("body_force", msg));
        }
        (_, Some(_), None) => phys.f64("velocity", None, "positive", positive)?,
        // U = f H^2 / (8 nu)
        (Flow::Poiseuille, None, Some(_)) => {
            let f = phys.f64("body_force", None, "positive", positive)?;
            f * cfg.length * cfg.length * cfg.rho / (8.0 * cfg.eta)
        }
        (_, None, None) => {
            return Err(phys.err("velocity", "missing key (or give physics.body_force)"))
        }
    };
    phys.finish()
}

fn read_resolution(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut res = root.section("resolution", true)?;
    let n = res.usize("n", None, 2)?;
    if cfg.flow == Flow::Poiseuille && n % 2 == 1 {
        let msg = format!("must be even for the half channel (N/2 rows), got {n}");
        return Err(res.err("n", msg));
    }
    res.finish()?;
    let mut kern = root.section("kernel", true)?;
    let k = kern.f64("k", None, "positive", positive)?;
    // the support 2h = 2 k / n must fit in the unit period along x
    if 2.0 * k > n as f64 {
        let h2 = 2.0 * k / n as f64;
        let msg = format!("support 2h = {h2:.3} exceeds the periodic length 1 at n = {n}");
        return Err(kern.err("k", msg));
    }
    (cfg.n, cfg.k) = (n, k);
    kern.finish()
}

fn read_time(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut time = root.section("time", true)?;
    let dt = time.f64("dt", None, "positive", positive)?;
    let t_end = time.f64("t_end", None, "positive", positive)?;
    let steps = (t_end / dt).round();
    if steps < 1.0 || ((steps * dt - t_end) / t_end).abs() > 1e-9 {
        let msg = format!("must be a whole number of steps dt = {dt}, got {t_end}");
        return Err(time.err("t_end", msg));
    }
    let schemes = [("pmiii", Scheme::Pmiii), ("pmii", Scheme::Pmii)];
    cfg.scheme = time.choice("scheme", None, &schemes)?;
    (cfg.dt, cfg.t_end) = (dt, t_end);
    time.finish()
}

/// The optional sections: particles, solver, output.
fn read_numerics(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut parts = root.section("particles", false)?;
    let motions = [
        ("lagrangian", Motion::Lagrangian),
        ("frozen", Motion::Frozen),
    ];
    cfg.motion = parts.choice("motion", Some(Motion::Lagrangian), &motions)?;
    let rules = [
        ("interpolated", PositionRule::Interpolated),
        ("anchored", PositionRule::Anchored),
    ];
    cfg.position_rule =
        parts.choice("position_update", Some(PositionRule::Interpolated), &rules)?;
    parts.finish()?;
    let mut sol = root.section("solver", false)?;
    cfg.tolerance = sol.f64("tolerance", Some(1e-10), "in (0, 1)", fraction)?;
    cfg.max_iterations = sol.usize("max_iterations", Some(2000), 1)?;
    let pres = [("ic0", Preconditioner::Ic0), ("mic0", Preconditioner::Mic0)];
    cfg.preconditioner = sol.choice("preconditioner", Some(Preconditioner::Ic0), &pres)?;
    cfg.position_tolerance = sol.f64("position_tolerance", Some(1e-9), "positive", positive)?;
    cfg.max_position_iterations = sol.usize("max_position_iterations", Some(20), 1)?;
    cfg.broyden_tolerance = sol.f64("broyden_tolerance", Some(1e-12), "positive", positive)?;
    cfg.broyden_max_iterations = sol.usize("broyden_max_iterations", Some(50), 1)?;
    sol.finish()?;
    let mut out = root.section("output", false)?;
    cfg.output_interval = out.usize("interval", Some(10), 0)?;
    cfg.vtk = out.bool("vtk", true)?;
    let units = [
        ("dimensionless", Units::Dimensionless),
        ("physical", Units::Physical),
    ];
    cfg.units = out.choice("units", Some(Units::Dimensionless), &units)?;
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = include_str!("../../cases/poiseuille.toml");

    #[test]
    fn seed_parameters_give_the_seed_reynolds_number() {
        let cfg = CaseSettings::parse(CASE, "poiseuille.toml", &[]).unwrap();
        assert!((cfg.re() - 1.25e-2).abs() < 1e-15);
        assert_eq!((cfg.n, cfg.n_steps(), cfg.scheme), (40, 100, Scheme::Pmiii));
        // the body force that drives U = 1.25e-5: f = 8 nu U / H^2 = 1e-4 m/s^2
        let text = CASE.replace("velocity = 1.25e-5", "body_force = 1.0e-4");
        let by_force = CaseSettings::parse(&text, "poiseuille.toml", &[]).unwrap();
        assert!((by_force.velocity - 1.25e-5).abs() < 1e-18);
    }

    #[test]
    fn overrides_apply_and_are_named_in_errors() {
        let sets = [
            "resolution.n=80".to_string(),
            "time.scheme=pmii".to_string(),
        ];
        let cfg = CaseSettings::parse(CASE, "p.toml", &sets).unwrap();
        assert_eq!((cfg.n, cfg.scheme), (80, Scheme::Pmii));
        let err = CaseSettings::parse(CASE, "p.toml", &["kernel.k=-1".into()]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "--set: key `kernel.k`: must be positive, got -1"
        );
        let err = CaseSettings::parse(CASE, "p.toml", &["time.extra=1".into()]).unwrap_err();
        assert_eq!(err.to_string(), "--set: key `time.extra`: unknown key");
        let text = CASE.replace("[output]", "[outputs]");
        let err = CaseSettings::parse(&text, "p.toml", &[]).unwrap_err();
        assert_eq!(err.to_string(), "p.toml: key `outputs`: unknown key");
    }
}
