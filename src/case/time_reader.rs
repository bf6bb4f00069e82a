//! `[time]` and `[free_surface]`: the step (fixed, from `time.cfl`, or adaptive), the run's
//! end and steady state, and the free surface's detection and boundary condition (§8).

use crate::case::case_settings::CaseSettings;
use crate::case::limits::check_steps;
use crate::case::toml_reader::{positive, Reader};
use crate::error::Result;
use crate::sph::free_surface::SurfaceParams;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{AdvectionScheme, PressureUpdate, Scheme};
use crate::time::position::PositionRule;
use crate::time::step_size::AdaptiveStep;

pub(crate) fn read_time(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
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
        cfg.divergence_relaxation = Some(tau);
    }
    read_pressure_update(&mut time, cfg)?;
    let schemes = [
        ("adams_bashforth", AdvectionScheme::AdamsBashforth),
        ("heun", AdvectionScheme::Heun),
    ];
    let default = Some(AdvectionScheme::AdamsBashforth);
    cfg.advection = time.choice("advection", default, &schemes)?;
    read_pressure_stabilization(&mut time, cfg)?;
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

/// `time.pressure_stabilization = alpha` (docs/eulerian.md (S.1)): PMII only, not with (A.5),
/// a free surface or a singular pressure problem (no outflow); the motion is checked with
/// `[particles]` (`options_reader`).
fn read_pressure_stabilization(time: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let key = "pressure_stabilization";
    if !time.has(key) {
        return Ok(());
    }
    let alpha = time.f64(key, None, "positive", |v| v > 0.0)?;
    let why = if cfg.scheme != Scheme::Pmii {
        Some("needs time.scheme = \"pmii\": it stabilises PMII's pressure q")
    } else if cfg.divergence_relaxation.is_some() {
        Some(
            "not with time.divergence_relaxation: the kept divergence would hold the \
              stabilisation's own and add it again (measured: the runs grow)",
        )
    } else if cfg.free_surface.is_some() {
        Some(
            "not with a free surface: with its Dirichlet rows the stabilised solve stalls \
              (docs/eulerian.md)",
        )
    } else {
        None
    };
    if let Some(why) = why {
        return Err(time.err(key, why));
    }
    cfg.pressure_stabilization = Some(alpha);
    Ok(())
}

/// `time.pressure_update` (docs/eulerian.md (A.6)); checked against the motion with
/// `[particles]` (`options_reader`).
fn read_pressure_update(time: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
    let updates = [
        ("incremental", PressureUpdate::Incremental),
        ("recomputed", PressureUpdate::Recomputed),
    ];
    cfg.pressure_update = time.choice(
        "pressure_update",
        Some(PressureUpdate::Incremental),
        &updates,
    )?;
    if cfg.pressure_update == PressureUpdate::Incremental {
        return Ok(());
    }
    if cfg.scheme != Scheme::Pmii {
        let why = "applies to PMII only (PMIII solves for its whole pressure in every step)";
        return Err(time.err("pressure_update", why));
    }
    if cfg.divergence_relaxation.is_none() {
        let why = "\"recomputed\" needs time.divergence_relaxation: without it the last step's \
                   leftover divergence, re-projected, enters every step's pressure as e^n / dt";
        return Err(time.err("pressure_update", why));
    }
    Ok(())
}

/// Free-surface choices that are allowed but known to be poor (docs/free_surface.md).
pub(crate) fn free_surface_warnings(cfg: &CaseSettings) -> Vec<String> {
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
pub(crate) fn read_free_surface(root: &mut Reader, cfg: &mut CaseSettings) -> Result<()> {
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
pub(crate) fn cfl_step(root: &Reader, cfg: &mut CaseSettings, c: f64) -> Result<()> {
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
