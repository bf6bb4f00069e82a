//! How a level of the hierarchy passes residuals down and corrections up: the smoothed
//! prolongator `P = (I - S A) T` (`T` the tentative prolongator of the aggregates, `S = (omega /
//! rho) D^-1`, [`super::aggregation::smoothed`]) and the restriction `R = P^T`.
//!
//! For a non-symmetric matrix both are stored. For a symmetric one neither is: `P x = T x - S A
//! (T x)` and `R r = T^T (r - A S r)` are formed in the cycle from the aggregates and the level's
//! matrix, one more sparse product each way for the 200-odd bytes per unknown that `P` and `R`
//! hold at the finest level (issue 24 item 3). A hierarchy kept across steps then prolongs with
//! the current matrix, as its smoother already smooths with it.

use crate::linalg::csr::{Csr, ROWS_PER_TASK};
use rayon::prelude::*;

/// The transfers of one level.
#[derive(Debug, Clone)]
pub(super) enum Transfer {
    /// `P` and `R = P^T`, stored.
    Stored {
        /// Prolongator (this level's unknowns x the next level's).
        p: Csr,
        /// Restriction `R = P^T`.
        r: Csr,
    },
    /// Formed from the aggregates and the matrix (symmetric matrices).
    Aggregates(Aggregates),
}

/// The aggregates of a level: what `T` is, and the scale of `S`.
#[derive(Debug, Clone)]
pub(super) struct Aggregates {
    /// The aggregate of each unknown.
    of: Vec<u32>,
    /// The unknowns of each aggregate, as CSR offsets into `members`.
    starts: Vec<usize>,
    members: Vec<u32>,
    /// `1 / sqrt(|aggregate|)`, each aggregate's entry of `T`.
    weight: Vec<f64>,
    /// `omega / rho`: `S = scale D^-1`.
    scale: f64,
}

/// Work vectors of the aggregates' transfers (this level's size).
#[derive(Debug, Clone, Default)]
pub(super) struct TransferWork {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl TransferWork {
    pub(super) fn new(n: usize, implicit: bool) -> Self {
        let n = if implicit { n } else { 0 };
        Self {
            a: vec![0.0; n],
            b: vec![0.0; n],
        }
    }
}

impl Aggregates {
    /// The aggregates `of` (`count` of them) of a level whose prolongator is smoothed with
    /// `omega / rho`.
    pub(super) fn new(of: Vec<u32>, count: usize, scale: f64) -> Self {
        let mut starts = vec![0usize; count + 1];
        of.iter().for_each(|&g| starts[g as usize + 1] += 1);
        for g in 0..count {
            starts[g + 1] += starts[g];
        }
        let mut next = starts.clone();
        let mut members = vec![0u32; of.len()];
        for (i, &g) in of.iter().enumerate() {
            members[next[g as usize]] = i as u32;
            next[g as usize] += 1;
        }
        let weight = (0..count)
            .map(|g| 1.0 / ((starts[g + 1] - starts[g]) as f64).sqrt())
            .collect();
        Self {
            of,
            starts,
            members,
            weight,
            scale,
        }
    }

    /// The same aggregates for the unknowns renumbered so that new unknown `k` is old unknown
    /// `order[k]`.
    pub(super) fn renumbered(&self, order: &[u32]) -> Self {
        let of = order.iter().map(|&k| self.of[k as usize]).collect();
        Self::new(of, self.weight.len(), self.scale)
    }

    /// `out = T x`.
    fn tentative(&self, x: &[f64], out: &mut [f64]) {
        out.par_iter_mut()
            .with_min_len(ROWS_PER_TASK)
            .zip(&self.of)
            .for_each(|(o, &g)| *o = self.weight[g as usize] * x[g as usize]);
    }

    /// `out = T^T y`: each aggregate's sum over its members, in their order.
    fn tentative_transposed(&self, y: &[f64], out: &mut [f64]) {
        out.par_iter_mut()
            .with_min_len(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(g, o)| {
                let members = &self.members[self.starts[g]..self.starts[g + 1]];
                let sum: f64 = members.iter().map(|&i| y[i as usize]).sum();
                *o = self.weight[g] * sum;
            });
    }
}

impl Transfer {
    /// `coarse = R r` on the level of matrix `a` and inverse diagonal `inv_diag`.
    pub(super) fn restrict(
        &self,
        (a, inv_diag): (&Csr, &[f64]),
        r: &[f64],
        coarse: &mut [f64],
        work: &mut TransferWork,
    ) {
        match self {
            Transfer::Stored { r: restriction, .. } => restriction.mul_into(r, coarse),
            Transfer::Aggregates(g) => {
                // R r = T^T (r - A S r)
                let TransferWork { a: sr, b: asr } = work;
                sr.par_iter_mut()
                    .with_min_len(ROWS_PER_TASK)
                    .zip(r.par_iter().zip(inv_diag))
                    .for_each(|(s, (ri, d))| *s = g.scale * d * ri);
                a.mul_into(sr, asr);
                asr.par_iter_mut()
                    .with_min_len(ROWS_PER_TASK)
                    .zip(r)
                    .for_each(|(v, ri)| *v = ri - *v);
                g.tentative_transposed(asr, coarse);
            }
        }
    }

    /// `out = P coarse` on the level of matrix `a` and inverse diagonal `inv_diag`.
    pub(super) fn prolong(
        &self,
        (a, inv_diag): (&Csr, &[f64]),
        coarse: &[f64],
        out: &mut [f64],
        work: &mut TransferWork,
    ) {
        match self {
            Transfer::Stored { p, .. } => p.mul_into(coarse, out),
            Transfer::Aggregates(g) => {
                // P x = T x - S A (T x)
                let tx = &mut work.a;
                g.tentative(coarse, tx);
                a.mul_into(tx, out);
                out.par_iter_mut()
                    .with_min_len(ROWS_PER_TASK)
                    .zip(tx.par_iter().zip(inv_diag))
                    .for_each(|(o, (t, d))| *o = t - g.scale * d * *o);
            }
        }
    }

    /// Whether the transfers are formed from the aggregates (no stored `P`, `R`).
    pub(super) fn implicit(&self) -> bool {
        matches!(self, Transfer::Aggregates(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::amg::aggregation::{aggregate, smoothed, strength, tentative};
    use crate::linalg::amg::product::transpose;
    use crate::linalg::amg::smoother::spectral_radius;

    /// The 5-point Laplacian of an `m x m` grid with Dirichlet boundaries.
    fn laplacian(m: usize) -> Csr {
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let mut row = vec![(k as u32, 4.0 + 0.01 * (k % 5) as f64)];
                let mut link = |c: usize| row.push((c as u32, -1.0));
                (i > 0).then(|| link(k - 1));
                (i + 1 < m).then(|| link(k + 1));
                (j > 0).then(|| link(k - m));
                (j + 1 < m).then(|| link(k + m));
                row
            })
            .collect();
        Csr::from_rows(rows)
    }

    /// The transfers formed from the aggregates are the stored `P` and `P^T`, to rounding, on
    /// vectors that are not smooth.
    #[test]
    fn the_aggregates_transfers_are_the_stored_ones() {
        let a = laplacian(30);
        let n = a.n();
        let inv: Vec<f64> = (0..n).map(|i| 1.0 / a.get(i, i)).collect();
        let (omega, rho) = (4.0 / 3.0, spectral_radius(&a, &inv));
        let (of, count) = aggregate(&strength(&a, 0.03));
        let p = smoothed(&a, &tentative(&of, count), omega, rho);
        let stored = Transfer::Stored {
            r: transpose(&p, count),
            p,
        };
        let formed = Transfer::Aggregates(Aggregates::new(of, count, omega / rho));
        let fine: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin() + 0.3).collect();
        let coarse: Vec<f64> = (0..count).map(|g| (1.3 * g as f64).cos()).collect();
        let mut work = TransferWork::new(n, true);
        let (mut x, mut y) = (vec![0.0; count], vec![0.0; count]);
        stored.restrict((&a, &inv), &fine, &mut x, &mut work);
        formed.restrict((&a, &inv), &fine, &mut y, &mut work);
        let worst = |u: &[f64], v: &[f64]| {
            let scale = u.iter().fold(0.0f64, |s, w| s.max(w.abs()));
            u.iter()
                .zip(v)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
                / scale
        };
        assert!(worst(&x, &y) < 1e-14, "restriction {}", worst(&x, &y));
        let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
        stored.prolong((&a, &inv), &coarse, &mut u, &mut work);
        formed.prolong((&a, &inv), &coarse, &mut v, &mut work);
        assert!(worst(&u, &v) < 1e-14, "prolongation {}", worst(&u, &v));
        assert!(formed.implicit() && !stored.implicit());
    }

    /// Renumbered aggregates transfer the renumbered vectors: `T` of the new order is `Q T`.
    #[test]
    fn renumbered_aggregates_follow_the_unknowns() {
        let of = vec![0, 0, 1, 1, 1, 2];
        let g = Aggregates::new(of, 3, 0.5);
        let order = [5u32, 3, 0, 4, 1, 2];
        let h = g.renumbered(&order);
        let coarse = [1.0, 2.0, 3.0];
        let (mut old, mut new) = (vec![0.0; 6], vec![0.0; 6]);
        g.tentative(&coarse, &mut old);
        h.tentative(&coarse, &mut new);
        for (k, &o) in order.iter().enumerate() {
            assert_eq!(new[k], old[o as usize]);
        }
        let (mut back_old, mut back_new) = (vec![0.0; 3], vec![0.0; 3]);
        g.tentative_transposed(&old, &mut back_old);
        h.tentative_transposed(&new, &mut back_new);
        assert_eq!(back_old, back_new);
    }
}
