//! Smoothed aggregation (Vaněk, Mandel & Brezina, Computing 56, 1996): strength of connection,
//! standard aggregation, the tentative prolongator for the constant near-null space and its
//! Jacobi smoothing.

use crate::linalg::amg::product::product;
use crate::linalg::csr::Csr;
use rayon::prelude::*;

/// Not yet in an aggregate.
const FREE: u32 = u32::MAX;

/// The symmetric strength graph: `j` is a strong neighbour of `i` when
/// `|a_ij| >= theta sqrt(|a_ii a_jj|)` in `a` or in `a^T` (diagonal left out).
pub fn strength(a: &Csr, theta: f64) -> Vec<Vec<u32>> {
    let diag: Vec<f64> = (0..a.n()).map(|i| a.get(i, i).abs()).collect();
    let strong = |i: usize, j: u32, v: f64| {
        j as usize != i && v != 0.0 && v.abs() >= theta * (diag[i] * diag[j as usize]).sqrt()
    };
    let mut graph: Vec<Vec<u32>> = (0..a.n())
        .into_par_iter()
        .map(|i| {
            let (c, v) = a.row(i);
            c.iter()
                .zip(v)
                .filter(|(&j, &x)| strong(i, j, x))
                .map(|(&j, _)| j)
                .collect()
        })
        .collect();
    let reverse: Vec<(u32, u32)> = graph
        .iter()
        .enumerate()
        .flat_map(|(i, row)| row.iter().map(move |&j| (j, i as u32)))
        .collect();
    for (j, i) in reverse {
        graph[j as usize].push(i);
    }
    graph.par_iter_mut().for_each(|row| {
        row.sort_unstable();
        row.dedup();
    });
    graph
}

/// Standard aggregation: (1) a node whose strong neighbours are all free forms an aggregate with
/// them; (2) a free node joins the aggregate of a neighbour from pass 1; (3) what is left forms
/// aggregates with its free neighbours. Returns the aggregate of each node and their count.
pub fn aggregate(graph: &[Vec<u32>]) -> (Vec<u32>, usize) {
    let n = graph.len();
    let mut agg = vec![FREE; n];
    let mut count = 0u32;
    for i in 0..n {
        if agg[i] == FREE && graph[i].iter().all(|&j| agg[j as usize] == FREE) {
            agg[i] = count;
            graph[i].iter().for_each(|&j| agg[j as usize] = count);
            count += 1;
        }
    }
    let first_pass = agg.clone();
    for i in 0..n {
        if agg[i] == FREE {
            if let Some(&j) = graph[i].iter().find(|&&j| first_pass[j as usize] != FREE) {
                agg[i] = first_pass[j as usize];
            }
        }
    }
    for i in 0..n {
        if agg[i] == FREE {
            agg[i] = count;
            for &j in &graph[i] {
                if agg[j as usize] == FREE {
                    agg[j as usize] = count;
                }
            }
            count += 1;
        }
    }
    (agg, count as usize)
}

/// The tentative prolongator for the constant vector: `T_{i, agg(i)} = 1 / sqrt(|agg(i)|)`
/// (orthonormal columns).
pub fn tentative(agg: &[u32], count: usize) -> Csr {
    let mut size = vec![0usize; count];
    agg.iter().for_each(|&a| size[a as usize] += 1);
    Csr {
        offsets: (0..=agg.len()).collect(),
        cols: agg.to_vec(),
        vals: agg
            .iter()
            .map(|&a| 1.0 / (size[a as usize] as f64).sqrt())
            .collect(),
    }
}

/// `P = (I - (omega / rho) D^-1 A) T`, `rho` the spectral radius of `D^-1 A`: each row of
/// `-(omega / rho) D^-1 A T` with `T`'s one entry of the row added in its column.
pub fn smoothed(a: &Csr, t: &Csr, omega: f64, rho: f64) -> Csr {
    let at = product(a, t);
    let mut p = Csr {
        offsets: Vec::with_capacity(at.n() + 1),
        cols: Vec::with_capacity(at.nnz() + at.n()),
        vals: Vec::with_capacity(at.nnz() + at.n()),
    };
    p.offsets.push(0);
    for i in 0..at.n() {
        let s = omega / rho / a.get(i, i);
        let (tc, tv) = t.row(i);
        let mut own = tc.iter().copied().zip(tv.iter().copied()).peekable();
        let (c, v) = at.row(i);
        for (&j, &x) in c.iter().zip(v) {
            while let Some((k, y)) = own.next_if(|&(k, _)| k < j) {
                p.cols.push(k);
                p.vals.push(y);
            }
            let y = own.next_if(|&(k, _)| k == j).map_or(0.0, |(_, y)| y);
            p.cols.push(j);
            p.vals.push(y - s * x);
        }
        for (k, y) in own {
            p.cols.push(k);
            p.vals.push(y);
        }
        p.offsets.push(p.cols.len());
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1D Laplacian's path graph aggregates into triples, every node exactly once, and `T`
    /// reproduces the constant on the fine grid from `sqrt(size)` on the coarse one.
    #[test]
    fn a_path_aggregates_into_triples_and_t_carries_the_constant() {
        let n = 9;
        let a = crate::linalg::csr::tridiagonal(n, 2.0);
        let (agg, count) = aggregate(&strength(&a, 0.0));
        assert_eq!(agg, vec![0, 0, 1, 1, 1, 2, 2, 2, 2]);
        assert_eq!(count, 3);
        let t = tentative(&agg, count);
        let mut sizes = vec![0.0; count];
        agg.iter().for_each(|&g| sizes[g as usize] += 1.0);
        let coarse: Vec<f64> = sizes.iter().map(|s: &f64| s.sqrt()).collect();
        for i in 0..n {
            let (c, v) = t.row(i);
            let fine: f64 = c.iter().zip(v).map(|(&j, &x)| x * coarse[j as usize]).sum();
            assert!((fine - 1.0).abs() < 1e-15);
        }
    }

    /// The smoothed prolongator against dense arithmetic, rows sorted.
    #[test]
    fn the_smoothed_prolongator_is_the_jacobi_smoothed_tentative_one() {
        let n = 9;
        let a = crate::linalg::csr::tridiagonal(n, 2.0);
        let agg = [0, 0, 0, 1, 1, 1, 2, 2, 2];
        let t = tentative(&agg, 3);
        let (omega, rho) = (4.0 / 3.0, 2.0);
        let p = smoothed(&a, &t, omega, rho);
        for i in 0..n {
            for c in 0..3u32 {
                let at: f64 = (0..n).map(|k| a.get(i, k) * t.get(k, c as usize)).sum();
                let want = t.get(i, c as usize) - omega / rho / a.get(i, i) * at;
                assert!((p.get(i, c as usize) - want).abs() < 1e-15, "({i}, {c})");
            }
            let (cols, _) = p.row(i);
            assert!(cols.windows(2).all(|w| w[0] < w[1]), "row {i} sorted");
        }
    }
}
