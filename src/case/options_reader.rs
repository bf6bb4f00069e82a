//! The optional sections `[boundary]` (the image method of §7), `[particles]`, `[solver]` and
//! `[output]`.

use crate::boundary::tangents::Weighting;
use crate::case::case_settings::{CaseSettings, LoadReference, Units, VtkFormat};
use crate::case::flow::BoundaryOptions;
use crate::case::toml_reader::{fraction, positive, Reader};
use crate::error::Result;
use crate::linalg::amg::Transfers;
use crate::linalg::krylov::Preconditioner;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{AdvectionScheme, Motion, ParticleVolumes, PressureUpdate};
use crate::time::position::PositionRule;
use crate::time::shifting::ShiftParams;

/// `[boundary]`: the image method of METHOD.md §7.
pub(crate) fn read_boundary(root: &mut Reader) -> Result<BoundaryOptions> {
    let mut sec = root.section("boundary", false)?;
    let methods = [("tangents", true), ("mirror", false)];
    let tangents = sec.choice("images", Some(true), &methods)?;
    // mirror images have no markers: their keys are refused, not defaulted
    for key in ["weighting", "marker_spacing", "curved_walls"] {
        if !tangents && sec.has(key) {
            let msg = "mirror images have no markers: remove it or use images = \"tangents\"";
            return Err(sec.err(key, msg));
        }
    }
    let rules = [("kernel", Weighting::Kernel), ("count", Weighting::Count)];
    let curved = [("reflected", false), ("extrapolated", true)];
    let (weighting, marker_spacing, extrapolate_curved) = if tangents {
        let weighting = sec.choice("weighting", Some(Weighting::Kernel), &rules)?;
        (
            weighting,
            sec.f64("marker_spacing", Some(1.0), "positive", positive)?,
            sec.choice("curved_walls", Some(false), &curved)?,
        )
    } else {
        (Weighting::Kernel, 1.0, false)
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
        extrapolate_curved,
    })
}

/// The optional sections: particles, solver, loads, output (in that order: the first error
/// found is the one reported).
pub(crate) fn read_numerics(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    read_particles(root, cfg)?;
    read_solver(root, cfg)?;
    cfg.load_reference = read_loads(root)?;
    read_output(root, cfg)
}

/// `[particles]`: their motion (checked against the free surface, the operators and open
/// boundaries), the position rule, re-sorting, the Verlet skin and the shifting.
fn read_particles(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut parts = root.section("particles", false)?;
    let motions = [
        ("lagrangian", Motion::Lagrangian),
        ("frozen", Motion::Frozen),
        ("eulerian", Motion::Eulerian),
        ("ale", Motion::Ale),
    ];
    cfg.motion = parts.choice("motion", Some(Motion::Lagrangian), &motions)?;
    if cfg.motion == Motion::Eulerian && cfg.free_surface.is_some() {
        let why = "a free surface moves with its particles: use \"lagrangian\" or \"ale\"";
        return Err(parts.err("motion", why));
    }
    if cfg.motion != Motion::Eulerian && cfg.advection == AdvectionScheme::Heun {
        let why = "\"heun\" is for Eulerian particles (particles.motion = \"eulerian\"): \
                   its corrector re-projects on the configuration of x^n";
        return Err(root.err("time.advection", why));
    }
    if cfg.motion.is_fixed() && cfg.pressure_update == PressureUpdate::Recomputed {
        let why = "\"recomputed\" is for moving particles (lagrangian, ale): with fixed ones \
                   the incremental pressure of METHOD.md §2 is stable and its velocity second \
                   order in time";
        return Err(root.err("time.pressure_update", why));
    }
    if !cfg.motion.is_fixed() && cfg.operators == Operators::Quartic {
        let why = "the quartic operators need fixed particles (particles.motion = \"eulerian\" \
                   or \"frozen\"): on moving particles their pressure matrix loses definiteness \
                   and its solve fails within a few steps";
        return Err(root.err("kernel.operators", why));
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
    let speeds = [("largest", false), ("local", true)];
    let local_speed = parts.choice("shifting_speed", Some(false), &speeds)?;
    cfg.shifting = shift.then_some(ShiftParams {
        coefficient,
        wall_gap,
        local_speed,
    });
    let volumes = [
        ("uniform", ParticleVolumes::Uniform),
        ("transported", ParticleVolumes::Transported),
        ("number_density", ParticleVolumes::NumberDensity),
    ];
    cfg.volumes = parts.choice("volumes", Some(ParticleVolumes::Uniform), &volumes)?;
    if cfg.volumes != ParticleVolumes::Uniform && cfg.motion != Motion::Ale {
        let why = "only ALE particles carry volumes of their own (the lattice's dx^2 is \
                   exact for fixed ones): use particles.motion = \"ale\" or \"uniform\"";
        return Err(parts.err("volumes", why));
    }
    parts.finish()
}

/// `[solver]`: the linear solves, their preconditioners, threads and the position iterations.
fn read_solver(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let mut sol = root.section("solver", false)?;
    cfg.tolerance = sol.f64("tolerance", Some(1e-10), "in (0, 1)", fraction)?;
    cfg.change_tolerance = sol.opt_f64("change_tolerance")?;
    if cfg.change_tolerance.is_some_and(|c| !fraction(c)) {
        return Err(sol.err("change_tolerance", "must be in (0, 1)"));
    }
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
    let transfers = [("stored", Transfers::Stored), ("formed", Transfers::Formed)];
    cfg.amg_transfers = sol.choice("amg_transfers", Some(Transfers::Stored), &transfers)?;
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
    sol.finish()
}

/// `[output]`: frame interval and format, units.
fn read_output(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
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

/// `[loads]`: the reference length and speed of the drag and lift coefficients, both or none.
fn read_loads(root: &mut Reader) -> Result<Option<LoadReference>> {
    let mut sec = root.section("loads", false)?;
    let length = sec.opt_f64("reference_length")?;
    let speed = sec.opt_f64("reference_speed")?;
    let reference = match (length, speed) {
        (None, None) => None,
        (Some(length), Some(speed)) => {
            for (k, v) in [("reference_length", length), ("reference_speed", speed)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(sec.err(k, format!("{v} is not a positive length or speed")));
                }
            }
            Some(LoadReference { length, speed })
        }
        (Some(_), None) => {
            return Err(sec.err("reference_speed", "missing key (with reference_length)"))
        }
        (None, Some(_)) => {
            return Err(sec.err("reference_length", "missing key (with reference_speed)"))
        }
    };
    sec.finish()?;
    Ok(reference)
}
