//! Errors of every field against an exact solution.

use crate::flows::exact::ExactSolution;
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
    /// RMS error of `u_x` alone (unidirectional flows along x).
    pub rms_ux: f64,
    /// Largest error of `u_x`.
    pub max_ux: f64,
    /// Largest `|u_y|`.
    pub max_abs_uy: f64,
    /// The pressure, if the exact solution has one.
    pub pressure: Option<PressureError>,
}

/// Errors of `p`'s velocity at time `t` and pressure at `t_pressure` (`p^{n+1/2}` lives half a
/// step before the velocity).
pub fn field_errors(
    p: &Particles,
    exact: &dyn ExactSolution,
    t: f64,
    t_pressure: f64,
) -> FieldErrors {
    let n = p.len().max(1) as f64;
    let (mut e2, mut u2, mut emax) = (0.0, 0.0, 0.0f64);
    let (mut ex2, mut exmax, mut uymax) = (0.0, 0.0f64, 0.0f64);
    for (x, u) in p.pos.iter().zip(&p.vel) {
        let ue = exact.velocity(*x, t);
        let d = [u[0] - ue[0], u[1] - ue[1]];
        let e = d[0].hypot(d[1]);
        e2 += e * e;
        u2 += ue[0] * ue[0] + ue[1] * ue[1];
        emax = emax.max(e);
        ex2 += d[0] * d[0];
        exmax = exmax.max(d[0].abs());
        uymax = uymax.max(u[1].abs());
    }
    let rms = (e2 / n).sqrt();
    FieldErrors {
        velocity: VelocityError {
            rms,
            rms_relative: (u2 > 0.0).then(|| rms / (u2 / n).sqrt()),
            max: emax,
        },
        rms_ux: (ex2 / n).sqrt(),
        max_ux: exmax,
        max_abs_uy: uymax,
        pressure: pressure_error(p, exact, t_pressure),
    }
}

fn pressure_error(p: &Particles, exact: &dyn ExactSolution, t: f64) -> Option<PressureError> {
    let pe: Vec<f64> = p
        .pos
        .iter()
        .map(|x| exact.pressure(*x, t))
        .collect::<Option<_>>()?;
    let n = pe.len().max(1) as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let (mc, me) = (mean(&p.pressure), mean(&pe));
    let (mut s2, mut max, mut scale) = (0.0, 0.0f64, 0.0f64);
    for (pc, pe) in p.pressure.iter().zip(&pe) {
        let d = (pc - mc) - (pe - me);
        s2 += d * d;
        max = max.max(d.abs());
        scale = scale.max((pe - me).abs());
    }
    let rms = (s2 / n).sqrt();
    let rel = |x: f64| (scale > 1e-300).then(|| x / scale);
    Some(PressureError {
        rms,
        max,
        rms_relative: rel(rms),
        max_relative: rel(max),
    })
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
        let mut p = Particles::at_rest(vec![[0.0, 0.0], [1.0, 0.0]], 1.0);
        p.vel = vec![[1.0, 0.3], [1.4, 0.0]];
        // computed pressure x + 5 + (0.1, -0.1): the constant goes with the mean
        p.pressure = vec![5.1, 5.9];
        let e = field_errors(&p, &ex, 0.0, 0.0);
        assert!((e.velocity.rms - (0.25f64 / 2.0 * 1.0).sqrt()).abs() < 1e-15);
        assert!((e.velocity.max - 0.4).abs() < 1e-15 && (e.max_abs_uy - 0.3).abs() < 1e-15);
        let pe = e.pressure.unwrap();
        assert!((pe.rms - 0.1).abs() < 1e-14 && (pe.max_relative.unwrap() - 0.2).abs() < 1e-14);
    }
}
