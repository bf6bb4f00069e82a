//! Conjugate gradient preconditioned by IC(0), for the SPD systems of METHOD.md §5.

use crate::linalg::csr::Csr;
use crate::linalg::solve::{dot, Method, StopReason};
pub use crate::linalg::solve::{SolveError, SolveInfo, SolveParams};

/// Solves `A x = b` from the initial guess in `x`; `pre(r, z)` applies the symmetric positive
/// definite preconditioner `z = M^-1 r` (IC(0), a multigrid cycle).
pub fn solve(
    a: &Csr,
    pre: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    params: SolveParams,
) -> Result<SolveInfo, SolveError> {
    let stop = |iterations, residual, reason| {
        Err(SolveError {
            info: SolveInfo {
                iterations,
                residual,
            },
            reason,
            method: Method::Pcg,
        })
    };
    let n = b.len();
    let bnorm = dot(b, b).sqrt();
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(SolveInfo {
            iterations: 0,
            residual: 0.0,
        });
    }
    let mut r = a.mul(x);
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let mut z = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut residual = dot(&r, &r).sqrt() / bnorm;
    if !residual.is_finite() {
        return stop(0, residual, StopReason::NotFinite);
    }
    pre(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut iterations = 0;
    // a NaN residual does not end the loop as converged
    while residual > params.tolerance || residual.is_nan() {
        if !residual.is_finite() {
            return stop(iterations, residual, StopReason::NotFinite);
        }
        if iterations == params.max_iterations {
            return stop(iterations, residual, StopReason::IterationLimit);
        }
        a.mul_into(&p, &mut q);
        let pq = dot(&p, &q);
        if pq == 0.0 {
            return stop(iterations, residual, StopReason::Breakdown);
        }
        let alpha = rz / pq;
        x.iter_mut().zip(&p).for_each(|(xi, pi)| *xi += alpha * pi);
        r.iter_mut().zip(&q).for_each(|(ri, qi)| *ri -= alpha * qi);
        residual = dot(&r, &r).sqrt() / bnorm;
        if residual <= params.tolerance {
            // converged: the next direction is not needed (one application of an exact
            // preconditioner is the whole solve)
            iterations += 1;
            break;
        }
        pre(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.iter_mut()
            .zip(&z)
            .for_each(|(pi, zi)| *pi = zi + beta * *pi);
        iterations += 1;
    }
    Ok(SolveInfo {
        iterations,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::ic0::Ic0;

    /// The 5-point Laplacian plus `shift` on an `m x m` grid: SPD for `shift > 0`.
    fn grid_matrix(m: usize, shift: f64) -> Csr {
        let idx = |i: usize, j: usize| (i + m * j) as u32;
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let mut r = vec![(k as u32, 4.0 + shift)];
                if i > 0 {
                    r.push((idx(i - 1, j), -1.0));
                }
                if i + 1 < m {
                    r.push((idx(i + 1, j), -1.0));
                }
                if j > 0 {
                    r.push((idx(i, j - 1), -1.0));
                }
                if j + 1 < m {
                    r.push((idx(i, j + 1), -1.0));
                }
                r
            })
            .collect();
        Csr::from_rows(rows)
    }

    #[test]
    fn manufactured_system_converges_with_few_iterations() {
        let a = grid_matrix(40, 0.01);
        let x_true: Vec<f64> = (0..a.n())
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let b = a.mul(&x_true);
        let pre = Ic0::new(&a).unwrap();
        let mut x = vec![0.0; a.n()];
        let params = SolveParams {
            tolerance: 1e-12,
            max_iterations: 500,
        };
        let info = solve(&a, |r, z| pre.apply(r, z), &b, &mut x, params).unwrap();
        let r = a.mul(&x);
        let res = r
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
            / b.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(res <= 1e-12 && (res - info.residual).abs() < 1e-13);
        // IC(0) on a 1600-unknown Laplacian: unpreconditioned CG needs ~120
        assert!(info.iterations < 60, "{} iterations", info.iterations);
        let err = crate::linalg::csr::max_abs_diff(&x, &x_true);
        assert!(err < 1e-8, "error {err}");
    }

    /// MIC(0) reaches the same tolerance as IC(0) in fewer iterations on a Laplacian.
    #[test]
    fn mic0_needs_fewer_iterations_than_ic0() {
        let a = grid_matrix(60, 1e-4);
        let x_true: Vec<f64> = (0..a.n()).map(|i| ((i as f64) * 0.01).sin()).collect();
        let b = a.mul(&x_true);
        let params = SolveParams {
            tolerance: 1e-10,
            max_iterations: 1000,
        };
        let mut its = Vec::new();
        for omega in [0.0, crate::linalg::ic0::MIC_OMEGA] {
            let mut x = vec![0.0; a.n()];
            let ic = Ic0::modified(&a, omega).unwrap();
            let info = solve(&a, |r, z| ic.apply(r, z), &b, &mut x, params).unwrap();
            let err = crate::linalg::csr::max_abs_diff(&x, &x_true);
            assert!(err < 1e-6, "omega {omega}: error {err}");
            its.push(info.iterations);
        }
        assert!(
            its[1] * 3 < its[0] * 2,
            "IC(0) {} vs MIC(0) {} iterations",
            its[0],
            its[1]
        );
    }

    #[test]
    fn exact_initial_guess_needs_no_iteration_and_zero_rhs_gives_zero() {
        let a = grid_matrix(10, 1.0);
        let pre = Ic0::new(&a).unwrap();
        let x_true = vec![1.0; a.n()];
        let b = a.mul(&x_true);
        let mut x = x_true.clone();
        let info = solve(
            &a,
            |r, z| pre.apply(r, z),
            &b,
            &mut x,
            SolveParams::default(),
        )
        .unwrap();
        assert_eq!(info.iterations, 0);
        let mut x = vec![3.0; a.n()];
        let info = solve(
            &a,
            |r, z| pre.apply(r, z),
            &vec![0.0; a.n()],
            &mut x,
            SolveParams::default(),
        )
        .unwrap();
        assert_eq!((info.iterations, x[5]), (0, 0.0));
    }

    #[test]
    fn too_few_iterations_is_a_typed_error() {
        let a = grid_matrix(30, 0.0);
        let pre = Ic0::new(&a).unwrap();
        let b = vec![1.0; a.n()];
        let mut x = vec![0.0; a.n()];
        let params = SolveParams {
            tolerance: 1e-14,
            max_iterations: 3,
        };
        let err = solve(&a, |r, z| pre.apply(r, z), &b, &mut x, params).unwrap_err();
        assert_eq!(err.info.iterations, 3);
        assert!(err.info.residual > 1e-14);
    }
}
