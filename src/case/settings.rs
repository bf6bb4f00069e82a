//! Case files: TOML read once, overridden by `--set key=value`, validated into [`CaseSettings`].
//!
//! Every key is named in errors with the file (or the `--set` flag) it came from; unknown keys
//! are rejected. docs/cases.md lists every key.

use crate::boundary::tangents::Weighting;
use crate::case::fields_reader::{read_exact, read_forcing, read_initial};
use crate::case::flow::{check, BoundaryOptions, FlowSpec};
use crate::case::geometry_reader::{read_domain, read_fluid, read_walls};
use crate::case::limits::{check_size, check_steps};
use crate::case::probes_reader::{read_probes, Probe};
use crate::case::surface_checks;
use crate::case::toml_reader::{apply_override, resolved, Defaults, Reader};
use crate::error::{Error, Result};
use crate::linalg::krylov::Preconditioner;
use crate::sph::free_surface::SurfaceParams;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{Motion, Scheme};
use crate::time::position::PositionRule;
use crate::time::shifting::ShiftParams;
use crate::time::step_size::AdaptiveStep;
use std::collections::HashSet;
use std::path::Path;

/// How the `.vtu` arrays are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VtkFormat {
    /// Inline base64 of little-endian values, each array preceded by its UInt32 byte count
    /// (VTK XML `format="binary"`): about 2.7 times smaller than ASCII and much faster to write.
    #[default]
    Binary,
    /// Decimal text, 10 significant digits.
    Ascii,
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
    /// Case name (`case.name`, default `"case"`).
    pub name: String,
    /// The case as it runs: the file's table after `--set`, with every default the reader
    /// took written in, in the file's own names and spelling (summary.json's `settings`; its
    /// solution part is what a restart compares, `io::checkpoint`).
    pub resolved: toml::Table,
    /// Geometry, walls, initial fields, forcing and exact solution.
    pub flow: FlowSpec,
    /// `physics.rho` (kg/m^3).
    pub rho: f64,
    /// `physics.eta` (Pa s).
    pub eta: f64,
    /// `physics.length`: the reference length `H` (m).
    pub length: f64,
    /// The reference velocity `U` (m/s): `physics.velocity`, or `sqrt(g L)` from
    /// `physics.gravity`.
    pub velocity: f64,
    /// `resolution.n`: particles per reference length.
    pub n: usize,
    /// `kernel.k = h / dx`.
    pub k: f64,
    /// `solver.max_speed`: a run stops (exit 1) at the step where a particle goes faster
    /// (dimensionless, units of the reference velocity).
    pub max_speed: f64,
    /// `output.images_of_particle`: write `row_<i>.vtu` (neighbours and images of particle
    /// `i` at `t = 0`).
    pub images_of_particle: Option<usize>,
    /// `[[probe]]`: where fields are sampled at every output step.
    pub probes: Vec<Probe>,
    /// `time.steady_tolerance`: stop once the kinetic energy `sum V |u|^2 / 2` changes by less
    /// than this per unit time over the last time unit; `None` runs to `t_end`.
    pub steady_tolerance: Option<f64>,
    /// `kernel.operators`: `standard` (METHOD.md §4) or `corrected`.
    pub operators: Operators,
    /// `time.dt` (dimensionless), given or from `time.cfl`.
    pub dt: f64,
    /// `time.cfl`, when the step comes from the advective condition `dt <= C dx / max |u_0|`.
    pub cfl: Option<f64>,
    /// `time.t_end` (dimensionless).
    pub t_end: f64,
    /// `time.scheme`.
    pub scheme: Scheme,
    /// `time.divergence_relaxation`: the time over which the divergence an approximate
    /// projection leaves is removed (docs/eulerian.md (A.5)); `None`: in every step (§2).
    pub divergence_relaxation: Option<f64>,
    /// `particles.motion`.
    pub motion: Motion,
    /// `particles.position_update`: `interpolated` (METHOD.md §6) or `anchored`.
    pub position_rule: PositionRule,
    /// `particles.shifting = "fickian"` with `particles.shifting_coefficient` (default none).
    pub shifting: Option<ShiftParams>,
    /// `particles.sort_interval`: steps between re-sorts along the Morton curve (0: never).
    pub sort_interval: usize,
    /// `particles.neighbour_skin`: skin of the Verlet candidates in `dx` (0: search every time).
    pub neighbour_skin: f64,
    /// `solver.tolerance`: relative residual of both linear solves.
    pub tolerance: f64,
    /// `solver.preconditioner`: `auto` (default: IC(0) below 6,000 unknowns, AMG above), `ic0`
    /// (METHOD.md §5), `mic0`, `amg`, or `direct` (sparse Cholesky).
    pub preconditioner: Preconditioner,
    /// `solver.pressure_preconditioner`: the pressure system's own choice (default: the same
    /// as `solver.preconditioner`), e.g. `direct` for the pressure of fixed particles while the
    /// near-identity viscous systems keep IC(0).
    pub pressure_preconditioner: Preconditioner,
    /// `solver.reuse_hierarchy`: keep AMG hierarchies across steps until they slow down.
    pub reuse_hierarchy: bool,
    /// `solver.threads`: threads of the parallel loops (0: the current pool, all cores).
    pub threads: usize,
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
    /// `output.vtk_format`: `binary` (default) or `ascii` `.vtu` arrays.
    pub vtk_format: VtkFormat,
    /// `output.units`: units of the ParaView series and the profile.
    pub units: Units,
    /// `[free_surface]`: the fluid has a free surface, found by these thresholds (METHOD.md §8).
    pub free_surface: Option<SurfaceParams>,
    /// `physics.gravity` (m/s^2, along `-y`; 0 without).
    pub gravity: f64,
    /// `time.adaptive`: the step of each step from the advective and gravity-wave conditions,
    /// at most `dt` (`time.dt` or the step of `time.cfl`).
    pub adaptive: Option<AdaptiveStep>,
    /// What the set-up warns about (the fluid above nothing under gravity, ...): printed when
    /// the run starts and recorded in `summary.json`.
    pub warnings: Vec<String>,
}

impl CaseSettings {
    /// Reynolds number `rho U H / eta`.
    pub fn re(&self) -> f64 {
        self.rho * self.velocity * self.length / self.eta
    }

    /// Gravity as a dimensionless body force `g H / U^2 = 1 / Fr^2` (along `-y`).
    pub fn gravity_dimensionless(&self) -> f64 {
        self.gravity * self.length / (self.velocity * self.velocity)
    }

    /// Froude number `U / sqrt(g H)` (`None` without gravity).
    pub fn froude(&self) -> Option<f64> {
        (self.gravity > 0.0).then(|| self.velocity / (self.gravity * self.length).sqrt())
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
        let text = crate::case::limits::read_case_file(path)?;
        Self::parse(&text, &source, overrides)
    }

    /// Parses case-file text named `source` and validates it.
    pub fn parse(text: &str, source: &str, overrides: &[String]) -> Result<Self> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let at = e.span().map_or(0, |s| s.start).min(text.len());
            let line = text[..at].matches('\n').count() + 1;
            let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
            Error::Syntax {
                source_name: source.to_string(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let mut set = HashSet::new();
        for o in overrides {
            set.insert(apply_override(&mut table, o)?);
        }
        let defaults = Defaults::default();
        let mut cfg = read(Reader::root(source, &set, &table, &defaults))?;
        cfg.resolved = resolved(&table, &defaults);
        if let Some(toml::Value::Table(case)) = cfg.resolved.get_mut("case") {
            case.entry("name").or_insert(cfg.name.clone().into());
        } else {
            let case = toml::Table::from_iter([("name".to_string(), cfg.name.clone().into())]);
            cfg.resolved.insert("case".into(), case.into());
        }
        Ok(cfg)
    }
}

fn positive(x: f64) -> bool {
    x > 0.0
}

fn fraction(x: f64) -> bool {
    x > 0.0 && x < 1.0
}

/// The file format this reader takes (`version` key).
pub const VERSION: i64 = 1;

fn read(mut root: Reader) -> Result<CaseSettings> {
    let mut cfg = CaseSettings::default();
    let version = root.usize("version", None, 1)?;
    if version as i64 != VERSION {
        let msg = format!("this isph reads version {VERSION}, got {version}");
        return Err(root.err("version", msg));
    }
    read_case(&mut root, &mut cfg)?;
    read_physics(&mut root, &mut cfg)?;
    read_resolution(&mut root, &mut cfg)?;
    let re = cfg.re();
    let domain = read_domain(&mut root)?;
    cfg.flow = FlowSpec {
        region: read_fluid(&mut root, &domain)?,
        walls: read_walls(&mut root)?,
        initial: Some(read_initial(&mut root, re)?),
        forcing: Some(read_forcing(&mut root, re)?),
        exact: read_exact(&mut root, re)?,
        domain,
        ..Default::default()
    };
    cfg.flow.options = read_boundary(&mut root)?;
    check_size(&root, &cfg.flow.domain, cfg.n, cfg.k)?;
    crate::case::limits::check_fluid(&root, &cfg.flow.region, &cfg.flow.domain, cfg.n)?;
    check_support(&root, &cfg)?;
    read_free_surface(&mut root, &mut cfg)?;
    read_time(&mut root, &mut cfg)?;
    read_numerics(&mut root, &mut cfg)?;
    let (dx, support) = (cfg.dx(), 2.0 * cfg.k * cfg.dx());
    check(&root, &mut cfg.flow, dx, support)?;
    cfg.probes = read_probes(&mut root, &cfg.flow, dx)?;
    if let Some(i) = cfg.images_of_particle {
        let count = cfg.flow.region.fill(&cfg.flow.domain, dx).len();
        if i >= count {
            let msg = format!(
                "particle {i} does not exist: the lattice holds {count} (0 to {})",
                count - 1
            );
            return Err(root.err("output.images_of_particle", msg));
        }
    }
    if let Some(c) = cfg.cfl {
        cfl_step(&root, &mut cfg, c)?;
    }
    crate::case::limits::check_adaptive_steps(&root, &cfg)?;
    let (flow, dx) = (&cfg.flow, cfg.dx());
    surface_checks::check_detection(&root, flow, cfg.free_surface, dx, cfg.k)?;
    let above_nothing = surface_checks::fluid_above_nothing(flow, cfg.gravity, dx);
    cfg.warnings.extend(above_nothing);
    cfg.warnings.extend(free_surface_warnings(&cfg));
    root.finish()?;
    Ok(cfg)
}

fn read_case(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut case = root.section("case", false)?;
    cfg.name = case.string("name")?.unwrap_or_else(|| "case".into());
    if !safe_file_name(&cfg.name) {
        let msg = format!(
            "{:?} cannot name output files: use letters, digits, '_', '-' and '.', not \
             starting with '.' (one path component)",
            cfg.name
        );
        return Err(case.err("name", msg));
    }
    case.finish()
}

/// One path component of letters, digits, `_`, `-` and `.`, not starting with `.`.
fn safe_file_name(name: &str) -> bool {
    let ok = |c: char| c.is_ascii_alphanumeric() || "_-.".contains(c);
    !name.is_empty() && name.len() <= 100 && !name.starts_with('.') && name.chars().all(ok)
}

fn read_physics(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut phys = root.section("physics", true)?;
    cfg.rho = phys.f64("rho", None, "positive", positive)?;
    cfg.eta = phys.f64("eta", None, "positive", positive)?;
    cfg.length = phys.f64("length", None, "positive", positive)?;
    cfg.gravity = phys.f64(
        "gravity",
        Some(0.0),
        "zero or positive (m/s^2, along -y)",
        |g| g >= 0.0,
    )?;
    // with gravity the reference velocity defaults to sqrt(g H) (Froude number 1)
    let default_velocity = (cfg.gravity > 0.0).then(|| (cfg.gravity * cfg.length).sqrt());
    cfg.velocity = phys.f64("velocity", default_velocity, "positive", positive)?;
    crate::case::scales::check_physics(&phys, cfg)?;
    phys.finish()
}

fn read_resolution(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut res = root.section("resolution", true)?;
    cfg.n = res.usize("n", None, 2)?;
    res.finish()?;
    let mut kern = root.section("kernel", true)?;
    cfg.k = kern.f64("k", None, "positive", positive)?;
    let ops = [
        ("standard", Operators::Standard),
        ("corrected", Operators::Corrected),
        ("corrected_gradient", Operators::CorrectedGradient),
    ];
    cfg.operators = kern.choice("operators", Some(Operators::Standard), &ops)?;
    kern.finish()
}

/// The support `2h` must fit in every periodic length (one image of each neighbour).
fn check_support(root: &Reader, cfg: &CaseSettings) -> Result<()> {
    let d = &cfg.flow.domain;
    let h2 = 2.0 * cfg.k * cfg.dx();
    for a in (0..2).filter(|&a| d.periodic[a]) {
        if h2 > d.length(a) {
            let msg = format!(
                "support 2h = {h2:.3} exceeds the periodic length {} at n = {}",
                d.length(a),
                cfg.n
            );
            return Err(root.err("kernel.k", msg));
        }
    }
    Ok(())
}

fn read_time(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut time = root.section("time", true)?;
    let t_end = time.f64("t_end", None, "positive", positive)?;
    // free-surface cases adapt their step by default; then time.dt (if given) caps the step
    // and time.cfl is the advective coefficient
    let adaptive = time.bool("adaptive", cfg.free_surface.is_some())?;
    if time.has("cfl") && !(adaptive && time.has("dt")) {
        if time.has("dt") {
            return Err(time.err("cfl", "give time.dt or time.cfl, not both"));
        }
        cfg.cfl = Some(time.f64("cfl", None, "positive", positive)?);
        cfg.dt = t_end;
    } else {
        cfg.dt = time.f64("dt", None, "positive", positive)?;
        check_steps(&time, "dt", t_end, cfg.dt)?;
        // an adaptive run lands on t_end whatever its largest step; a fixed step must divide it
        let steps = (t_end / cfg.dt).round();
        if !adaptive && (steps < 1.0 || ((steps * cfg.dt - t_end) / t_end).abs() > 1e-9) {
            let msg = format!(
                "must be a whole number of steps dt = {}, got {t_end}",
                cfg.dt
            );
            return Err(time.err("t_end", msg));
        }
    }
    if time.has("steady_tolerance") {
        let tol = time.f64("steady_tolerance", None, "positive", positive)?;
        cfg.steady_tolerance = Some(tol);
    }
    let schemes = [("pmiii", Scheme::Pmiii), ("pmii", Scheme::Pmii)];
    cfg.scheme = time.choice("scheme", None, &schemes)?;
    if time.has("divergence_relaxation") {
        let tau = time.f64("divergence_relaxation", None, "positive", |v| v > 0.0)?;
        if cfg.free_surface.is_some() {
            let why =
                "not with a free surface (its Dirichlet rows hold div u*, not the relaxed source)";
            return Err(time.err("divergence_relaxation", why));
        }
        cfg.divergence_relaxation = Some(tau);
    }
    if adaptive {
        let c = time.f64("cfl", Some(0.25), "in (0, 1]", |c| c > 0.0 && c <= 1.0)?;
        let cg = time.f64("gravity_wave", Some(0.25), "in (0, 1]", |c| {
            c > 0.0 && c <= 1.0
        })?;
        cfg.adaptive = Some(AdaptiveStep {
            cfl: c,
            gravity_wave: cg,
        });
    }
    cfg.t_end = t_end;
    time.finish()
}

/// Free-surface choices that are allowed but known to be poor (docs/free_surface.md).
fn free_surface_warnings(cfg: &CaseSettings) -> Vec<String> {
    let mut w = Vec::new();
    if cfg.free_surface.is_none() {
        return w;
    }
    if cfg.operators == Operators::Standard {
        w.push(
            "free surface with kernel.operators = \"standard\": the symmetric gradient of §4 is \
             not consistent where the surface cuts the support (spurious surface acceleration \
             of order phi / h): use \"corrected\" or \"corrected_gradient\""
                .to_string(),
        );
    }
    if cfg.position_rule == PositionRule::Interpolated {
        w.push(
            "free surface with particles.position_update = \"interpolated\": the kernel sum \
             below 1 at the surface slows the surface particles; \"anchored\" is not biased"
                .to_string(),
        );
    }
    w
}

/// `[free_surface]`: its presence says the fluid has one (METHOD.md §8);
/// `divergence_threshold` of the detection, in (1, 2) (2D: `div r` is 2 inside, about 1 on a
/// flat surface).
fn read_free_surface(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    if !root.has("free_surface") {
        return Ok(());
    }
    let mut sec = root.section("free_surface", false)?;
    let what = "in (1, 2): div r is 2 inside the fluid and about 1 on a flat surface";
    let divergence = sec.f64("divergence_threshold", Some(1.5), what, |d| {
        d > 1.0 && d < 2.0
    })?;
    let what = "in [0, 1] (dx beyond the surface particles)";
    let offset = sec.f64("offset", Some(0.5), what, |d| (0.0..=1.0).contains(&d))?;
    let positive_pressure = sec.bool("positive_pressure", false)?;
    sec.finish()?;
    cfg.free_surface = Some(SurfaceParams {
        divergence,
        offset,
        positive_pressure,
    });
    cfg.flow.free_surface = true;
    Ok(())
}

/// `dt = t_end / ceil(t_end max|u_0| / (C dx))`: the largest step of a whole number that keeps
/// `max|u_0| dt <= C dx`; `max|u_0|` is at least the reference velocity 1 (a flow from rest is
/// driven to speeds of order 1).
fn cfl_step(root: &Reader, cfg: &mut CaseSettings, c: f64) -> Result<()> {
    let init = cfg.flow.initial.as_ref().expect("read");
    let nodes = cfg.flow.region.fill(&cfg.flow.domain, cfg.dx());
    let umax = nodes
        .iter()
        .map(|p| init.u.eval(p.x, p.y, 0.0).hypot(init.v.eval(p.x, p.y, 0.0)))
        .fold(1.0f64, f64::max);
    let steps = (cfg.t_end * umax / (c * cfg.dx())).ceil();
    check_steps(root, "time.cfl", cfg.t_end, cfg.t_end / steps)?;
    cfg.dt = cfg.t_end / steps.max(1.0);
    Ok(())
}

/// `[boundary]`: the image method of METHOD.md §7.
fn read_boundary(root: &mut Reader) -> Result<BoundaryOptions> {
    let mut sec = root.section("boundary", false)?;
    let methods = [("tangents", true), ("mirror", false)];
    let tangents = sec.choice("images", Some(true), &methods)?;
    // mirror images have no markers: their keys are refused, not defaulted
    for key in ["weighting", "marker_spacing"] {
        if !tangents && sec.has(key) {
            let msg = "mirror images have no markers: remove it or use images = \"tangents\"";
            return Err(sec.err(key, msg));
        }
    }
    let rules = [("kernel", Weighting::Kernel), ("count", Weighting::Count)];
    let (weighting, marker_spacing) = if tangents {
        let weighting = sec.choice("weighting", Some(Weighting::Kernel), &rules)?;
        (
            weighting,
            sec.f64("marker_spacing", Some(1.0), "positive", positive)?,
        )
    } else {
        (Weighting::Kernel, 1.0)
    };
    let what = "in [0, 0.5] (dx; the lattice puts particles dx/2 from a wall)";
    let min_wall_distance = sec.f64("min_wall_distance", Some(0.1), what, |d| {
        (0.0..=0.5).contains(&d)
    })?;
    sec.finish()?;
    Ok(BoundaryOptions {
        tangents,
        weighting,
        marker_spacing,
        min_wall_distance,
    })
}

/// The optional sections: particles, solver, output.
fn read_numerics(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut parts = root.section("particles", false)?;
    let motions = [
        ("lagrangian", Motion::Lagrangian),
        ("frozen", Motion::Frozen),
        ("eulerian", Motion::Eulerian),
        ("ale", Motion::Ale),
    ];
    cfg.motion = parts.choice("motion", Some(Motion::Lagrangian), &motions)?;
    if matches!(cfg.motion, Motion::Eulerian | Motion::Ale) && cfg.free_surface.is_some() {
        let why = "a free surface moves with its particles: use \"lagrangian\"";
        return Err(parts.err("motion", why));
    }
    let rules = [
        ("interpolated", PositionRule::Interpolated),
        ("anchored", PositionRule::Anchored),
    ];
    cfg.position_rule =
        parts.choice("position_update", Some(PositionRule::Interpolated), &rules)?;
    cfg.sort_interval = parts.usize("sort_interval", Some(20), 0)?;
    cfg.neighbour_skin = parts.f64("neighbour_skin", Some(0.3), "in [0, 2]", |v| {
        (0.0..=2.0).contains(&v)
    })?;
    let shifting = [("none", false), ("fickian", true)];
    let shift = parts.choice("shifting", Some(false), &shifting)?;
    let coefficient = parts.f64("shifting_coefficient", Some(2.0), "positive", positive)?;
    if shift && cfg.motion.is_fixed() {
        return Err(parts.err("shifting", "fixed particles are not shifted: use \"none\""));
    }
    let wall_gap = parts.opt_f64("shifting_wall_gap")?;
    if wall_gap.is_some_and(|g| !(0.0..=4.0).contains(&g)) {
        return Err(parts.err("shifting_wall_gap", "must be in [0, 4] (units of dx)"));
    }
    cfg.shifting = shift.then_some(ShiftParams {
        coefficient,
        wall_gap,
    });
    parts.finish()?;
    let mut sol = root.section("solver", false)?;
    cfg.tolerance = sol.f64("tolerance", Some(1e-10), "in (0, 1)", fraction)?;
    cfg.max_iterations = sol.usize("max_iterations", Some(2000), 1)?;
    cfg.max_speed = sol.f64("max_speed", Some(1e3), "positive", positive)?;
    let pres = [
        ("ic0", Preconditioner::Ic0),
        ("mic0", Preconditioner::Mic0),
        ("amg", Preconditioner::Amg),
        ("auto", Preconditioner::Auto),
        ("direct", Preconditioner::Direct),
    ];
    cfg.preconditioner = sol.choice("preconditioner", Some(Preconditioner::Auto), &pres)?;
    cfg.pressure_preconditioner =
        sol.choice("pressure_preconditioner", Some(cfg.preconditioner), &pres)?;
    cfg.reuse_hierarchy = sol.bool("reuse_hierarchy", true)?;
    cfg.threads = sol.usize("threads", Some(0), 0)?;
    if cfg.threads > 1024 {
        return Err(sol.err(
            "threads",
            format!("at most 1024 threads, got {}", cfg.threads),
        ));
    }
    cfg.position_tolerance = sol.f64("position_tolerance", Some(1e-9), "positive", positive)?;
    cfg.max_position_iterations = sol.usize("max_position_iterations", Some(20), 1)?;
    cfg.broyden_tolerance = sol.f64("broyden_tolerance", Some(1e-12), "positive", positive)?;
    cfg.broyden_max_iterations = sol.usize("broyden_max_iterations", Some(50), 1)?;
    sol.finish()?;
    let mut out = root.section("output", false)?;
    cfg.output_interval = out.usize("interval", Some(10), 0)?;
    cfg.vtk = out.bool("vtk", true)?;
    if out.has("images_of_particle") {
        cfg.images_of_particle = Some(out.usize("images_of_particle", None, 0)?);
    }
    let formats = [("binary", VtkFormat::Binary), ("ascii", VtkFormat::Ascii)];
    cfg.vtk_format = out.choice("vtk_format", Some(VtkFormat::Binary), &formats)?;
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

    /// A fixed step must divide `t_end`; an adaptive run lands on `t_end` whatever its largest
    /// step, so any `t_end` goes (the dam break with `time.dt = 0.01`).
    #[test]
    fn only_a_fixed_step_must_divide_the_end_time() {
        let t_end = ["time.t_end=1.66513".to_string()];
        let err = CaseSettings::parse(CASE, "poiseuille.toml", &t_end).unwrap_err();
        assert!(err.to_string().contains("whole number of steps"), "{err}");
        let dam = include_str!("../../cases/dam_break.toml");
        let cfg = CaseSettings::parse(dam, "dam_break.toml", &t_end).unwrap();
        assert!(cfg.adaptive.is_some() && cfg.t_end == 1.66513);
        let fixed = [t_end[0].clone(), "time.adaptive=false".to_string()];
        assert!(CaseSettings::parse(dam, "dam_break.toml", &fixed).is_err());
    }

    #[test]
    fn seed_parameters_give_the_seed_reynolds_number() {
        let cfg = CaseSettings::parse(CASE, "poiseuille.toml", &[]).unwrap();
        assert!((cfg.re() - 1.25e-2).abs() < 1e-15);
        assert_eq!((cfg.n, cfg.n_steps(), cfg.scheme), (40, 100, Scheme::Pmiii));
        // the dimensionless force 8/Re that drives the centre-line velocity 1 (METHOD.md §9)
        let f = cfg.flow.forcing.as_ref().unwrap();
        assert_eq!(f[0].eval(0.3, 0.1, 0.0), 8.0 / cfg.re());
        // half-channel walls: the wall at y = 1/2 with normal +y, the symmetry line with -y;
        // with markers (the default) one per dx along each (the ends meet across the period)
        let normals = |cfg: &CaseSettings| -> Vec<[f64; 2]> {
            cfg.flow
                .boundaries
                .iter()
                .map(|b| b.normal.into())
                .collect()
        };
        let up = normals(&cfg).iter().filter(|n| **n == [0.0, 1.0]).count();
        let down = normals(&cfg).iter().filter(|n| **n == [0.0, -1.0]).count();
        assert_eq!((up, down, cfg.flow.boundaries.len()), (40, 40, 80));
        let set = ["boundary.images=\"mirror\"".to_string()];
        let mirror = CaseSettings::parse(CASE, "poiseuille.toml", &set).unwrap();
        assert_eq!(normals(&mirror), vec![[0.0, 1.0], [0.0, -1.0]]);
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
