//! Errors of every field against an exact solution.

use crate::error::{Error, Result};
use crate::flows::exact::ExactSolution;
use crate::geometry::vec2::Vec2;
use crate::sph::particles::Particles;

/// Error of the velocity vector.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VelocityError {
    /// RMS over the particles of `|u - u_exact|`.
    pub rms: f64,
    /// `rms` divided by the RMS of `|u_exact|` (`None` when the exact velocity is zero).
    pub rms_relative: Option<f64>,
    /// Largest `|u - u_exact|`.
    pub max: f64,
}

/// Error of the pressure after removing the mean of both computed and exact pressure.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PressureError {
    /// RMS of the difference.
    pub rms: f64,
    /// Largest difference.
    pub max: f64,
    /// `rms / max |p_exact|` (`None` when the exact pressure is uniform).
    pub rms_relative: Option<f64>,
    /// `max / max |p_exact|` (likewise).
    pub max_relative: Option<f64>,
}

/// All errors at one time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FieldErrors {
    /// The velocity vector.
    pub velocity: VelocityError,
    /// RMS error of the x component `u` alone (unidirectional flows along x).
    pub u_error_rms: f64,
    /// Largest error of `u`.
    pub u_error_max: f64,
    /// Largest `|v|`, the y component.
    pub max_abs_v: f64,
    /// The pressure, if the exact solution has one.
    pub pressure: Option<PressureError>,
}

/// Errors of `p`'s velocity at time `t` and pressure at `t_pressure` (`p^{n+1/2}` lives half a
/// step before the velocity). An exact value that is not finite is an error naming its key
/// (`exact.u`, `exact.v`, `exact.p`); the norms are computed scaled, so values near the largest
/// float do not overflow them.
pub fn field_errors(
    p: &Particles,
    exact: &dyn ExactSolution,
    t: f64,
    t_pressure: f64,
) -> Result<FieldErrors> {
    let exact_u: Vec<Vec2> = p.pos.iter().map(|x| exact.velocity(*x, t)).collect();
    for (x, ue) in p.pos.iter().zip(&exact_u) {
        if let Some(c) = (0..2).find(|&c| !ue[c].is_finite()) {
            return Err(not_finite(["exact.u", "exact.v"][c], t, *x));
        }
    }
    let diff: Vec<Vec2> = p.vel.iter().zip(&exact_u).map(|(&u, &ue)| u - ue).collect();
    let rms = scaled_rms(diff.iter().map(|d| d.x.hypot(d.y)));
    let exact_rms = scaled_rms(exact_u.iter().map(|u| u.x.hypot(u.y)));
    let largest = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0, f64::max);
    Ok(FieldErrors {
        velocity: VelocityError {
            rms,
            rms_relative: (exact_rms > 0.0).then(|| rms / exact_rms),
            max: largest(&mut diff.iter().map(|d| d.x.hypot(d.y))),
        },
        u_error_rms: scaled_rms(diff.iter().map(|d| d.x)),
        u_error_max: largest(&mut diff.iter().map(|d| d.x.abs())),
        max_abs_v: largest(&mut p.vel.iter().map(|u| u.y.abs())),
        pressure: pressure_error(p, exact, t_pressure)?,
    })
}

fn not_finite(key: &str, t: f64, x: Vec2) -> Error {
    Error::ExpressionNotFinite {
        key: key.to_string(),
        t,
        x,
    }
}

/// `sqrt(mean(v^2))` computed as `s sqrt(mean((v / s)^2))` with `s = max |v|`: no overflow
/// for values up to the largest float.
fn scaled_rms(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let scale = values.clone().fold(0.0, |m: f64, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + (v / scale).powi(2), n + 1));
    scale * (sum / n as f64).sqrt()
}

fn pressure_error(
    p: &Particles,
    exact: &dyn ExactSolution,
    t: f64,
) -> Result<Option<PressureError>> {
    let Some(pe) = p
        .pos
        .iter()
        .map(|x| exact.pressure(*x, t))
        .collect::<Option<Vec<f64>>>()
    else {
        return Ok(None);
    };
    if let Some(i) = pe.iter().position(|v| !v.is_finite()) {
        return Err(not_finite("exact.p", t, p.pos[i]));
    }
    let n = pe.len().max(1) as f64;
    // the mean of v / n: no overflow
    let mean = |v: &[f64]| v.iter().map(|x| x / n).sum::<f64>();
    let (mc, me) = (mean(&p.pressure), mean(&pe));
    let diff = p
        .pressure
        .iter()
        .zip(&pe)
        .map(|(pc, pe)| (pc - mc) - (pe - me));
    let scale = pe.iter().fold(0.0f64, |m, v| m.max((v - me).abs()));
    let rms = scaled_rms(diff.clone());
    let max = diff.fold(0.0f64, |m, d| m.max(d.abs()));
    let rel = |x: f64| (scale > 1e-300).then(|| x / scale);
    Ok(Some(PressureError {
        rms,
        max,
        rms_relative: rel(rms),
        max_relative: rel(max),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expression::Expression;
    use crate::flows::exact::FieldSolution;

    #[test]
    fn errors_of_a_known_perturbation() {
        let ex = FieldSolution {
            u: Expression::parse("1", true, 1.0).unwrap(),
            v: Expression::parse("0", true, 1.0).unwrap(),
            p: Some(Expression::parse("x", true, 1.0).unwrap()),
        };
        let mut p = Particles::at_rest(vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)], 1.0);
        p.vel = vec![Vec2::new(1.0, 0.3), Vec2::new(1.4, 0.0)];
        // computed pressure x + 5 + (0.1, -0.1): the constant goes with the mean
        p.pressure = vec![5.1, 5.9];
        let e = field_errors(&p, &ex, 0.0, 0.0).unwrap();
        assert!((e.velocity.rms - (0.25f64 / 2.0 * 1.0).sqrt()).abs() < 1e-15);
        assert!((e.velocity.max - 0.4).abs() < 1e-15 && (e.max_abs_v - 0.3).abs() < 1e-15);
        let pe = e.pressure.unwrap();
        assert!((pe.rms - 0.1).abs() < 1e-14 && (pe.max_relative.unwrap() - 0.2).abs() < 1e-14);
    }

    fn solution(u: &str) -> FieldSolution {
        FieldSolution {
            u: Expression::parse(u, true, 1.0).unwrap(),
            v: Expression::parse("0", true, 1.0).unwrap(),
            p: None,
        }
    }

    #[test]
    fn an_exact_value_that_stops_being_finite_names_its_key_and_time() {
        let p = Particles::at_rest(vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)], 1.0);
        let ex = solution("sqrt(0.015 - t)");
        assert!(field_errors(&p, &ex, 0.01, 0.01).is_ok());
        let e = field_errors(&p, &ex, 0.02, 0.02).unwrap_err();
        let Error::ExpressionNotFinite { key, t, .. } = &e else {
            panic!("{e}");
        };
        assert_eq!((key.as_str(), *t), ("exact.u", 0.02));
        assert!(e.is_input_error());
    }

    #[test]
    fn norms_of_values_near_the_largest_float_do_not_overflow() {
        let mut p = Particles::at_rest(
            vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 0.5),
            ],
            1.0,
        );
        p.vel = vec![Vec2::new(0.0, 0.0); 3];
        let e = field_errors(&p, &solution("1e300 * y"), 0.0, 0.0).unwrap();
        // |u - u_exact| = u_exact: rms sqrt((1 + 1 + 0.25) / 3) 1e300, relative exactly 1
        let rms = 1e300 * (2.25f64 / 3.0).sqrt();
        assert!((e.velocity.rms / rms - 1.0).abs() < 1e-14, "{e:?}");
        assert!((e.velocity.rms_relative.unwrap() - 1.0).abs() < 1e-14);
        assert!((e.u_error_rms / rms - 1.0).abs() < 1e-14);
    }
}
