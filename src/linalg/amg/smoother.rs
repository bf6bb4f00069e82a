//! The parallel smoother of the multigrid cycle: Chebyshev polynomials in `D^-1 A` (Adams,
//! Brezina, Hu & Tuminaro, J. Comput. Phys. 188, 2003), one sparse product per degree, and the
//! spectral-radius estimate they need.

use crate::linalg::csr::Csr;
use rayon::prelude::*;

/// Power iterations for the spectral radius of `D^-1 A`.
const POWER_ITERATIONS: usize = 20;
/// Safety factor on the power-iteration estimate (which approaches `rho` from below).
const RHO_SAFETY: f64 = 1.1;

/// `max_i sum_j |a_ij| / |a_ii|`: Gershgorin's bound on the spectral radius of `D^-1 A`.
fn gershgorin(a: &Csr, inv_diag: &[f64]) -> f64 {
    (0..a.n())
        .map(|i| a.row(i).1.iter().map(|v| v.abs()).sum::<f64>() * inv_diag[i].abs())
        .fold(0.0, f64::max)
}

/// An upper estimate of the spectral radius of `D^-1 A`: power iterations from a fixed
/// pseudo-random start, times a safety factor (`RHO_SAFETY`), never above Gershgorin's bound.
pub fn spectral_radius(a: &Csr, inv_diag: &[f64]) -> f64 {
    let n = a.n();
    let mut x: Vec<f64> = (0..n)
        .map(|i| ((i as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0 - 0.5)
        .collect();
    let mut y = vec![0.0; n];
    let mut estimate = 0.0;
    for _ in 0..POWER_ITERATIONS {
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            break;
        }
        x.iter_mut().for_each(|v| *v /= norm);
        a.mul_into(&x, &mut y);
        y.iter_mut().zip(inv_diag).for_each(|(v, d)| *v *= d);
        estimate = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        std::mem::swap(&mut x, &mut y);
    }
    (RHO_SAFETY * estimate).min(gershgorin(a, inv_diag))
}

/// A Chebyshev smoother of degree `degree` on the eigenvalue interval `[lo, hi]` of `D^-1 A`.
#[derive(Debug, Clone)]
pub struct Chebyshev {
    /// `1 / a_ii`.
    pub inv_diag: Vec<f64>,
    /// Interval of `D^-1 A` damped.
    pub lo: f64,
    /// Upper end (the spectral-radius estimate).
    pub hi: f64,
    /// Degree (sparse products per sweep).
    pub degree: usize,
}

impl Chebyshev {
    /// The smoother damping `[hi / ratio, hi]`.
    pub fn new(inv_diag: Vec<f64>, hi: f64, ratio: f64, degree: usize) -> Self {
        Self {
            inv_diag,
            lo: hi / ratio,
            hi,
            degree,
        }
    }

    /// Improves `x` for `a x = b` (Saad, Iterative Methods, Alg. 12.1 on `D^-1 A`); `zero`
    /// says `x` is zero on entry (saves one product). `r`, `d`, `q` are work vectors.
    pub fn smooth(&self, a: &Csr, b: &[f64], x: &mut [f64], zero: bool, work: &mut Work) {
        let (theta, delta) = ((self.hi + self.lo) / 2.0, (self.hi - self.lo) / 2.0);
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        let Work { r, d, q } = work;
        if zero {
            r.par_iter_mut()
                .zip(b.par_iter().zip(&self.inv_diag))
                .for_each(|(ri, (bi, di))| *ri = bi * di);
        } else {
            a.mul_into(x, q);
            r.par_iter_mut()
                .zip(b.par_iter().zip(q.par_iter().zip(&self.inv_diag)))
                .for_each(|(ri, (bi, (qi, di)))| *ri = (bi - qi) * di);
        }
        d.par_iter_mut()
            .zip(r.par_iter())
            .for_each(|(di, ri)| *di = ri / theta);
        for k in 0..self.degree {
            x.par_iter_mut()
                .zip(d.par_iter())
                .for_each(|(xi, di)| *xi += di);
            if k + 1 == self.degree {
                break;
            }
            a.mul_into(d, q);
            let next = 1.0 / (2.0 * sigma - rho);
            let (c1, c2) = (next * rho, 2.0 * next / delta);
            r.par_iter_mut()
                .zip(d.par_iter_mut())
                .zip(q.par_iter().zip(&self.inv_diag))
                .for_each(|((ri, di), (qi, inv))| {
                    *ri -= qi * inv;
                    *di = c1 * *di + c2 * *ri;
                });
            rho = next;
        }
    }
}

/// Work vectors of one level.
#[derive(Debug, Clone, Default)]
pub struct Work {
    /// Residual (scaled by `D^-1`).
    pub r: Vec<f64>,
    /// Search direction.
    pub d: Vec<f64>,
    /// Product `A d`.
    pub q: Vec<f64>,
}

impl Work {
    /// Work vectors for `n` unknowns.
    pub fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            d: vec![0.0; n],
            q: vec![0.0; n],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the 1D Laplacian `D^-1 A` has spectral radius `1 + cos(pi / (n + 1))`: the estimate is
    /// above it and below Gershgorin's 2.
    #[test]
    fn the_estimate_bounds_the_laplacian_spectrum_from_above() {
        let n = 50;
        let a = crate::linalg::csr::tridiagonal(n, 2.0);
        let inv = vec![0.5; n];
        let exact = 1.0 + (std::f64::consts::PI / (n as f64 + 1.0)).cos();
        let rho = spectral_radius(&a, &inv);
        assert!(rho >= exact && rho <= 2.0, "{rho} vs {exact}");
    }

    /// Where Gershgorin's bound is loose the estimate is the power iteration's, times the safety
    /// factor: blocks `[[2, 1, 1], [1, 2, -1], [1, -1, 2]]` give `D^-1 A` the eigenvalues 1.5
    /// (twice) and 0, Gershgorin 2; the estimate must be `1.5 * RHO_SAFETY`.
    #[test]
    fn the_estimate_follows_the_spectrum_not_the_bound() {
        let block = [[2.0, 1.0, 1.0], [1.0, 2.0, -1.0], [1.0, -1.0, 2.0]];
        let rows = (0..300)
            .map(|i| {
                let (b, r) = (i / 3 * 3, i % 3);
                (0..3).map(|c| ((b + c) as u32, block[r][c])).collect()
            })
            .collect();
        let a = Csr::from_rows(rows);
        let rho = spectral_radius(&a, &vec![0.5; 300]);
        assert!((rho - 1.5 * RHO_SAFETY).abs() < 1e-9, "{rho}");
    }
}
