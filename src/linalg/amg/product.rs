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

/// Row `i` of `a b`, entries merged and sorted by column.
fn product_row(a: &Csr, b: &Csr, i: usize) -> Vec<(u32, f64)> {
    let (ac, av) = a.row(i);
    let mut row: Vec<(u32, f64)> = Vec::new();
    for (&k, &x) in ac.iter().zip(av) {
        let (bc, bv) = b.row(k as usize);
        row.extend(bc.iter().zip(bv).map(|(&j, &y)| (j, x * y)));
    }
    row.sort_unstable_by_key(|e| e.0);
    let mut merged: Vec<(u32, f64)> = Vec::with_capacity(row.len());
    for (j, v) in row {
        match merged.last_mut() {
            Some(last) if last.0 == j => last.1 += v,
            _ => merged.push((j, v)),
        }
    }
    merged
}

/// `a b` for CSR `a` (`n x m`) and `b` (`m x p`), rows in parallel.
pub fn product(a: &Csr, b: &Csr) -> Csr {
    let rows: Vec<Vec<(u32, f64)>> = (0..a.n())
        .into_par_iter()
        .with_min_len(PARALLEL_ROWS)
        .map(|i| product_row(a, b, i))
        .collect();
    let mut offsets = Vec::with_capacity(rows.len() + 1);
    offsets.push(0);
    let nnz = rows.iter().map(Vec::len).sum();
    let (mut cols, mut vals) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
    for row in rows {
        for (j, v) in row {
            cols.push(j);
            vals.push(v);
        }
        offsets.push(cols.len());
    }
    Csr {
        offsets,
        cols,
        vals,
    }
}

/// The Galerkin operator `r a p` with `r = p^T` given.
pub fn galerkin(r: &Csr, a: &Csr, p: &Csr) -> Csr {
    product(r, &product(a, p))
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
}
