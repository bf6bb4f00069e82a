//! Compressed sparse row matrices.

use rayon::prelude::*;

/// Rows (or particles) per parallel task at least: below this a loop runs on one thread. A
/// task of fewer rows costs more in synchronisation than it saves (the seed's Poiseuille case,
/// 800 particles, spent more wall time on two threads than on one).
pub const ROWS_PER_TASK: usize = 1024;

/// A square sparse matrix in CSR form with sorted, unique column indices per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Csr {
    /// Row start offsets, `n + 1` entries.
    pub offsets: Vec<usize>,
    /// Column of each stored entry.
    pub cols: Vec<u32>,
    /// Value of each stored entry.
    pub vals: Vec<f64>,
}

impl Csr {
    /// Builds a matrix from rows of `(column, value)` entries, which may repeat columns in any
    /// order: repeats are summed.
    pub fn from_rows(rows: Vec<Vec<(u32, f64)>>) -> Self {
        let mut m = Csr {
            offsets: Vec::with_capacity(rows.len() + 1),
            ..Default::default()
        };
        m.offsets.push(0);
        for mut row in rows {
            row.sort_unstable_by_key(|e| e.0);
            for (c, v) in row {
                if m.cols.len() > *m.offsets.last().unwrap() && *m.cols.last().unwrap() == c {
                    *m.vals.last_mut().unwrap() += v;
                } else {
                    m.cols.push(c);
                    m.vals.push(v);
                }
            }
            m.offsets.push(m.cols.len());
        }
        m
    }

    /// Number of rows.
    pub fn n(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// Columns and values of row `i`.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let r = self.offsets[i]..self.offsets[i + 1];
        (&self.cols[r.clone()], &self.vals[r])
    }

    /// Entry `(i, j)`, zero when not stored.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (c, v) = self.row(i);
        c.binary_search(&(j as u32)).map_or(0.0, |k| v[k])
    }

    /// Adds `value` to the diagonal entry of row `i` (inserting it if absent).
    pub fn add_to_diagonal(&mut self, i: usize, value: f64) {
        let (c, _) = self.row(i);
        match c.binary_search(&(i as u32)) {
            Ok(k) => self.vals[self.offsets[i] + k] += value,
            Err(k) => {
                let at = self.offsets[i] + k;
                self.cols.insert(at, i as u32);
                self.vals.insert(at, value);
                self.offsets[i + 1..].iter_mut().for_each(|o| *o += 1);
            }
        }
    }

    /// `y = A x`, in parallel over rows.
    pub fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut()
            .enumerate()
            .with_min_len(ROWS_PER_TASK)
            .for_each(|(i, yi)| {
                let (c, v) = self.row(i);
                *yi = c.iter().zip(v).map(|(&j, &a)| a * x[j as usize]).sum();
            });
    }

    /// `A x` as a new vector.
    pub fn mul(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n()];
        self.mul_into(x, &mut y);
        y
    }

    /// Imposes `x_i = value_i` for every `fixed[i] = Some(value_i)` (Dirichlet rows) keeping a
    /// symmetric matrix symmetric: a fixed row becomes `a_ii x_i = a_ii value_i` (its diagonal
    /// kept, for the scaling of the preconditioner), and every other row moves its known
    /// `a_ij value_j` to the right side and drops the entry. Returns the number of fixed rows.
    pub fn impose_dirichlet(&mut self, fixed: &[Option<f64>], rhs: &mut [f64]) -> usize {
        let n = self.n();
        let mut count = 0;
        for i in 0..n {
            let (start, end) = (self.offsets[i], self.offsets[i + 1]);
            if let Some(value) = fixed[i] {
                let mut diag = 1.0;
                for k in start..end {
                    if self.cols[k] as usize == i {
                        diag = if self.vals[k] != 0.0 {
                            self.vals[k]
                        } else {
                            1.0
                        };
                    }
                    self.vals[k] = 0.0;
                }
                self.add_to_diagonal(i, diag);
                rhs[i] = diag * value;
                count += 1;
                continue;
            }
            for k in start..end {
                if let Some(value) = fixed[self.cols[k] as usize] {
                    rhs[i] -= self.vals[k] * value;
                    self.vals[k] = 0.0;
                }
            }
        }
        count
    }

    /// `A^T 1`: the sum of each column.
    pub fn column_sums(&self) -> Vec<f64> {
        let mut sums = vec![0.0; self.n()];
        for (&j, &a) in self.cols.iter().zip(&self.vals) {
            sums[j as usize] += a;
        }
        sums
    }

    /// `max |A_ij|` over the stored entries (0 for a zero matrix).
    pub fn max_abs(&self) -> f64 {
        self.vals.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// `max |A_ij - A_ji| / max |A_ij|` (0 for a zero matrix).
    pub fn relative_asymmetry(&self) -> f64 {
        let scale = self.max_abs();
        if scale > 0.0 {
            self.asymmetry() / scale
        } else {
            0.0
        }
    }

    /// [`Csr::relative_asymmetry`] with the entries `(j, i)` of each `(i, j)` given
    /// ([`Csr::transposed_entries`] of this matrix's structure: shared by the matrices of one
    /// pattern).
    pub fn relative_asymmetry_on(&self, transposed: &[u32]) -> f64 {
        let scale = self.max_abs();
        if scale > 0.0 {
            self.asymmetry_on(transposed) / scale
        } else {
            0.0
        }
    }

    /// Largest `|A_ij - A_ji|` over the stored entries.
    pub fn asymmetry(&self) -> f64 {
        self.symmetric_asymmetry()
            .unwrap_or_else(|| self.asymmetry_on(&self.transposed_entries_merged()))
    }

    /// [`Csr::asymmetry`] of a structurally symmetric matrix with sorted rows, in the one pass
    /// of [`Csr::for_each_mirror_pair`] and nothing stored but its cursors; `None` when the
    /// structure is not symmetric.
    fn symmetric_asymmetry(&self) -> Option<f64> {
        let (mut largest, mut matched) = (0.0f64, 0usize);
        self.for_each_mirror_pair(|k, q| {
            largest = largest.max((self.vals[k] - self.vals[q]).abs());
            matched += if q == k { 1 } else { 2 };
        })?;
        (matched == self.nnz()).then_some(largest)
    }

    /// Visits each stored entry `k = (i, j)` with `i <= j` and its mirror `q = (j, i)`, rows
    /// taken in order, each row's entries `(j, i)` with `i <= j` met in the order of `i` (one
    /// cursor per row); `None` as soon as a mirror is missing (the structure is not
    /// symmetric). Entries below the diagonal are visited as the mirrors of those above.
    fn for_each_mirror_pair(&self, mut visit: impl FnMut(usize, usize)) -> Option<()> {
        let mut cursor: Vec<usize> = self.offsets[..self.n()].to_vec();
        for i in 0..self.n() {
            for k in self.offsets[i]..self.offsets[i + 1] {
                let j = self.cols[k] as usize;
                if j < i {
                    continue;
                }
                let q = cursor.get(j).copied()?;
                if q >= self.offsets[j + 1] || self.cols[q] as usize != i {
                    return None;
                }
                cursor[j] += 1;
                visit(k, q);
            }
        }
        Some(())
    }

    fn asymmetry_on(&self, transposed: &[u32]) -> f64 {
        let a_ji = |k: u32| self.vals.get(k as usize).copied().unwrap_or(0.0);
        (self.vals.iter().zip(transposed))
            .map(|(&a, &k)| (a - a_ji(k)).abs())
            .fold(0.0, f64::max)
    }

    /// For each stored entry `(i, j)`, the index of the stored entry `(j, i)` (`u32::MAX`
    /// when there is none): row `j` merged with column `j` (the transpose's row), one pass.
    pub fn transposed_entries(&self) -> Vec<u32> {
        self.symmetric_transposed_entries()
            .unwrap_or_else(|| self.transposed_entries_merged())
    }

    /// [`Csr::transposed_entries`] of a structurally symmetric matrix with sorted rows, without
    /// forming the transpose ([`Csr::for_each_mirror_pair`]); `None` when the structure is not
    /// symmetric.
    fn symmetric_transposed_entries(&self) -> Option<Vec<u32>> {
        let mut out = vec![u32::MAX; self.nnz()];
        self.for_each_mirror_pair(|k, q| {
            out[k] = q as u32;
            out[q] = k as u32;
        })?;
        // every entry matched: each row's cursor reached its diagonal's end
        out.iter().all(|&k| k != u32::MAX).then_some(out)
    }

    /// [`Csr::transposed_entries`] by merging each row with the transpose's.
    fn transposed_entries_merged(&self) -> Vec<u32> {
        let t = self.transpose_with_origin();
        let mut out = vec![u32::MAX; self.nnz()];
        for j in 0..self.n() {
            let (c, _) = self.row(j);
            let (start, tr) = (self.offsets[j], t.0.offsets[j]..t.0.offsets[j + 1]);
            let (tc, origin) = (&t.0.cols[tr.clone()], &t.1[tr]);
            let mut q = 0;
            for (p, &i) in c.iter().enumerate() {
                while q < tc.len() && tc[q] < i {
                    q += 1;
                }
                if q < tc.len() && tc[q] == i {
                    // entry (i, j) of A is origin[q]; (j, i) is start + p
                    out[origin[q] as usize] = (start + p) as u32;
                }
            }
        }
        out
    }

    /// `A^T` (a counting sort by column: each row of the result comes out sorted).
    pub fn transpose(&self) -> Csr {
        self.transpose_with_origin().0
    }

    /// `A^T` and the index in `A` of each of its entries.
    fn transpose_with_origin(&self) -> (Csr, Vec<u32>) {
        let n = self.n();
        let mut offsets = vec![0usize; n + 1];
        for &j in &self.cols {
            offsets[j as usize + 1] += 1;
        }
        for j in 0..n {
            offsets[j + 1] += offsets[j];
        }
        let mut fill = offsets.clone();
        let (mut cols, mut vals) = (vec![0u32; self.nnz()], vec![0.0; self.nnz()]);
        let mut origin = vec![0u32; self.nnz()];
        for i in 0..n {
            let (c, v) = self.row(i);
            for (k, (&j, &x)) in c.iter().zip(v).enumerate() {
                let q = &mut fill[j as usize];
                cols[*q] = i as u32;
                vals[*q] = x;
                origin[*q] = (self.offsets[i] + k) as u32;
                *q += 1;
            }
        }
        let t = Csr {
            offsets,
            cols,
            vals,
        };
        (t, origin)
    }
}

/// The tridiagonal matrix `(-1, diagonal, -1)` of order `n` (test helper: `diagonal = 2` is
/// the 1D Dirichlet Laplacian).
#[cfg(test)]
pub(crate) fn tridiagonal(n: usize, diagonal: f64) -> Csr {
    banded(n, -1.0, diagonal, -1.0)
}

/// `+1` above and `-1` below the diagonal, `diagonal` on it, of order `n` (test helper: for
/// `diagonal = 0` skew-symmetric, so `s . A s = 0` for every `s` and BiCGSTAB's `omega`
/// vanishes; of odd order it is then singular).
#[cfg(test)]
pub(crate) fn skew_tridiagonal(n: usize, diagonal: f64) -> Csr {
    banded(n, -1.0, diagonal, 1.0)
}

/// The tridiagonal matrix `(below, diagonal, above)` of order `n`.
#[cfg(test)]
fn banded(n: usize, below: f64, diagonal: f64, above: f64) -> Csr {
    let rows = (0..n)
        .map(|i| {
            let mut r = vec![(i as u32, diagonal)];
            if i > 0 {
                r.push((i as u32 - 1, below));
            }
            if i + 1 < n {
                r.push((i as u32 + 1, above));
            }
            r
        })
        .collect();
    Csr::from_rows(rows)
}

/// Largest `|a_i - b_i|` (test helper).
#[cfg(test)]
pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The asymmetry read from the transpose is the one of a search per entry, entries stored
    /// on one side only included; the transpose is the matrix read by columns.
    #[test]
    fn asymmetry_from_the_transpose_is_that_of_a_search() {
        let rows = (0..40u32)
            .map(|i| {
                let mut r = vec![(i, 4.0 + f64::from(i % 3))];
                for k in [1u32, 3, 7] {
                    let j = (i * 5 + k * 11) % 40;
                    r.push((j, f64::from(i + k) * 0.1 - 2.0));
                }
                r
            })
            .collect();
        let a = Csr::from_rows(rows);
        let searched = (0..a.n())
            .flat_map(|i| {
                let (c, v) = a.row(i);
                let a = &a;
                c.iter()
                    .zip(v)
                    .map(move |(&j, &x)| (x - a.get(j as usize, i)).abs())
            })
            .fold(0.0, f64::max);
        assert!(searched > 0.0);
        assert_eq!(a.asymmetry(), searched);
        let t = a.transpose();
        for i in 0..a.n() {
            for j in 0..a.n() {
                assert_eq!(t.get(j, i), a.get(i, j));
            }
        }
    }

    /// The mirror entries of a structurally symmetric matrix (one pass with cursors) are
    /// those of the merge with the transpose; a structure that is not symmetric gets the
    /// merge's, with `u32::MAX` for the entries without a mirror.
    #[test]
    fn mirror_entries_with_and_without_a_symmetric_structure() {
        let banded = |skew: bool| {
            let rows = (0..30u32).map(|i| {
                let mut r = vec![(i, 4.0)];
                r.extend((i >= 1).then(|| (i - 1, -1.0 - f64::from(i))));
                r.extend((i + 1 < 30).then(|| (i + 1, -2.0)));
                r.extend((skew && i + 3 < 30).then(|| (i + 3, 0.5)));
                r
            });
            Csr::from_rows(rows.collect())
        };
        let symmetric = banded(false);
        let fast = symmetric.symmetric_transposed_entries().expect("symmetric");
        assert_eq!(fast, symmetric.transposed_entries_merged());
        // the one-pass asymmetry: |(-1 - i) - (-2)| largest at i = 29
        assert_eq!(symmetric.symmetric_asymmetry(), Some(28.0));
        assert_eq!(
            symmetric.asymmetry_on(&symmetric.transposed_entries_merged()),
            28.0
        );
        let skew = banded(true);
        assert!(skew.symmetric_transposed_entries().is_none());
        assert!(skew.symmetric_asymmetry().is_none());
        let merged = skew.transposed_entries();
        assert_eq!(merged, skew.transposed_entries_merged());
        assert!(merged.contains(&u32::MAX));
    }

    #[test]
    fn duplicates_are_summed_and_diagonal_inserted() {
        let mut m = Csr::from_rows(vec![vec![(1, 2.0), (0, 1.0), (1, 3.0)], vec![(0, 5.0)]]);
        assert_eq!(m.cols, vec![0, 1, 0]);
        assert_eq!(m.vals, vec![1.0, 5.0, 5.0]);
        m.add_to_diagonal(1, 7.0);
        assert_eq!(m.get(1, 1), 7.0);
        assert_eq!(m.mul(&[1.0, 1.0]), vec![6.0, 12.0]);
        assert_eq!(m.asymmetry(), 0.0);
    }

    /// `rhs = A x_true` with two values fixed at their true values: the reduced system gives
    /// `x_true` back, and stays symmetric.
    #[test]
    fn dirichlet_rows_keep_the_solution_and_the_symmetry() {
        let mut a = tridiagonal(6, 2.5);
        let x_true = [1.0, -2.0, 0.5, 3.0, -1.0, 2.0];
        let mut rhs = a.mul(&x_true);
        let fixed = [None, Some(-2.0), None, None, Some(-1.0), None];
        assert_eq!(a.impose_dirichlet(&fixed, &mut rhs), 2);
        assert_eq!(a.asymmetry(), 0.0);
        assert_eq!(a.get(1, 0), 0.0);
        assert_eq!(a.get(1, 1), 2.5);
        // the reduced matrix times x_true is the new right side
        let ax = a.mul(&x_true);
        for (l, r) in ax.iter().zip(&rhs) {
            assert!((l - r).abs() < 1e-14, "{l} vs {r}");
        }
    }
}
