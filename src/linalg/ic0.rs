//! Incomplete Cholesky factorisation with zero fill, IC(0).

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;

/// Relaxation of the modified IC(0) (1 would be full MIC(0), fragile on the pinned singular
/// pressure matrix).
pub const MIC_OMEGA: f64 = 0.97;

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
        // where each column of the current row i is stored (usize::MAX: not in row i)
        let mut at = vec![usize::MAX; n];
        for i in 0..n {
            let (start, end) = (lower.offsets[i], lower.offsets[i + 1]);
            for p in start..end {
                at[lower.cols[p] as usize] = p;
            }
            for p in start..end {
                let k = lower.cols[p] as usize;
                // dot of row i and row k over columns < k (row k without its diagonal), in
                // column order; row i's entries of those columns are the ones before p
                let (ks, ke) = (lower.offsets[k], lower.offsets[k + 1]);
                let mut s = lower.vals[p];
                for q in ks..ke - 1 {
                    let a1 = at[lower.cols[q] as usize];
                    if a1 < p {
                        s -= lower.vals[a1] * lower.vals[q];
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
            for p in start..end {
                at[lower.cols[p] as usize] = usize::MAX;
            }
        }
        let upper = lower.transpose();
        Ok(Self { lower, upper })
    }

    /// Modified incomplete Cholesky: the fill that IC(0) drops at `(i, k)` is subtracted, times
    /// `omega`, from the diagonals of rows `i` and `k` (right-looking on the upper triangle).
    /// `omega = 0` is IC(0); `omega -> 1` is MIC(0), which keeps the row sums of `A` and needs
    /// far fewer iterations on Laplacian-like systems.
    pub fn modified(a: &Csr, omega: f64) -> Result<Self> {
        let mut upper = lower_triangle(a).transpose();
        let n = upper.n();
        for j in 0..n {
            let (start, end) = (upper.offsets[j], upper.offsets[j + 1]);
            let pivot = upper.vals[start];
            if pivot <= 0.0 || !pivot.is_finite() {
                return Err(Error::Breakdown { row: j, pivot });
            }
            let d = pivot.sqrt();
            upper.vals[start] = d;
            for p in start + 1..end {
                upper.vals[p] /= d;
            }
            for p in start + 1..end {
                let (i, uji) = (upper.cols[p] as usize, upper.vals[p]);
                for q in p..end {
                    let (k, ujk) = (upper.cols[q] as usize, upper.vals[q]);
                    let update = uji * ujk;
                    let (ri, _) = upper.row(i);
                    match ri.binary_search(&(k as u32)) {
                        Ok(pos) => upper.vals[upper.offsets[i] + pos] -= update,
                        Err(_) => {
                            // dropped fill: onto both diagonals (first entry of each row)
                            upper.vals[upper.offsets[i]] -= omega * update;
                            upper.vals[upper.offsets[k]] -= omega * update;
                        }
                    }
                }
            }
        }
        let lower = upper.transpose();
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

/// The entries of `a` on and below the diagonal (rows sorted by column, duplicates summed, as
/// `Csr::from_rows` makes them).
fn lower_triangle(a: &Csr) -> Csr {
    let sorted = (0..a.n()).all(|i| a.row(i).0.windows(2).all(|w| w[0] < w[1]));
    if !sorted {
        let rows = (0..a.n())
            .map(|i| {
                let (c, v) = a.row(i);
                let lower = c.iter().zip(v).filter(|(&j, _)| j as usize <= i);
                lower.map(|(&j, &x)| (j, x)).collect()
            })
            .collect();
        return Csr::from_rows(rows);
    }
    let mut m = Csr {
        offsets: Vec::with_capacity(a.n() + 1),
        cols: Vec::with_capacity(a.nnz() / 2 + a.n()),
        vals: Vec::with_capacity(a.nnz() / 2 + a.n()),
    };
    m.offsets.push(0);
    for i in 0..a.n() {
        let (c, v) = a.row(i);
        let end = c.partition_point(|&j| j as usize <= i);
        m.cols.extend_from_slice(&c[..end]);
        m.vals.extend_from_slice(&v[..end]);
        m.offsets.push(m.cols.len());
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a tridiagonal matrix IC(0) is the exact Cholesky factor.
    #[test]
    fn exact_on_tridiagonal() {
        let n = 50;
        let a = crate::linalg::csr::tridiagonal(n, 2.5);
        let ic = Ic0::new(&a).unwrap();
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let b = a.mul(&x_true);
        let mut x = vec![0.0; n];
        ic.apply(&b, &mut x);
        for (a, b) in x.iter().zip(&x_true) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    /// The right-looking factorisation with `omega = 0` is the same IC(0) as the up-looking one.
    #[test]
    fn modified_with_zero_omega_is_ic0_and_mic_keeps_row_sums() {
        let m: usize = 12;
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let mut r = vec![(k as u32, 4.01)];
                for (di, dj) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1), (1, 1), (-1, -1)] {
                    let (a, b) = (i as i32 + di, j as i32 + dj);
                    if (0..m as i32).contains(&a) && (0..m as i32).contains(&b) {
                        r.push(((a + m as i32 * b) as u32, -0.6));
                    }
                }
                r
            })
            .collect();
        let a = Csr::from_rows(rows);
        let (ic, mic0) = (Ic0::new(&a).unwrap(), Ic0::modified(&a, 0.0).unwrap());
        let diff = ic
            .lower
            .vals
            .iter()
            .zip(&mic0.lower.vals)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-13, "{diff}");
        // MIC(0): L L^T has the row sums of A, i.e. L L^T 1 = A 1
        let mic = Ic0::modified(&a, 1.0).unwrap();
        let ones = vec![1.0; a.n()];
        let a1 = a.mul(&ones);
        let mut z = vec![0.0; a.n()];
        mic.apply(&a1, &mut z);
        assert!(z.iter().all(|v| (v - 1.0).abs() < 1e-10), "{:?}", &z[..4]);
    }

    #[test]
    fn indefinite_matrix_breaks_down() {
        let a = Csr::from_rows(vec![vec![(0, 1.0), (1, 2.0)], vec![(0, 2.0), (1, 1.0)]]);
        assert!(matches!(Ic0::new(&a), Err(Error::Breakdown { row: 1, .. })));
    }
}
