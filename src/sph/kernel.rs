//! The cubic-spline kernel of METHOD.md §3, in 2D.

use std::f64::consts::PI;

/// Cubic spline `W(r, h)` with support radius `2h` (METHOD.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicSpline {
    h: f64,
    w0: f64,
}

impl CubicSpline {
    /// A kernel of smoothing length `h > 0`.
    pub fn new(h: f64) -> Self {
        assert!(h > 0.0, "smoothing length must be positive");
        Self {
            h,
            w0: 15.0 / (7.0 * PI * h * h),
        }
    }

    /// The smoothing length `h`.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The support radius `2h`.
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// `W(r, h)`.
    pub fn w(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q < 1.0 {
            self.w0 * (2.0 / 3.0 - q * q + 0.5 * q * q * q)
        } else if q < 2.0 {
            let s = 2.0 - q;
            self.w0 * s * s * s / 6.0
        } else {
            0.0
        }
    }

    /// `dW/dr (r, h)`.
    pub fn dw(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q < 1.0 {
            self.w0 * (-2.0 * q + 1.5 * q * q) / self.h
        } else if q < 2.0 {
            let s = 2.0 - q;
            -self.w0 * 0.5 * s * s / self.h
        } else {
            0.0
        }
    }

    /// `F = (1/r) dW/dr`, never positive; finite as `r -> 0` (limit `-2 w0 / h^2`).
    pub fn f(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q < 1.0 {
            self.w0 * (-2.0 + 1.5 * q) / (self.h * self.h)
        } else {
            self.dw(r) / r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Midpoint-rule integral of `g(r) 2 pi r` over `[0, 2h]`.
    fn radial_integral(kernel: &CubicSpline, g: impl Fn(f64) -> f64) -> f64 {
        let n = 20_000;
        let dr = kernel.support() / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                g(r) * 2.0 * PI * r * dr
            })
            .sum()
    }

    #[test]
    fn normalised_to_one() {
        for h in [0.01, 0.3, 2.0] {
            let k = CubicSpline::new(h);
            assert_relative_eq!(radial_integral(&k, |r| k.w(r)), 1.0, epsilon = 1e-7);
        }
    }

    #[test]
    fn compact_support_and_continuity() {
        let k = CubicSpline::new(0.5);
        assert_eq!(k.w(1.0), 0.0);
        assert_eq!(k.w(1.3), 0.0);
        assert_eq!(k.dw(1.0 + 1e-12), 0.0);
        // continuous value and slope at q = 1
        assert_relative_eq!(k.w(0.5 - 1e-12), k.w(0.5 + 1e-12), epsilon = 1e-9);
        assert_relative_eq!(k.dw(0.5 - 1e-12), k.dw(0.5 + 1e-12), epsilon = 1e-9);
        assert!(k.w(0.0) > k.w(0.2) && k.w(0.2) > k.w(0.7));
    }

    #[test]
    fn derivative_matches_finite_difference_and_f_is_nonpositive() {
        let k = CubicSpline::new(0.7);
        for i in 1..140 {
            let r = i as f64 * 0.01;
            let fd = (k.w(r + 1e-6) - k.w(r - 1e-6)) / 2e-6;
            assert_relative_eq!(k.dw(r), fd, epsilon = 1e-6, max_relative = 1e-6);
            assert!(k.f(r) <= 0.0);
            assert_relative_eq!(k.f(r), k.dw(r) / r, max_relative = 1e-12);
        }
    }

    /// Second moment: `-(1/2) int F r^2 dA = 1`, the identity behind the gradient and Laplacian.
    #[test]
    fn second_moment_of_f_is_one() {
        let k = CubicSpline::new(0.2);
        let m = -0.5 * radial_integral(&k, |r| k.f(r) * r * r);
        assert_relative_eq!(m, 1.0, epsilon = 1e-6);
    }

    /// On a square lattice the kernel sum, first and second moments are close to their continuous
    /// values, and the first moment vanishes by symmetry.
    #[test]
    fn lattice_moments() {
        let dx = 0.1;
        // kernel sums computed apart from this code (scripts/lattice_sums.py)
        let oracle = [
            (1.2, 0.9997573067322307),
            (1.52, 1.0034864504084942),
            (2.0, 0.9999576128739694),
            (3.0, 0.9999728052415402),
        ];
        for (kk, sum) in oracle {
            let kernel = CubicSpline::new(kk * dx);
            let n = (2.0 * kk).ceil() as i32 + 1;
            let (mut s0, mut s1, mut s2) = (0.0, [0.0; 2], 0.0);
            for i in -n..=n {
                for j in -n..=n {
                    let (x, y) = (i as f64 * dx, j as f64 * dx);
                    let w = kernel.w((x * x + y * y).sqrt()) * dx * dx;
                    s0 += w;
                    s1[0] += w * x;
                    s1[1] += w * y;
                    s2 += w * x * x;
                }
            }
            // continuous: int W x^2 dA = (1/2) int W r^2 dA
            let c2 = 0.5 * radial_integral(&kernel, |r| kernel.w(r) * r * r);
            assert!(
                (s0 - sum).abs() < 1e-12,
                "k = {kk}: kernel sum {s0} vs {sum}"
            );
            assert!(s1[0].abs() < 1e-15 && s1[1].abs() < 1e-15);
            assert!((s2 - c2).abs() < 0.05 * c2, "k = {kk}: {s2} vs {c2}");
        }
    }
}
