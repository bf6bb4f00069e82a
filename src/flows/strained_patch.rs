//! The strained free patch: a unit circle of fluid about the origin, in free space without
//! gravity, released with the strain field `u = (x, -y)`, stretches into an ellipse of
//! semi-axes `a(t)` along `x` and `b(t) = 1 / a(t)` (Monaghan 1994, J. Comput. Phys. 110:399,
//! "elliptical drop"; Colagrossi & Landrini 2003). The velocity stays linear,
//! `u = A(t) (x, -y)` with `A = a'/a`, so its Laplacian vanishes and viscosity does not act in
//! the interior; Euler's equations give the pressure
//!
//! ```text
//! p = P_0 - (1/2) [ (A' + A^2) x^2 + (A^2 - A') y^2 ],   P_0 = (1/2) (A' + A^2) a^2
//! ```
//!
//! and `p = 0` on the ellipse requires `A' (a^2 + b^2) = A^2 (b^2 - a^2)`. With `a = e^s`,
//! `b = e^{-s}` that is `s'' = -s'^2 tanh(2 s)`, whose first integral with `s'(0) = 1` is
//! `s' = 1 / sqrt(cosh 2 s)`: the one equation integrated here (classical RK4). Units: lengths
//! of the radius, velocities of the initial strain rate times the radius, `rho = 1`; the
//! pressure is returned in the solver's `eta U / L`, `Re` times the above.

use crate::flows::exact::ExactSolution;
use crate::geometry::vec2::Vec2;
use std::sync::Mutex;

/// The largest RK4 step in `t` for `s(t)` (its error is below 1e-13 at `t = 1`).
const STEP: f64 = 1e-3;

/// The strained patch's exact solution at Reynolds number `re`.
#[derive(Debug)]
pub struct StrainedPatch {
    /// Reynolds number (for the pressure's units).
    pub re: f64,
    /// The last `(t, s(t))` computed: the error norms ask for one time at every particle.
    last: Mutex<Option<(u64, f64)>>,
}

impl StrainedPatch {
    /// The solution at Reynolds number `re`.
    pub fn new(re: f64) -> Self {
        Self {
            re,
            last: Mutex::new(None),
        }
    }

    /// `s(t) = ln a(t)`: RK4 from `s(0) = 0` in `ceil(t / STEP)` equal steps (the same steps
    /// for the same `t`, so a value does not depend on which times were asked before).
    pub fn stretch(&self, t: f64) -> f64 {
        let key = t.to_bits();
        if let Ok(last) = self.last.lock() {
            if let Some((k, s)) = *last {
                if k == key {
                    return s;
                }
            }
        }
        let rate = |s: f64| 1.0 / (2.0 * s).cosh().sqrt();
        let n = (t.abs() / STEP).ceil().max(1.0) as usize;
        let h = t / n as f64;
        let mut s = 0.0;
        for _ in 0..n {
            let k1 = rate(s);
            let k2 = rate(s + 0.5 * h * k1);
            let k3 = rate(s + 0.5 * h * k2);
            let k4 = rate(s + h * k3);
            s += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        if let Ok(mut last) = self.last.lock() {
            *last = Some((key, s));
        }
        s
    }

    /// `(a, A, A')` at `t`.
    pub fn axis_and_strain(&self, t: f64) -> (f64, f64, f64) {
        let s = self.stretch(t);
        let strain = 1.0 / (2.0 * s).cosh().sqrt();
        (s.exp(), strain, -strain * strain * (2.0 * s).tanh())
    }
}

impl ExactSolution for StrainedPatch {
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        let (_, strain, _) = self.axis_and_strain(t);
        Vec2::new(strain * x.x, -strain * x.y)
    }

    fn pressure(&self, x: Vec2, t: f64) -> Option<f64> {
        let (a, strain, rate) = self.axis_and_strain(t);
        let (cx, cy) = (rate + strain * strain, strain * strain - rate);
        let p = 0.5 * (cx * (a * a - x.x * x.x) - cy * x.y * x.y);
        Some(self.re * p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pressure vanishes on the ellipse `x^2 / a^2 + y^2 a^2 = 1` at every time, and the
    /// momentum equation holds: `du/dt + (u . grad) u = -grad p / Re` by finite differences.
    #[test]
    fn the_pressure_vanishes_on_the_ellipse_and_balances_the_acceleration() {
        let patch = StrainedPatch::new(1e3);
        for t in [0.0, 0.3, 0.8] {
            let (a, _, _) = patch.axis_and_strain(t);
            for k in 0..8 {
                let phi = k as f64 * 0.7;
                let x = Vec2::new(a * phi.cos(), phi.sin() / a);
                let p = patch.pressure(x, t).unwrap();
                assert!(p.abs() < 1e-9 * patch.re, "p = {p} at t = {t}");
            }
            let x = Vec2::new(0.4, -0.3);
            let e = 1e-5;
            let u = |x: Vec2, t: f64| patch.velocity(x, t);
            let p = |x: Vec2| patch.pressure(x, t).unwrap() / patch.re;
            let dudt = (u(x, t + e) - u(x, (t - e).max(0.0))) / if t > 0.0 { 2.0 * e } else { e };
            let ux = (u(x + Vec2::new(e, 0.0), t) - u(x - Vec2::new(e, 0.0), t)) / (2.0 * e);
            let uy = (u(x + Vec2::new(0.0, e), t) - u(x - Vec2::new(0.0, e), t)) / (2.0 * e);
            let v = u(x, t);
            let acc = dudt + ux * v.x + uy * v.y;
            let gp = Vec2::new(
                (p(x + Vec2::new(e, 0.0)) - p(x - Vec2::new(e, 0.0))) / (2.0 * e),
                (p(x + Vec2::new(0.0, e)) - p(x - Vec2::new(0.0, e))) / (2.0 * e),
            );
            assert!((acc + gp).norm() < 1e-5, "t = {t}: {acc:?} against {gp:?}");
        }
    }

    /// `s' = 1 / sqrt(cosh 2s)` integrates to `t = int_0^s sqrt(cosh 2 sigma) d sigma`
    /// (Simpson's rule on the inverse), and `a = e^s` grows.
    #[test]
    fn the_stretch_inverts_its_integral() {
        let patch = StrainedPatch::new(1.0);
        let s = patch.stretch(0.8);
        let m = 2000;
        let f = |x: f64| (2.0 * x).cosh().sqrt();
        let h = s / m as f64;
        let simpson: f64 = (0..=m)
            .map(|k| {
                let w = if k == 0 || k == m {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(k as f64 * h)
            })
            .sum::<f64>()
            * h
            / 3.0;
        assert!((simpson - 0.8).abs() < 1e-12, "{simpson}");
        assert!(s > 0.5 && s < 0.8);
    }
}
