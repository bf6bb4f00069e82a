//! The pinned Neumann pressure problem across ranks (feature `mpi`): `time::compatibility`
//! with the matrix as every rank's rows (docs/corrected.md, docs/parallel.md).
//!
//! The rule of `time::compatibility` for a pin of 1 (the serial code pins with the row's own
//! scale, `time::compatibility::pin_value`; the distributed matrices here are pinned by 1 and
//! never meet the serial ones): with `P = A + e_p e_p^T` pinned at row `p`, the columns' defect
//! `P^T 1 - e_p` tells whether `A^T 1 = 0` (the left null vector is `1`: the right side loses
//! its mean); otherwise `l = 1 + d`, `P^T d = -(P^T 1 - e_p)`, and the right side loses its
//! component along `l`. The transpose's rows are the columns of the rows every rank holds,
//! each entry sent to the owner of its column ([`transpose`]); summed in the order of their
//! rows they give the serial column sums bit for bit.

use crate::error::{Error, Result};
use crate::linalg::hypre::{DistributedMatrix, Hypre, RowBlock, SolveOutcome};
use crate::linalg::solve::{Method, SolveParams};
use crate::parallel::comm::{self, exchange};
use crate::parallel::numbering::Numbering;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// This rank's rows of `a^T` (the columns `lo..hi` of `a`), each sorted by column (entries
/// `(i, j)` of `a` with their values, bit for bit). Collective.
pub fn transpose(
    comm: &SimpleCommunicator,
    numbering: &Numbering,
    a: &RowBlock,
) -> Result<RowBlock> {
    let mut send = vec![Vec::new(); comm.size() as usize];
    for k in 0..a.offsets.len().saturating_sub(1) {
        let (cols, vals) = a.row(k);
        for (&c, &v) in cols.iter().zip(vals) {
            send[numbering.owner(c)].extend([c as f64, (a.lo + k) as f64, v]);
        }
    }
    let (arrived, _) = exchange(comm, &send)?;
    let lo = numbering.lo();
    let mut entries: Vec<(usize, usize, f64)> = (arrived.chunks_exact(3))
        .map(|e| (e[0] as usize - lo, e[1] as usize, e[2]))
        .collect();
    entries.sort_by_key(|e| (e.0, e.1));
    let mut t = RowBlock {
        n: a.n,
        lo,
        offsets: vec![0; numbering.owned() + 1],
        ..Default::default()
    };
    for &(k, i, v) in &entries {
        t.offsets[k + 1] += 1;
        t.cols.push(i);
        t.vals.push(v);
    }
    for k in 0..numbering.owned() {
        t.offsets[k + 1] += t.offsets[k];
    }
    Ok(t)
}

/// `max |a_ij - a_ji| / max |a_ij|` over every rank's rows (0 for a zero matrix): the value
/// of `Csr::relative_asymmetry` of the whole matrix, from the rows of `a` and of its
/// transpose `at` ([`transpose`]). Collective.
pub fn relative_asymmetry(comm: &SimpleCommunicator, a: &RowBlock, at: &RowBlock) -> f64 {
    let mut largest = 0.0f64;
    let mut row: Vec<(usize, f64)> = Vec::new();
    for k in 0..at.offsets.len().saturating_sub(1) {
        let (cols, vals) = a.row(k);
        row.clear();
        row.extend(cols.iter().copied().zip(vals.iter().copied()));
        row.sort_by_key(|e| e.0);
        let (tc, tv) = at.row(k);
        // the entries of either row, the other's missing ones zero
        let (mut p, mut q) = (0, 0);
        while p < row.len() || q < tc.len() {
            let d = match (row.get(p), tc.get(q)) {
                (Some(&(c, v)), Some(&t)) if c == t => {
                    (p, q) = (p + 1, q + 1);
                    v - tv[q - 1]
                }
                (Some(&(c, v)), Some(&t)) if c < t => {
                    p += 1;
                    v
                }
                (Some(&(_, v)), None) => {
                    p += 1;
                    v
                }
                _ => {
                    q += 1;
                    tv[q - 1]
                }
            };
            largest = largest.max(d.abs());
        }
    }
    let scale = comm::max(comm, max_abs(a));
    let largest = comm::max(comm, largest);
    if scale > 0.0 {
        largest / scale
    } else {
        0.0
    }
}

fn max_abs(a: &RowBlock) -> f64 {
    a.vals.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// How a right side was made compatible.
#[derive(Debug)]
pub enum Compatible {
    /// The columns sum to zero: the mean removed.
    Mean,
    /// The left null vector `l` (this rank's entries), `l . b / l . l` removed along it, and
    /// the solve for it.
    LeftNull {
        l: Vec<f64>,
        removed: f64,
        outcome: SolveOutcome,
    },
}

/// The settings of the compatibility: `time::linear_solves::SYMMETRIC` (columns summing to
/// `threshold` of the largest entry count as zero) and the solve for the left null vector.
#[derive(Debug, Clone, Copy)]
pub struct NullSolve {
    pub threshold: f64,
    pub method: Method,
    pub params: SolveParams,
}

/// Makes this rank's entries of `rhs` compatible with the singular matrix whose pinned form
/// (diagonal raised by `by` in global row `pin`) is `pinned`, as `time::compatibility` does.
/// Collective.
pub fn make_compatible<'h>(
    hypre: &'h Hypre<'h>,
    comm: &'h SimpleCommunicator,
    numbering: &Numbering,
    pinned: &RowBlock,
    (pin, by): (usize, f64),
    rhs: &mut [f64],
    solve: NullSolve,
) -> Result<Compatible> {
    let at = transpose(comm, numbering, pinned)?;
    let mut defect = row_sums(&at);
    if let Some(d) = pin.checked_sub(at.lo).and_then(|k| defect.get_mut(k)) {
        *d -= by;
    }
    let largest = comm::max(comm, defect.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    if largest <= solve.threshold * comm::max(comm, max_abs(pinned)) {
        subtract_mean(comm, numbering.n(), rhs);
        return Ok(Compatible::Mean);
    }
    defect.iter_mut().for_each(|v| *v = -*v);
    let mut d = vec![0.0; defect.len()];
    let transposed = DistributedMatrix::assemble(hypre, comm, &at)?;
    let outcome = transposed.solve(solve.method, &defect, &mut d, solve.params)?;
    if let Err(e) = &outcome {
        return Err(Error::Distributed {
            message: format!("the left null vector's solve: {e}"),
        });
    }
    let l: Vec<f64> = d.into_iter().map(|v| 1.0 + v).collect();
    let dot = |x: &[f64], y: &[f64]| comm::sum(comm, x.iter().zip(y).map(|(a, b)| a * b).sum());
    let removed = dot(&l, rhs) / dot(&l, &l);
    rhs.iter_mut()
        .zip(&l)
        .for_each(|(b, li)| *b -= removed * li);
    Ok(Compatible::LeftNull {
        l,
        removed,
        outcome,
    })
}

/// Each row's entries summed in the order of their columns (of a [`transpose`]: the column
/// sums of the transposed matrix in the order `Csr::column_sums` adds them).
pub fn row_sums(a: &RowBlock) -> Vec<f64> {
    (0..a.offsets.len().saturating_sub(1))
        .map(|k| a.row(k).1.iter().fold(0.0, |s, v| s + v))
        .collect()
}

/// Removes the mean over all ranks of the vector whose entries on this rank are `v` (`n`
/// entries in all). Collective.
pub fn subtract_mean(comm: &SimpleCommunicator, n: usize, v: &mut [f64]) {
    let mean = comm::sum(comm, v.iter().sum()) / n as f64;
    v.iter_mut().for_each(|x| *x -= mean);
}
