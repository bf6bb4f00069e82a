//! BiCGSTAB (van der Vorst, SIAM J. Sci. Stat. Comput. 13, 1992), right-preconditioned, for the
//! non-symmetric systems (inclined and curved walls, corrected operators); PCG stays for the
//! symmetric ones.

use crate::linalg::csr::Csr;
use crate::linalg::solve::{dot, norm, Method, SolveError, SolveInfo, SolveParams, StopReason};

/// Solves `A x = b` from the guess in `x`; `pre(r, z)` applies the preconditioner `z = M^-1 r`.
pub fn solve(
    a: &Csr,
    pre: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    params: SolveParams,
) -> Result<SolveInfo, SolveError> {
    let n = b.len();
    let bnorm = norm(b);
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(SolveInfo {
            iterations: 0,
            residual: 0.0,
        });
    }
    let mut r = a.mul(x);
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let shadow = r.clone();
    let (mut p, mut v) = (vec![0.0; n], vec![0.0; n]);
    let (mut y, mut z, mut s, mut t) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut info = SolveInfo {
        iterations: 0,
        residual: norm(&r) / bnorm,
    };
    let stop = |info: SolveInfo, reason| {
        Err(SolveError {
            info,
            reason,
            method: Method::Bicgstab,
        })
    };
    // a NaN residual does not end the loop as converged
    while info.residual > params.tolerance || info.residual.is_nan() {
        if !info.residual.is_finite() {
            return stop(info, StopReason::NotFinite);
        }
        if info.iterations == params.max_iterations {
            return stop(info, StopReason::IterationLimit);
        }
        let rho_new = dot(&shadow, &r);
        if rho_new == 0.0 || omega == 0.0 {
            return stop(info, StopReason::Breakdown);
        }
        let beta = (rho_new / rho) * (alpha / omega);
        rho = rho_new;
        for i in 0..n {
            p[i] = r[i] + beta * (p[i] - omega * v[i]);
        }
        pre(&p, &mut y);
        a.mul_into(&y, &mut v);
        let sv = dot(&shadow, &v);
        if sv == 0.0 {
            return stop(info, StopReason::Breakdown);
        }
        alpha = rho / sv;
        for i in 0..n {
            s[i] = r[i] - alpha * v[i];
        }
        info.iterations += 1;
        if norm(&s) / bnorm <= params.tolerance {
            x.iter_mut().zip(&y).for_each(|(xi, yi)| *xi += alpha * yi);
            r.copy_from_slice(&s);
            info.residual = norm(&r) / bnorm;
            break;
        }
        pre(&s, &mut z);
        a.mul_into(&z, &mut t);
        let tt = dot(&t, &t);
        omega = if tt == 0.0 { 0.0 } else { dot(&t, &s) / tt };
        for i in 0..n {
            x[i] += alpha * y[i] + omega * z[i];
            r[i] = s[i] - omega * t[i];
        }
        info.residual = norm(&r) / bnorm;
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::ilu0::Ilu0;

    /// Upwind convection-diffusion on an `m x m` grid: a non-symmetric M-matrix.
    fn convection_diffusion(m: usize, peclet: f64) -> Csr {
        let id = |i: usize, j: usize| (i * m + j) as u32;
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k / m, k % m);
                let mut row = vec![(k as u32, 4.0 + peclet)];
                // the neighbour's column, `None` past the boundary
                let mut add = |c: Option<u32>, v: f64| {
                    if let Some(c) = c {
                        row.push((c, v));
                    }
                };
                add(i.checked_sub(1).map(|i| id(i, j)), -1.0 - peclet);
                add((i + 1 < m).then(|| id(i + 1, j)), -1.0);
                add(j.checked_sub(1).map(|j| id(i, j)), -1.0);
                add((j + 1 < m).then(|| id(i, j + 1)), -1.0);
                row
            })
            .collect();
        Csr::from_rows(rows)
    }

    #[test]
    fn recovers_a_known_solution_of_a_nonsymmetric_system() {
        let a = convection_diffusion(30, 3.0);
        assert!(a.asymmetry() > 0.1, "asymmetry {}", a.asymmetry());
        let x_true: Vec<f64> = (0..a.n())
            .map(|i| ((i as f64) * 0.37).sin() + 0.5)
            .collect();
        let b = a.mul(&x_true);
        let params = SolveParams {
            tolerance: 1e-12,
            max_iterations: 500,
        };
        let ilu = Ilu0::new(&a).unwrap();
        let mut x = vec![0.0; a.n()];
        let with = solve(&a, |r, z| ilu.apply(r, z), &b, &mut x, params).unwrap();
        let err = x
            .iter()
            .zip(&x_true)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(with.residual <= 1e-12 && err < 1e-9, "{with:?} error {err}");
        // the true residual agrees with the reported one
        let r = a.mul(&x);
        let res = norm(&r.iter().zip(&b).map(|(p, q)| p - q).collect::<Vec<_>>()) / norm(&b);
        assert!(res < 1e-11, "{res}");
        let mut x = vec![0.0; a.n()];
        let without = solve(&a, |r, z| z.copy_from_slice(r), &b, &mut x, params).unwrap();
        assert!(
            with.iterations < without.iterations,
            "{with:?} vs {without:?}"
        );
    }

    #[test]
    fn too_few_iterations_is_a_typed_error() {
        let a = convection_diffusion(20, 1.0);
        let b = vec![1.0; a.n()];
        let params = SolveParams {
            tolerance: 1e-14,
            max_iterations: 2,
        };
        let mut x = vec![0.0; a.n()];
        let e = solve(&a, |r, z| z.copy_from_slice(r), &b, &mut x, params).unwrap_err();
        assert_eq!(
            (e.info.iterations, e.reason),
            (2, StopReason::IterationLimit)
        );
    }
}
