//! A hierarchy carried over to renumbered unknowns (the particles re-sorted in memory): the same
//! preconditioner, no new set-up.

use super::transfer::Transfer;
use super::{Amg, Level};
use crate::linalg::csr::Csr;
use std::sync::Mutex;

impl Amg {
    /// This hierarchy for `Q A Q^T`, the matrix of the unknowns renumbered so that new unknown
    /// `k` is old unknown `order[k]` (`order` a permutation): the finest level's smoother
    /// diagonal and prolongator rows taken in the new order, the restriction its transpose, the
    /// coarse levels as they are. Its V-cycle on `Q A Q^T` is `Q` times the old one on `A`
    /// (to rounding: the restriction sums its rows in the new order). `None` when the finest
    /// level is the coarsest (its dense factor would need factoring again).
    pub fn renumbered(&self, order: &[u32]) -> Option<Amg> {
        let (first, rest) = self.levels.split_first()?;
        let take = |v: &[f64]| order.iter().map(|&k| v[k as usize]).collect::<Vec<f64>>();
        let mut smoother = first.smoother.clone();
        smoother.inv_diag = take(&first.smoother.inv_diag);
        let transfer = match &first.transfer {
            Transfer::Stored { p, .. } => {
                let p = rows_in_order(p, order);
                Transfer::Stored {
                    r: p.transpose(),
                    p,
                }
            }
            Transfer::Aggregates(g) => Transfer::Aggregates(g.renumbered(order)),
        };
        let finest = Level {
            smoother,
            transfer,
            coarse: first.coarse.clone(),
        };
        let levels = std::iter::once(finest)
            .chain(rest.iter().cloned())
            .collect();
        Some(Amg {
            levels,
            coarsest: self.coarsest.clone(),
            sizes: self.sizes.clone(),
            cycle: self.cycle,
            work: Mutex::new(Vec::new()),
        })
    }
}

/// The rows of `m` in the order `order` (row `k` of the result is row `order[k]` of `m`).
fn rows_in_order(m: &Csr, order: &[u32]) -> Csr {
    let mut out = Csr {
        offsets: Vec::with_capacity(order.len() + 1),
        cols: Vec::with_capacity(m.cols.len()),
        vals: Vec::with_capacity(m.vals.len()),
    };
    out.offsets.push(0);
    for &k in order {
        let (c, v) = m.row(k as usize);
        out.cols.extend_from_slice(c);
        out.vals.extend_from_slice(v);
        out.offsets.push(out.cols.len());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{AmgParams, Transfers};
    use super::*;

    /// The 5-point Laplacian of an `m x m` grid with Dirichlet boundaries, rows and columns
    /// in the order `order` (`order[k]` the grid point of unknown `k`).
    fn laplacian_in_order(m: usize, order: &[u32]) -> Csr {
        let mut new_of = vec![0u32; order.len()];
        order
            .iter()
            .enumerate()
            .for_each(|(k, &g)| new_of[g as usize] = k as u32);
        let rows = (order.iter())
            .map(|&g| {
                let (i, j) = (g as usize % m, g as usize / m);
                let mut row = vec![(new_of[g as usize], 4.0)];
                let mut link = |ii: usize, jj: usize| {
                    row.push((new_of[ii + m * jj], -1.0));
                };
                (i > 0).then(|| link(i - 1, j));
                (i + 1 < m).then(|| link(i + 1, j));
                (j > 0).then(|| link(i, j - 1));
                (j + 1 < m).then(|| link(i, j + 1));
                row
            })
            .collect();
        Csr::from_rows(rows)
    }

    /// A hierarchy renumbered with the unknowns (a scrambled order of a 40 x 40 grid) applies
    /// the renumbered V-cycle: `B'(Q r) = Q B(r)` to rounding, where a hierarchy left in the
    /// old order (its smoother diagonal and transfers unpermuted) does not.
    #[test]
    fn a_renumbered_hierarchy_is_the_renumbered_v_cycle() {
        for transfers in [Transfers::Stored, Transfers::Formed] {
            renumbered_cycle(transfers);
        }
    }

    fn renumbered_cycle(transfers: Transfers) {
        let m = 40;
        let n = m * m;
        let identity: Vec<u32> = (0..n as u32).collect();
        let order: Vec<u32> = (0..n as u32).map(|k| (k * 647 + 13) % n as u32).collect();
        let a = laplacian_in_order(m, &identity);
        let a_new = laplacian_in_order(m, &order);
        let params = AmgParams {
            transfers,
            ..AmgParams::default()
        };
        let amg = Amg::new(&a, params).unwrap();
        assert!(amg.levels() >= 2, "{:?}", amg.sizes());
        let r: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin() + 0.2).collect();
        let r_new: Vec<f64> = order.iter().map(|&k| r[k as usize]).collect();
        let mut z = vec![0.0; n];
        amg.apply(&a, &r, &mut z);
        let mut z_new = vec![0.0; n];
        amg.renumbered(&order)
            .unwrap()
            .apply(&a_new, &r_new, &mut z_new);
        let scale = z.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let worst = (0..n).fold(0.0f64, |w, k| {
            w.max((z_new[k] - z[order[k] as usize]).abs())
        });
        assert!(worst <= 1e-13 * scale, "{worst} of {scale}");
        // unpermuted, the old hierarchy on the new matrix is another operator
        amg.apply(&a_new, &r_new, &mut z_new);
        let off = (0..n).fold(0.0f64, |w, k| {
            w.max((z_new[k] - z[order[k] as usize]).abs())
        });
        assert!(off > 1e-3 * scale, "{off} of {scale}");
    }
}
