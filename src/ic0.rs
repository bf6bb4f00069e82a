//! Incomplete Cholesky factorisation with zero fill, IC(0).

use crate::error::{Error, Result};
use crate::sparse::Csr;

/// `A ~ L L^T` with `L` on the lower-triangular pattern of `A`.
#[derive(Debug, Clone)]
pub struct Ic0 {
    /// Lower triangle (diagonal last in each row), row-wise.
    lower: Csr,
    /// The same factor stored by columns (the rows of `L^T`), for the backward solve.
    upper: Csr,
}

impl Ic0 {
    /// Factors the symmetric matrix `a`. Fails with [`Error::Breakdown`] if a pivot is not
    /// positive (cannot happen for the M-matrices isph assembles).
    pub fn new(a: &Csr) -> Result<Self> {
        let n = a.n();
        let mut lower = lower_triangle(a);
        // position of the diagonal in each row (last entry of the row)
        for i in 0..n {
            let (start, end) = (lower.offsets[i], lower.offsets[i + 1]);
            for p in start..end {
                let k = lower.cols[p] as usize;
                // dot of row i and row k over columns < k
                let (ks, ke) = (lower.offsets[k], lower.offsets[k + 1]);
                let mut s = lower.vals[p];
                let (mut a1, mut a2) = (start, ks);
                while a1 < p && a2 < ke - 1 {
                    let (c1, c2) = (lower.cols[a1], lower.cols[a2]);
                    if c1 == c2 {
                        s -= lower.vals[a1] * lower.vals[a2];
                        a1 += 1;
                        a2 += 1;
                    } else if c1 < c2 {
                        a1 += 1;
                    } else {
                        a2 += 1;
                    }
                }
                if k == i {
                    if s <= 0.0 || !s.is_finite() {
                        return Err(Error::Breakdown { row: i, pivot: s });
                    }
                    lower.vals[p] = s.sqrt();
                } else {
                    lower.vals[p] = s / lower.vals[ke - 1];
                }
            }
        }
        let upper = transpose(&lower);
        Ok(Self { lower, upper })
    }

    /// Solves `L L^T z = r`.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        let n = r.len();
        for i in 0..n {
            let (c, v) = self.lower.row(i);
            let last = c.len() - 1;
            let s: f64 = c[..last]
                .iter()
                .zip(v)
                .map(|(&j, &l)| l * z[j as usize])
                .sum();
            z[i] = (r[i] - s) / v[last];
        }
        for i in (0..n).rev() {
            let (c, v) = self.upper.row(i);
            // row i of L^T: diagonal first
            let s: f64 = c[1..]
                .iter()
                .zip(&v[1..])
                .map(|(&j, &u)| u * z[j as usize])
                .sum();
            z[i] = (z[i] - s) / v[0];
        }
    }
}

fn lower_triangle(a: &Csr) -> Csr {
    let rows = (0..a.n())
        .map(|i| {
            let (c, v) = a.row(i);
            c.iter()
                .zip(v)
                .filter(|(&j, _)| j as usize <= i)
                .map(|(&j, &x)| (j, x))
                .collect()
        })
        .collect();
    Csr::from_rows(rows)
}

fn transpose(m: &Csr) -> Csr {
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); m.n()];
    for i in 0..m.n() {
        let (c, v) = m.row(i);
        for (&j, &x) in c.iter().zip(v) {
            rows[j as usize].push((i as u32, x));
        }
    }
    Csr::from_rows(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a tridiagonal matrix IC(0) is the exact Cholesky factor.
    #[test]
    fn exact_on_tridiagonal() {
        let n = 50;
        let rows = (0..n)
            .map(|i| {
                let mut r = vec![(i as u32, 2.5)];
                if i > 0 {
                    r.push((i as u32 - 1, -1.0));
                }
                if i + 1 < n {
                    r.push((i as u32 + 1, -1.0));
                }
                r
            })
            .collect();
        let a = Csr::from_rows(rows);
        let ic = Ic0::new(&a).unwrap();
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let b = a.mul(&x_true);
        let mut x = vec![0.0; n];
        ic.apply(&b, &mut x);
        for (a, b) in x.iter().zip(&x_true) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn indefinite_matrix_breaks_down() {
        let a = Csr::from_rows(vec![vec![(0, 1.0), (1, 2.0)], vec![(0, 2.0), (1, 1.0)]]);
        assert!(matches!(Ic0::new(&a), Err(Error::Breakdown { row: 1, .. })));
    }
}
