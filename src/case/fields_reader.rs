//! The field sections of a case file: `[initial]`, `[forcing]` and `[exact]`, as expressions.

use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::expression::Expression;
use crate::flows::exact::FieldSolution;

/// Initial velocity (and pressure) in `x, y`.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialFields {
    /// `u_x(x, y)` at `t = 0`.
    pub u: Expression,
    /// `u_y(x, y)` at `t = 0`.
    pub v: Expression,
    /// `p(x, y)`: the `p^{-1/2}` PMII starts from (METHOD.md §2; 0 if not given).
    pub p: Option<Expression>,
}

/// An exact solution for error measurement.
#[derive(Debug, Clone, PartialEq)]
pub enum ExactSpec {
    /// The start-up Poiseuille series of METHOD.md §9 (`y` from the channel centre, wall at
    /// `y = 1/2`).
    Poiseuille,
    /// Start-up Couette flow: walls at `y = 0` (fixed) and `y = 1` (moving at 1).
    Couette,
    /// The strained free patch (`flows::strained_patch`): the unit circle about the origin
    /// released with `u = (x, -y)`.
    StrainedPatch,
    /// Expressions in `x, y, t`; the pressure in the solver's units `eta U / L`.
    Fields(Box<FieldSolution>),
}

/// `[initial]`: `u`, `v` (default 0) and the optional `p`.
pub(crate) fn read_initial(root: &mut Reader, re: f64) -> Result<InitialFields> {
    let mut sec = root.section("initial", false)?;
    let u = sec.expression("u", Some(0.0), false, re)?.expect("default");
    let v = sec.expression("v", Some(0.0), false, re)?.expect("default");
    let p = sec.expression("p", None, false, re)?;
    sec.finish()?;
    Ok(InitialFields { u, v, p })
}

/// `[forcing]`: the dimensionless body force `f* = f L / U^2`, components `x` and `y`.
pub(crate) fn read_forcing(root: &mut Reader, re: f64) -> Result<[Expression; 2]> {
    let mut sec = root.section("forcing", false)?;
    let fx = sec.expression("x", Some(0.0), true, re)?.expect("default");
    let fy = sec.expression("y", Some(0.0), true, re)?.expect("default");
    sec.finish()?;
    Ok([fx, fy])
}

/// `[exact]`: `builtin = "poiseuille" | "couette" | "strained_patch"`, or expressions `u`, `v` (and `p`).
pub(crate) fn read_exact(root: &mut Reader, re: f64) -> Result<Option<ExactSpec>> {
    if !root.has("exact") {
        return Ok(None);
    }
    let mut sec = root.section("exact", false)?;
    let spec = if sec.has("builtin") {
        for k in ["u", "v", "p"] {
            if sec.has(k) {
                return Err(sec.err(k, "give either builtin or expressions, not both"));
            }
        }
        let names = [("poiseuille", 0), ("couette", 1), ("strained_patch", 2)];
        match sec.choice("builtin", None, &names)? {
            0 => ExactSpec::Poiseuille,
            1 => ExactSpec::Couette,
            _ => ExactSpec::StrainedPatch,
        }
    } else {
        let missing = "missing key: give builtin, or the expressions u and v (and p)";
        let u = sec.expression("u", None, true, re)?;
        let u = u.ok_or_else(|| sec.err("u", missing))?;
        let v = sec.expression("v", None, true, re)?;
        let v = v.ok_or_else(|| sec.err("v", missing))?;
        let p = sec.expression("p", None, true, re)?;
        ExactSpec::Fields(Box::new(FieldSolution { u, v, p }))
    };
    sec.finish()?;
    Ok(Some(spec))
}
