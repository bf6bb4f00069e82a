//! Sparse direct Cholesky `P A P^T = L L^T` for the constant symmetric positive definite
//! matrices of fixed particles (`solver.preconditioner = "direct"`): a nested-dissection
//! ordering (`linalg::ordering`), the elimination tree, column counts from the row subtrees,
//! and the up-looking numeric factorisation (Davis, *Direct Methods for Sparse Linear
//! Systems*, SIAM 2006, §4.1-4.3). Used as the preconditioner of PCG it is exact: one iteration.

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;
use crate::linalg::ordering::nested_dissection;

const NONE: usize = usize::MAX;

/// The factor `L` (columns, diagonal first) of a permuted symmetric matrix.
#[derive(Debug, Clone)]
pub struct SparseCholesky {
    /// New index -> old index.
    perm: Vec<usize>,
    /// Column starts of `L`.
    starts: Vec<usize>,
    /// Row of each entry (the diagonal first in its column).
    rows: Vec<u32>,
    /// Value of each entry.
    vals: Vec<f64>,
    /// `L` by rows, strictly lower part (`offsets`, columns, values): the forward solve as
    /// gathers, which run faster than the column form's scatters.
    by_rows: (Vec<usize>, Vec<u32>, Vec<f64>),
}

impl SparseCholesky {
    /// Factors the symmetric matrix `a` (both triangles stored); fails with
    /// [`Error::Breakdown`] (row in `a`'s numbering) where a pivot is not positive.
    pub fn new(a: &Csr) -> Result<Self> {
        let perm = nested_dissection(a);
        let n = a.n();
        let mut inverse = vec![0usize; n];
        for (new, &old) in perm.iter().enumerate() {
            inverse[old] = new;
        }
        // row k of the permuted lower triangle: (column, value) with column < k, and the diagonal
        let lower = |k: usize| {
            let (cols, vals) = a.row(perm[k]);
            cols.iter()
                .zip(vals)
                .map(|(&c, &v)| (inverse[c as usize], v))
                .filter(move |&(c, _)| c <= k)
        };
        let parent = elimination_tree(n, |k| lower(k).map(|e| e.0));
        let starts = column_starts(n, &parent, |k| lower(k).map(|e| e.0));
        let nnz = starts[n];
        let mut f = Self {
            perm: perm.clone(),
            starts,
            rows: vec![0; nnz],
            vals: vec![0.0; nnz],
            by_rows: Default::default(),
        };
        f.factor(&parent, lower)?;
        f.by_rows = f.transpose();
        Ok(f)
    }

    /// The strictly lower part of `L` by rows (a counting sort of the column form).
    fn transpose(&self) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
        let n = self.perm.len();
        let mut offsets = vec![0usize; n + 1];
        for j in 0..n {
            for &i in self.column(j).1 {
                offsets[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut next = offsets[..n].to_vec();
        let (mut cols, mut vals) = (vec![0u32; offsets[n]], vec![0.0; offsets[n]]);
        for j in 0..n {
            let (_, rows, values) = self.column(j);
            for (&i, &l) in rows.iter().zip(values) {
                let slot = &mut next[i as usize];
                cols[*slot] = j as u32;
                vals[*slot] = l;
                *slot += 1;
            }
        }
        (offsets, cols, vals)
    }

    /// Entries of `L`.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// The up-looking factorisation: row `k` of `L` from a sparse triangular solve with the
    /// rows above, over the pattern the elimination tree gives.
    fn factor<I: Iterator<Item = (usize, f64)>>(
        &mut self,
        parent: &[usize],
        lower: impl Fn(usize) -> I,
    ) -> Result<()> {
        let n = parent.len();
        let mut next = self.starts[..n].to_vec();
        let mut x = vec![0.0; n];
        let mut mark = vec![NONE; n];
        let mut stack = Vec::with_capacity(n);
        let mut path = Vec::with_capacity(n);
        for k in 0..n {
            let mut diagonal = 0.0;
            stack.clear();
            mark[k] = k;
            for (c, v) in lower(k) {
                if c == k {
                    diagonal += v;
                    continue;
                }
                x[c] += v;
                row_reach(c, k, parent, &mut mark, &mut path, &mut stack);
            }
            // the pattern in topological order: the reach was pushed path by path
            while let Some(i) = stack.pop() {
                let (s, e) = (self.starts[i], next[i]);
                let l_ki = x[i] / self.vals[s];
                x[i] = 0.0;
                for p in s + 1..e {
                    x[self.rows[p] as usize] -= self.vals[p] * l_ki;
                }
                diagonal -= l_ki * l_ki;
                self.rows[e] = k as u32;
                self.vals[e] = l_ki;
                next[i] += 1;
            }
            if diagonal.is_nan() || diagonal <= 0.0 {
                return Err(Error::Breakdown {
                    row: self.perm[k],
                    pivot: diagonal,
                });
            }
            let d = next[k];
            self.rows[d] = k as u32;
            self.vals[d] = diagonal.sqrt();
            next[k] += 1;
        }
        Ok(())
    }

    /// `z = A^{-1} r`.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        let n = self.perm.len();
        let mut y: Vec<f64> = self.perm.iter().map(|&o| r[o]).collect();
        let (offsets, cols, lower) = &self.by_rows;
        for i in 0..n {
            let (s, e) = (offsets[i], offsets[i + 1]);
            let dot: f64 = cols[s..e]
                .iter()
                .zip(&lower[s..e])
                .map(|(&j, &l)| l * y[j as usize])
                .sum();
            y[i] = (y[i] - dot) / self.vals[self.starts[i]];
        }
        for j in (0..n).rev() {
            let (diagonal, rows, vals) = self.column(j);
            let dot: f64 = rows
                .iter()
                .zip(vals)
                .map(|(&i, &l)| l * y[i as usize])
                .sum();
            y[j] = (y[j] - dot) / diagonal;
        }
        for (&old, v) in self.perm.iter().zip(y) {
            z[old] = v;
        }
    }

    /// Column `j` of `L`: its diagonal, and the rows and values below it.
    fn column(&self, j: usize) -> (f64, &[u32], &[f64]) {
        let (s, e) = (self.starts[j], self.starts[j + 1]);
        (self.vals[s], &self.rows[s + 1..e], &self.vals[s + 1..e])
    }
}

/// The elimination tree: `parent[j]` is the first row below `j` of column `j` of `L`
/// (`NONE` for a root), with path compression through `ancestor` (Davis, §4.1).
fn elimination_tree<I: Iterator<Item = usize>>(n: usize, lower: impl Fn(usize) -> I) -> Vec<usize> {
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for mut i in lower(k) {
            while i != NONE && i < k {
                let up = ancestor[i];
                ancestor[i] = k;
                if up == NONE {
                    parent[i] = k;
                }
                i = up;
            }
        }
    }
    parent
}

/// Pushes onto `stack` the nodes of the row subtree of `k` reached from `i` that are not
/// marked yet (the nonzeros of row `k` of `L`), deepest last: popping gives a topological order.
fn row_reach(
    mut i: usize,
    k: usize,
    parent: &[usize],
    mark: &mut [usize],
    path: &mut Vec<usize>,
    stack: &mut Vec<usize>,
) {
    path.clear();
    while mark[i] != k {
        path.push(i);
        mark[i] = k;
        i = parent[i];
    }
    // the path runs from i up the tree; its top must be eliminated after its bottom
    stack.extend(path.drain(..).rev());
}

/// Column starts of `L` from its column counts: every row subtree adds one entry to each of
/// its columns, the diagonal one more.
fn column_starts<I: Iterator<Item = usize>>(
    n: usize,
    parent: &[usize],
    lower: impl Fn(usize) -> I,
) -> Vec<usize> {
    let mut count = vec![1usize; n];
    let mut mark = vec![NONE; n];
    for k in 0..n {
        mark[k] = k;
        for mut i in lower(k) {
            while mark[i] != k {
                mark[i] = k;
                count[i] += 1;
                i = parent[i];
            }
        }
    }
    let mut starts = Vec::with_capacity(n + 1);
    starts.push(0);
    for c in count {
        starts.push(starts.last().unwrap() + c);
    }
    starts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::ordering::tests::grid;

    fn solves(a: &Csr) {
        let f = SparseCholesky::new(a).expect("positive definite");
        let x_true: Vec<f64> = (0..a.n()).map(|i| (0.37 * i as f64).sin() + 0.1).collect();
        let b = a.mul(&x_true);
        let mut x = vec![0.0; a.n()];
        f.apply(&b, &mut x);
        let err = x
            .iter()
            .zip(&x_true)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(err < 1e-10, "max error {err}");
    }

    /// `rhs = A x_true` solved to round-off on grids (the ordering splits them many times).
    #[test]
    fn solves_the_grid_laplacian() {
        for m in [1, 2, 9, 30, 61] {
            solves(&grid(m));
        }
    }

    /// Nested dissection keeps the fill near `N log N`: from a 50 x 50 to a 100 x 100 grid it
    /// grows by `4 log(10^4) / log(2500) = 4.7`, where a banded (natural-order) factor grows by
    /// `(N m)` ratio 7.9; and it stays below a third of the band.
    #[test]
    fn the_fill_grows_as_n_log_n() {
        let fill = |m: usize| SparseCholesky::new(&grid(m)).expect("factor").nnz() as f64;
        let (coarse, fine) = (fill(50), fill(100));
        assert!(fine / coarse < 6.0, "fill {coarse} -> {fine}");
        assert!(fine < (100 * 100 * 101) as f64 / 3.0, "fill {fine}");
    }

    /// A matrix that is not positive definite is refused, naming the row.
    #[test]
    fn an_indefinite_matrix_breaks_down() {
        let mut a = grid(3);
        a.add_to_diagonal(4, -10.0);
        assert!(matches!(
            SparseCholesky::new(&a),
            Err(Error::Breakdown { .. })
        ));
    }
}
