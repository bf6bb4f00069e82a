//! The coarsest level's direct solve: dense LU with partial pivoting.

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;

/// `P A = L U` of a small matrix, stored row-major in one array.
#[derive(Debug, Clone)]
pub struct DenseLu {
    n: usize,
    lu: Vec<f64>,
    pivots: Vec<usize>,
}

impl DenseLu {
    /// Factors the square CSR matrix `a`; a zero pivot is [`Error::Breakdown`].
    pub fn new(a: &Csr) -> Result<Self> {
        let n = a.n();
        let mut lu = vec![0.0; n * n];
        for i in 0..n {
            let (c, v) = a.row(i);
            c.iter()
                .zip(v)
                .for_each(|(&j, &x)| lu[i * n + j as usize] += x);
        }
        let scale = lu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut pivots = vec![0; n];
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| lu[i * n + k].abs().total_cmp(&lu[j * n + k].abs()))
                .expect("k < n");
            pivots[k] = p;
            if p != k {
                for j in 0..n {
                    lu.swap(k * n + j, p * n + j);
                }
            }
            let pivot = lu[k * n + k];
            if pivot.abs() <= 1e-14 * scale || !pivot.is_finite() {
                return Err(Error::Breakdown { row: k, pivot });
            }
            for i in k + 1..n {
                let l = lu[i * n + k] / pivot;
                lu[i * n + k] = l;
                for j in k + 1..n {
                    lu[i * n + j] -= l * lu[k * n + j];
                }
            }
        }
        Ok(Self { n, lu, pivots })
    }

    /// `x = A^-1 b`.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        x.copy_from_slice(b);
        for k in 0..n {
            x.swap(k, self.pivots[k]);
        }
        for i in 0..n {
            let s: f64 = (0..i).map(|j| self.lu[i * n + j] * x[j]).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| self.lu[i * n + j] * x[j]).sum();
            x[i] = (x[i] - s) / self.lu[i * n + i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix that needs pivoting (zero leading entry): `b = A x_true` gives `x_true` back.
    #[test]
    fn pivoted_lu_recovers_the_manufactured_solution() {
        let a = Csr::from_rows(vec![
            vec![(1, 2.0), (2, 1.0)],
            vec![(0, 1.0), (1, 1.0)],
            vec![(0, 3.0), (2, 4.0)],
        ]);
        let x_true = [1.0, -2.0, 0.5];
        let b = a.mul(&x_true);
        let mut x = [0.0; 3];
        DenseLu::new(&a).unwrap().solve(&b, &mut x);
        for (xi, ti) in x.iter().zip(x_true) {
            assert!((xi - ti).abs() < 1e-14, "{x:?}");
        }
    }
}
