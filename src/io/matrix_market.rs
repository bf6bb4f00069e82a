//! Matrix Market coordinate files (`%%MatrixMarket matrix coordinate real general`), as read by
//! scipy's `mmread`: the systems of a step exported for comparison with other solvers.

use crate::linalg::csr::Csr;
use std::fmt::Write;

/// The text of `a` (square) as a Matrix Market file, 1-based indices, full precision.
pub fn matrix_market(a: &Csr) -> String {
    let mut s = String::with_capacity(a.nnz() * 40 + 100);
    s.push_str("%%MatrixMarket matrix coordinate real general\n");
    s.push_str("% written by isph\n");
    let _ = writeln!(s, "{} {} {}", a.n(), a.n(), a.nnz());
    for i in 0..a.n() {
        let (c, v) = a.row(i);
        for (&j, &x) in c.iter().zip(v) {
            let _ = writeln!(s, "{} {} {:e}", i + 1, j + 1, x);
        }
    }
    s
}

/// A dense vector as a Matrix Market array file.
pub fn vector_market(v: &[f64]) -> String {
    let mut s = String::with_capacity(v.len() * 25 + 60);
    s.push_str("%%MatrixMarket matrix array real general\n");
    let _ = writeln!(s, "{} 1", v.len());
    for x in v {
        let _ = writeln!(s, "{x:e}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The entries read back from the text are the matrix's, bit for bit.
    #[test]
    fn entries_round_trip_through_the_text() {
        let a = Csr::from_rows(vec![vec![(0, 0.1), (1, -1.0 / 3.0)], vec![(1, 2e-300)]]);
        let text = matrix_market(&a);
        let mut lines = text.lines().filter(|l| !l.starts_with('%'));
        assert_eq!(lines.next(), Some("2 2 3"));
        let entries: Vec<(usize, usize, f64)> = lines
            .map(|l| {
                let f: Vec<&str> = l.split(' ').collect();
                (
                    f[0].parse().unwrap(),
                    f[1].parse().unwrap(),
                    f[2].parse().unwrap(),
                )
            })
            .collect();
        assert_eq!(
            entries,
            vec![(1, 1, 0.1), (1, 2, -1.0 / 3.0), (2, 2, 2e-300)]
        );
    }
}
