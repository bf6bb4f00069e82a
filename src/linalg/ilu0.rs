//! Incomplete LU factorisation without fill, ILU(0), for the non-symmetric systems that inclined
//! walls and corrected operators produce (a preconditioner for [`crate::linalg::bicgstab`]).

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;

/// `L U ~ A` on the pattern of `A`: `L` unit lower (not stored on its diagonal), `U` upper.
#[derive(Debug, Clone)]
pub struct Ilu0 {
    /// `L` below the diagonal and `U` on and above it, in the pattern of `A`.
    lu: Csr,
    /// Position of the diagonal in each row.
    diag: Vec<usize>,
}

impl Ilu0 {
    /// Factors `a` (row-wise IKJ elimination restricted to the pattern). Every row must store
    /// its diagonal; a zero or non-finite pivot is an [`Error::Breakdown`].
    pub fn new(a: &Csr) -> Result<Self> {
        let n = a.n();
        let mut lu = a.clone();
        let mut diag = Vec::with_capacity(n);
        for i in 0..n {
            let (cols, _) = a.row(i);
            let d = cols
                .binary_search(&(i as u32))
                .map_err(|_| Error::Breakdown { row: i, pivot: 0.0 })?;
            diag.push(a.offsets[i] + d);
        }
        // where each column of row i sits, for the pattern-restricted updates
        let mut at = vec![usize::MAX; n];
        for i in 0..n {
            let (start, end) = (lu.offsets[i], lu.offsets[i + 1]);
            for p in start..end {
                at[lu.cols[p] as usize] = p;
            }
            for p in start..diag[i] {
                let k = lu.cols[p] as usize;
                let pivot = lu.vals[diag[k]];
                if pivot == 0.0 || !pivot.is_finite() {
                    return Err(Error::Breakdown { row: k, pivot });
                }
                let lik = lu.vals[p] / pivot;
                lu.vals[p] = lik;
                for q in diag[k] + 1..lu.offsets[k + 1] {
                    let j = lu.cols[q] as usize;
                    if at[j] != usize::MAX {
                        lu.vals[at[j]] -= lik * lu.vals[q];
                    }
                }
            }
            for p in start..end {
                at[lu.cols[p] as usize] = usize::MAX;
            }
            let pivot = lu.vals[diag[i]];
            if pivot == 0.0 || !pivot.is_finite() {
                return Err(Error::Breakdown { row: i, pivot });
            }
        }
        Ok(Self { lu, diag })
    }

    /// Solves `L U z = r`.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        let n = r.len();
        let lu = &self.lu;
        for i in 0..n {
            let mut s = r[i];
            for p in lu.offsets[i]..self.diag[i] {
                s -= lu.vals[p] * z[lu.cols[p] as usize];
            }
            z[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = z[i];
            for p in self.diag[i] + 1..lu.offsets[i + 1] {
                s -= lu.vals[p] * z[lu.cols[p] as usize];
            }
            z[i] = s / lu.vals[self.diag[i]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tridiagonal matrix has no fill: ILU(0) is its exact LU factorisation.
    #[test]
    fn tridiagonal_factor_is_exact() {
        let n = 50;
        let rows = (0..n)
            .map(|i| {
                let mut r = vec![(i as u32, 4.0 + i as f64 * 0.01)];
                if i > 0 {
                    r.push((i as u32 - 1, -1.5));
                }
                if i + 1 < n {
                    r.push((i as u32 + 1, -0.7));
                }
                r
            })
            .collect();
        let a = Csr::from_rows(rows);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let b = a.mul(&x_true);
        let mut x = vec![0.0; n];
        Ilu0::new(&a).unwrap().apply(&b, &mut x);
        let err = x
            .iter()
            .zip(&x_true)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "{err}");
    }

    #[test]
    fn a_missing_or_zero_pivot_is_a_breakdown() {
        let a = Csr::from_rows(vec![vec![(1, 1.0)], vec![(0, 1.0), (1, 1.0)]]);
        assert!(matches!(
            Ilu0::new(&a),
            Err(Error::Breakdown { row: 0, .. })
        ));
        let a = Csr::from_rows(vec![vec![(0, 0.0), (1, 1.0)], vec![(0, 1.0), (1, 1.0)]]);
        assert!(matches!(
            Ilu0::new(&a),
            Err(Error::Breakdown { row: 0, .. })
        ));
    }
}
