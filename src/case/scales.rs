//! The physical scales of `[physics]` and the dimensionless numbers derived from them, each
//! refused outside a range where the solver's arithmetic means something, naming its key.

use crate::case::case_settings::CaseSettings;
use crate::case::limits::sci;
use crate::case::toml_reader::Reader;
use crate::error::Result;

/// Every SI input (and every unit derived from them) lies in `[1e-30, SI_RANGE]`: no
/// fluid or length of a flow lies beyond, and products of a few of them stay normal numbers.
pub const SI_RANGE: f64 = 1e30;
/// `Re` at least this: at `Re = 1.25e-6` the shipped Poiseuille flow is wrong by 72 % at N = 40
/// (4.6 % at `1.25e-5`, 0.16 % at its own `1.25e-2`): the viscous system's right side `1/Re`
/// swamps what the tolerance resolves.
pub const MIN_RE: f64 = 1e-6;
/// `Re` at most this: the viscous term `1/Re` is then below the round-off of the others.
pub const MAX_RE: f64 = 1e12;
/// The dimensionless gravity `g L / U^2 = 1/Fr^2` at most this (and at least `1e-12`).
pub const MAX_GRAVITY: f64 = 1e12;

/// Refuses `value` (called `what`) outside `[lo, hi]` under `key`, in `%e` style.
fn within(sec: &Reader, key: &str, what: &str, value: f64, (lo, hi): (f64, f64)) -> Result<()> {
    if value >= lo && value <= hi {
        return Ok(());
    }
    let msg = format!(
        "{what} = {} is outside [{}, {}]",
        sci(value),
        sci(lo),
        sci(hi)
    );
    Err(sec.err(key, msg))
}

/// The inputs of `[physics]`, the units derived from them, `Re` and `1/Fr^2`.
pub(crate) fn check_physics(phys: &Reader, cfg: &CaseSettings) -> Result<()> {
    let si = (1e-30, SI_RANGE);
    within(phys, "rho", "rho", cfg.rho, si)?;
    within(phys, "eta", "eta", cfg.eta, si)?;
    within(phys, "length", "length", cfg.length, si)?;
    if cfg.gravity > 0.0 {
        within(phys, "gravity", "gravity", cfg.gravity, si)?;
    }
    within(phys, "velocity", "velocity", cfg.velocity, si)?;
    let time_unit = cfg.length / cfg.velocity;
    within(phys, "velocity", "the time unit L / U", time_unit, si)?;
    let pressure_unit = cfg.eta * cfg.velocity / cfg.length;
    within(
        phys,
        "eta",
        "the pressure unit eta U / L",
        pressure_unit,
        si,
    )?;
    within(
        phys,
        "eta",
        "Re = rho U L / eta",
        cfg.re(),
        (MIN_RE, MAX_RE),
    )?;
    if cfg.gravity > 0.0 {
        let g = cfg.gravity_dimensionless();
        let range = (1e-12, MAX_GRAVITY);
        within(phys, "gravity", "1/Fr^2 = g L / U^2", g, range)?;
    }
    Ok(())
}
