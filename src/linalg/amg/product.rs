//! Sparse products of rectangular CSR matrices for the Galerkin coarse operators `P^T A P`.

use crate::linalg::csr::Csr;
use rayon::prelude::*;

/// Rows below this count are formed without spawning parallel work.
const PARALLEL_ROWS: usize = 512;

/// The transpose of the `n x ncols` matrix `a` (sorted columns per row).
pub fn transpose(a: &Csr, ncols: usize) -> Csr {
    let mut counts = vec![0usize; ncols + 1];
    for &c in &a.cols {
        counts[c as usize + 1] += 1;
    }
    for k in 0..ncols {
        counts[k + 1] += counts[k];
    }
    let offsets = counts.clone();
    let mut next = counts;
    let mut cols = vec![0u32; a.nnz()];
    let mut vals = vec![0.0; a.nnz()];
    for i in 0..a.n() {
        let (c, v) = a.row(i);
        for (&j, &x) in c.iter().zip(v) {
            let at = next[j as usize];
            cols[at] = i as u32;
            vals[at] = x;
            next[j as usize] += 1;
        }
    }
    Csr {
        offsets,
        cols,
        vals,
    }
}

/// Rows of a product per parallel task: each task writes its rows' slices of the result.
const ROWS_PER_BLOCK: usize = 1024;

/// Not a column of the row being formed.
const UNSEEN: u32 = u32::MAX;

/// The columns a rayon job is forming a row of `a b` over (one per job, reused for its rows):
/// `slot[j]` is the place of column `j` in the row (`UNSEEN` when absent), `entries` the row's
/// merged entries in the order found.
struct RowAccumulator {
    slot: Vec<u32>,
    entries: Vec<(u32, f64)>,
}

impl RowAccumulator {
    fn new(columns: usize) -> Self {
        Self {
            slot: vec![UNSEEN; columns],
            entries: Vec::new(),
        }
    }

    /// Row `i` of `a b` into `entries`, each column once (contributions summed in the order of
    /// `a`'s row), sorted by column; `slot` is left clear.
    fn form(&mut self, a: &Csr, b: &Csr, i: usize) {
        self.form_with(a.row(i), |k| b.row(k));
    }

    /// As [`RowAccumulator::form`] for the row `(ac, av)` of `a`, row `k` of `b` being
    /// `b_row(k)`.
    fn form_with<'b>(
        &mut self,
        (ac, av): (&[u32], &[f64]),
        b_row: impl Fn(usize) -> (&'b [u32], &'b [f64]),
    ) {
        self.entries.clear();
        for (&k, &x) in ac.iter().zip(av) {
            let (bc, bv) = b_row(k as usize);
            for (&j, &y) in bc.iter().zip(bv) {
                match self.slot[j as usize] {
                    UNSEEN => {
                        self.slot[j as usize] = self.entries.len() as u32;
                        self.entries.push((j, x * y));
                    }
                    at => self.entries[at as usize].1 += x * y,
                }
            }
        }
        for &(j, _) in &self.entries {
            self.slot[j as usize] = UNSEEN;
        }
        self.entries.sort_unstable_by_key(|e| e.0);
    }

    /// The number of columns of row `i` of `a b` (no products, no sort); `slot` is left clear.
    fn count(&mut self, a: &Csr, b: &Csr, i: usize) -> usize {
        self.entries.clear();
        for &k in a.row(i).0 {
            for &j in b.row(k as usize).0 {
                if self.slot[j as usize] == UNSEEN {
                    self.slot[j as usize] = 0;
                    self.entries.push((j, 0.0));
                }
            }
        }
        for &(j, _) in &self.entries {
            self.slot[j as usize] = UNSEEN;
        }
        self.entries.len()
    }
}

/// Columns of `b` (one past the largest stored column).
fn columns(b: &Csr) -> usize {
    b.cols.iter().max().map_or(0, |&c| c as usize + 1)
}

/// Stored entries of each row of `a b` (a first, symbolic pass), as CSR offsets.
fn product_offsets(a: &Csr, b: &Csr, ncols: usize) -> Vec<usize> {
    let counts: Vec<usize> = (0..a.n())
        .into_par_iter()
        .with_min_len(PARALLEL_ROWS)
        .map_init(|| RowAccumulator::new(ncols), |acc, i| acc.count(a, b, i))
        .collect();
    let mut offsets = Vec::with_capacity(counts.len() + 1);
    offsets.push(0);
    for c in counts {
        offsets.push(offsets.last().unwrap() + c);
    }
    offsets
}

/// `a b` for CSR `a` (`n x m`) and `b` (`m x p`), rows in parallel: the row sizes first, then
/// each block of rows written in place (no per-row storage beyond one row per rayon job).
pub fn product(a: &Csr, b: &Csr) -> Csr {
    let ncols = columns(b);
    let offsets = product_offsets(a, b, ncols);
    let nnz = *offsets.last().unwrap();
    let (mut cols, mut vals) = (vec![0u32; nnz], vec![0.0; nnz]);
    let mut blocks = Vec::new();
    let (mut rest_c, mut rest_v) = (cols.as_mut_slice(), vals.as_mut_slice());
    for lo in (0..a.n()).step_by(ROWS_PER_BLOCK) {
        let hi = (lo + ROWS_PER_BLOCK).min(a.n());
        let len = offsets[hi] - offsets[lo];
        let (c, rc) = std::mem::take(&mut rest_c).split_at_mut(len);
        let (v, rv) = std::mem::take(&mut rest_v).split_at_mut(len);
        (rest_c, rest_v) = (rc, rv);
        blocks.push((lo..hi, c, v));
    }
    blocks.into_par_iter().for_each_init(
        || RowAccumulator::new(ncols),
        |acc, (rows, c, v)| {
            let base = offsets[rows.start];
            for i in rows {
                acc.form(a, b, i);
                let at = offsets[i] - base;
                for (k, &(j, x)) in acc.entries.iter().enumerate() {
                    c[at + k] = j;
                    v[at + k] = x;
                }
            }
        },
    );
    Csr {
        offsets,
        cols,
        vals,
    }
}

/// The Galerkin operator `r a p` with `r = p^T` given: `product(r, &product(a, p))`, bit for
/// bit, without `a p` ever whole (it was the largest array of a hierarchy's set-up, at the
/// step's peak of memory: a tenth of `a`'s size per unknown more than `a` itself). Each block of
/// `r`'s rows forms the rows of `a p` it reads, then its rows of the product; a row of `a p`
/// read by two blocks is formed twice (their aggregates' neighbours).
pub fn galerkin(r: &Csr, a: &Csr, p: &Csr) -> Csr {
    let ncols = columns(p);
    let blocks: Vec<usize> = (0..r.n()).step_by(ROWS_PER_BLOCK).collect();
    let parts: Vec<(Vec<usize>, Vec<u32>, Vec<f64>)> = blocks
        .into_par_iter()
        .map_init(
            || RowAccumulator::new(ncols),
            |acc, lo| galerkin_block(r, a, p, lo..(lo + ROWS_PER_BLOCK).min(r.n()), acc),
        )
        .collect();
    let nnz = parts.iter().map(|part| part.1.len()).sum();
    let mut out = Csr {
        offsets: Vec::with_capacity(r.n() + 1),
        cols: Vec::with_capacity(nnz),
        vals: Vec::with_capacity(nnz),
    };
    out.offsets.push(0);
    for (lens, cols, vals) in parts {
        for l in lens {
            out.offsets.push(out.offsets.last().unwrap() + l);
        }
        out.cols.extend_from_slice(&cols);
        out.vals.extend_from_slice(&vals);
    }
    out
}

/// Rows `rows` of `r a p`: the rows of `a p` that `r`'s rows read (sorted), then each row.
fn galerkin_block(
    r: &Csr,
    a: &Csr,
    p: &Csr,
    rows: std::ops::Range<usize>,
    acc: &mut RowAccumulator,
) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
    let mut read: Vec<u32> = r.cols[r.offsets[rows.start]..r.offsets[rows.end]].to_vec();
    read.sort_unstable();
    read.dedup();
    let mut ap = Csr {
        offsets: Vec::with_capacity(read.len() + 1),
        ..Default::default()
    };
    ap.offsets.push(0);
    for &k in &read {
        acc.form(a, p, k as usize);
        ap.cols.extend(acc.entries.iter().map(|e| e.0));
        ap.vals.extend(acc.entries.iter().map(|e| e.1));
        ap.offsets.push(ap.cols.len());
    }
    let local = |k: usize| ap.row(read.binary_search(&(k as u32)).expect("a row r reads"));
    let (mut lens, mut cols, mut vals) = (Vec::with_capacity(rows.len()), Vec::new(), Vec::new());
    for c in rows {
        acc.form_with(r.row(c), local);
        lens.push(acc.entries.len());
        cols.extend(acc.entries.iter().map(|e| e.0));
        vals.extend(acc.entries.iter().map(|e| e.1));
    }
    (lens, cols, vals)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(a: &Csr, ncols: usize) -> Vec<Vec<f64>> {
        (0..a.n())
            .map(|i| {
                let mut row = vec![0.0; ncols];
                let (c, v) = a.row(i);
                c.iter().zip(v).for_each(|(&j, &x)| row[j as usize] += x);
                row
            })
            .collect()
    }

    /// Products and transposes of small rectangular matrices against dense arithmetic.
    #[test]
    fn product_and_transpose_match_dense_arithmetic() {
        // a: 3 x 2, b: 2 x 3
        let a = Csr::from_rows(vec![
            vec![(0, 1.0)],
            vec![(0, 2.0), (1, -1.0)],
            vec![(1, 3.0)],
        ]);
        let b = Csr::from_rows(vec![vec![(0, 1.0), (2, 4.0)], vec![(1, 5.0), (2, -2.0)]]);
        let ab = dense(&product(&a, &b), 3);
        let (da, db) = (dense(&a, 2), dense(&b, 3));
        for i in 0..3 {
            for j in 0..3 {
                let want: f64 = (0..2).map(|k| da[i][k] * db[k][j]).sum();
                assert_eq!(ab[i][j], want, "({i}, {j})");
            }
        }
        let at = dense(&transpose(&a, 2), 3);
        for i in 0..3 {
            for j in 0..2 {
                assert_eq!(at[j][i], da[i][j]);
            }
        }
    }

    /// The blockwise Galerkin product is `r (a p)` formed whole, bit for bit, over several
    /// blocks of coarse rows (a 150 x 150 grid's 9-point matrix and its smoothed prolongator).
    #[test]
    fn the_blockwise_galerkin_product_is_the_whole_one() {
        use crate::linalg::amg::aggregation::{aggregate, smoothed, strength, tentative};
        let m = 150;
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = ((k % m) as i64, (k / m) as i64);
                let mut row = Vec::new();
                for (di, dj) in (-1..=1).flat_map(|a| (-1..=1).map(move |b| (a, b))) {
                    let (ii, jj) = (i + di, j + dj);
                    if (0..m as i64).contains(&ii) && (0..m as i64).contains(&jj) {
                        let v = if (di, dj) == (0, 0) {
                            8.5
                        } else {
                            -1.0 - 0.01 * (k % 3) as f64
                        };
                        row.push(((ii + m as i64 * jj) as u32, v));
                    }
                }
                row
            })
            .collect();
        let a = Csr::from_rows(rows);
        let (agg, count) = aggregate(&strength(&a, 0.03));
        let p = smoothed(&a, &tentative(&agg, count), 4.0 / 3.0, 2.0);
        let r = transpose(&p, count);
        assert!(r.n() > 2 * ROWS_PER_BLOCK, "{} coarse rows", r.n());
        let whole = product(&r, &product(&a, &p));
        let blocks = galerkin(&r, &a, &p);
        assert_eq!(
            (&blocks.offsets, &blocks.cols),
            (&whole.offsets, &whole.cols)
        );
        assert!(blocks
            .vals
            .iter()
            .zip(&whole.vals)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
