//! A distributed square system: each rank's rows checked against the others', assembled into
//! a hypre IJ matrix, and solved by BoomerAMG-preconditioned PCG, GMRES or BiCGSTAB.

use super::ffi::{HypreBigInt, HypreInt};
use super::objects::{inner, matvec, IjMatrix, IjVector};
use super::solvers::Solver;
use super::{agree_or, Hypre};
use crate::error::{Error, Result};
use crate::linalg::solve::{Method, SolveError, SolveInfo, SolveParams, StopReason};
use mpi::raw::AsRaw;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// A solve that ran: converged (`Ok`) or stopped short of its tolerance (`Err`, as every
/// serial solve of `linalg` reports it).
pub type SolveOutcome = std::result::Result<SolveInfo, SolveError>;

/// This rank's rows `lo..hi()` of a global `n x n` matrix, in CSR with global column ids
/// (repeats and any order within a row allowed: repeats are summed, as in `Csr::from_rows`). The ranks' ranges tile
/// `0..n` in rank order; a rank may own no rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RowBlock {
    /// Global size.
    pub n: usize,
    /// First row of this rank.
    pub lo: usize,
    /// Row start offsets into `cols` / `vals`, one more than the rows.
    pub offsets: Vec<usize>,
    /// Global column of each entry.
    pub cols: Vec<usize>,
    /// Value of each entry.
    pub vals: Vec<f64>,
}

impl RowBlock {
    /// One past the last row of this rank.
    pub fn hi(&self) -> usize {
        self.lo + self.offsets.len().saturating_sub(1)
    }

    /// This rank's row `k` (global row `lo + k`): columns and values.
    pub fn row(&self, k: usize) -> (&[usize], &[f64]) {
        let r = self.offsets[k]..self.offsets[k + 1];
        (&self.cols[r.clone()], &self.vals[r])
    }

    /// Adds `value` to the diagonal of global row `row` when this rank holds it, as
    /// `Csr::add_to_diagonal`: to the entry stored, or as a new one.
    pub fn add_to_diagonal(&mut self, row: usize, value: f64) {
        if !(self.lo..self.hi()).contains(&row) {
            return;
        }
        let k = row - self.lo;
        let (start, end) = (self.offsets[k], self.offsets[k + 1]);
        match (start..end).find(|&e| self.cols[e] == row) {
            Some(e) => self.vals[e] += value,
            None => {
                self.cols.insert(end, row);
                self.vals.insert(end, value);
                self.offsets[k + 1..].iter_mut().for_each(|o| *o += 1);
            }
        }
    }

    /// The rows with repeated columns summed, in hypre's types: entries per row, columns
    /// (ascending in each row), values. hypre keeps repeats within one call as separate
    /// entries, which BoomerAMG's diagonal then misses. Ids below `n` fit (checked first).
    fn merged(&self) -> (Vec<HypreInt>, Vec<HypreBigInt>, Vec<f64>) {
        let (mut sizes, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        let mut row: Vec<(usize, f64)> = Vec::new();
        for w in self.offsets.windows(2) {
            row.clear();
            row.extend((w[0]..w[1]).map(|e| (self.cols[e], self.vals[e])));
            row.sort_unstable_by_key(|e| e.0);
            let start = cols.len();
            for &(c, v) in &row {
                if cols.len() > start && cols.last() == Some(&(c as HypreBigInt)) {
                    *vals.last_mut().expect("a value per column") += v;
                } else {
                    cols.push(c as HypreBigInt);
                    vals.push(v);
                }
            }
            sizes.push((cols.len() - start) as HypreInt);
        }
        (sizes, cols, vals)
    }

    /// What is wrong with these rows on their own, if anything.
    fn local_problem(&self) -> Option<String> {
        let entries = self.cols.len();
        if self.n > HypreBigInt::MAX as usize {
            return Some(format!(
                "{} rows exceed hypre's 32-bit ids ({})",
                self.n,
                HypreBigInt::MAX
            ));
        }
        if self.offsets.first() != Some(&0) || self.offsets.windows(2).any(|w| w[0] > w[1]) {
            return Some("row offsets do not start at 0 and increase".into());
        }
        if self.offsets.last() != Some(&entries) || self.vals.len() != entries {
            return Some(format!(
                "the last offset {:?}, {} columns and {} values differ",
                self.offsets.last(),
                entries,
                self.vals.len()
            ));
        }
        if self.hi() > self.n {
            return Some(format!(
                "rows {}..{} exceed n = {}",
                self.lo,
                self.hi(),
                self.n
            ));
        }
        if let Some(c) = self.cols.iter().find(|&&c| c >= self.n) {
            return Some(format!("column {c} is not below n = {}", self.n));
        }
        None
    }
}

/// What is wrong with the ranks' `[lo, hi, n]` (in rank order) as a tiling of `0..n`.
fn tiling_problem(ranges: &[[u64; 3]]) -> Option<String> {
    let n = ranges.first()?[2];
    if let Some((r, t)) = ranges.iter().enumerate().find(|(_, t)| t[2] != n) {
        return Some(format!("rank {r} has n = {}, rank 0 has n = {n}", t[2]));
    }
    let mut next = 0;
    for (r, &[lo, hi, _]) in ranges.iter().enumerate() {
        if lo != next {
            return Some(format!("rank {r} starts at row {lo}, not {next}"));
        }
        next = hi;
    }
    (next != n).then(|| format!("the last rank ends at row {next}, not n = {n}"))
}

/// [`agree_or`] with the pointer the other ranks get.
fn agree(comm: &SimpleCommunicator, problem: Option<String>) -> Result<()> {
    agree_or(comm, problem, "gave inconsistent rows or vectors")
}

/// A global matrix assembled in hypre from every rank's [`RowBlock`].
pub struct DistributedMatrix<'h> {
    hypre: &'h Hypre<'h>,
    comm: &'h SimpleCommunicator,
    /// The last solve's solver with its BoomerAMG set up on this matrix, and the method and
    /// settings it was made for: kept by [`DistributedMatrix::solve_kept`] (declared before
    /// `matrix`: dropped before it).
    kept: std::cell::RefCell<Option<(Method, SolveParams, Solver<'h>)>>,
    matrix: IjMatrix<'h>,
    /// This rank's first row (where an empty range sits, too).
    lo: usize,
    /// This rank's global row ids, `lo..hi`.
    indices: Vec<HypreBigInt>,
}

impl<'h> DistributedMatrix<'h> {
    /// Checks the rows of every rank (each on its own, then as a tiling of `0..n`) and
    /// assembles them (collective: every rank of `comm` calls it).
    pub fn assemble(
        hypre: &'h Hypre<'h>,
        comm: &'h SimpleCommunicator,
        rows: &RowBlock,
    ) -> Result<Self> {
        agree(comm, rows.local_problem())?;
        let mine = [rows.lo as u64, rows.hi() as u64, rows.n as u64];
        let mut all = vec![[0u64; 3]; comm.size() as usize];
        comm.all_gather_into(&mine[..], all.as_flattened_mut());
        if let Some(message) = tiling_problem(&all) {
            return Err(Error::Distributed { message });
        }
        // every id is below n, which fits a HypreBigInt (checked above)
        let indices: Vec<HypreBigInt> = (rows.lo..rows.hi()).map(|i| i as HypreBigInt).collect();
        let (mut sizes, cols, vals) = rows.merged();
        let matrix = IjMatrix::new(hypre, comm.as_raw(), range(&indices, rows.lo), &sizes)?;
        matrix.add_and_assemble(&indices, &mut sizes, &cols, &vals)?;
        Ok(Self {
            hypre,
            comm,
            kept: std::cell::RefCell::new(None),
            matrix,
            lo: rows.lo,
            indices,
        })
    }

    /// Solves `A x = b` from the guess in `x` (this rank's entries of both) by `method`
    /// preconditioned with one BoomerAMG V-cycle (collective). The outcome's residual is the
    /// true `|b - A x| / |b|`, computed after the solve; `b = 0` gives `x = 0` at once, as in
    /// the serial solves.
    pub fn solve(
        &self,
        method: Method,
        b: &[f64],
        x: &mut [f64],
        params: SolveParams,
    ) -> Result<SolveOutcome> {
        self.solve_with(method, b, x, params, false)
    }

    /// [`DistributedMatrix::solve`] keeping the solver and its BoomerAMG set-up for the next
    /// solve with the same method and settings (a matrix that serves many steps: fixed
    /// particles). The set-up is deterministic, so a kept one preconditions as a new one
    /// would. Collective.
    pub fn solve_kept(
        &self,
        method: Method,
        b: &[f64],
        x: &mut [f64],
        params: SolveParams,
    ) -> Result<SolveOutcome> {
        self.solve_with(method, b, x, params, true)
    }

    fn solve_with(
        &self,
        method: Method,
        b: &[f64],
        x: &mut [f64],
        params: SolveParams,
        keep: bool,
    ) -> Result<SolveOutcome> {
        let rows = self.indices.len();
        let problem = (b.len() != rows || x.len() != rows)
            .then(|| format!("b has {}, x {} entries for {rows} rows", b.len(), x.len()));
        agree(self.comm, problem)?;
        let range = range(&self.indices, self.lo);
        let raw = self.comm.as_raw();
        let bv = IjVector::new(self.hypre, raw, range, &self.indices, b)?;
        let b_norm = inner(&bv, &bv)?.sqrt();
        if b_norm == 0.0 || !b_norm.is_finite() {
            x.iter_mut().for_each(|v| *v = 0.0);
            let residual = if b_norm == 0.0 { 0.0 } else { f64::NAN };
            return Ok(outcome(method, 0, residual, params));
        }
        let xv = IjVector::new(self.hypre, raw, range, &self.indices, x)?;
        let mut kept = self.kept.borrow_mut();
        let reuse = keep
            && kept
                .as_ref()
                .is_some_and(|k| k.0 == method && k.1 == params);
        if !reuse {
            *kept = None;
        }
        let report = match kept.as_ref() {
            Some((_, _, solver)) => solver.solve(&self.matrix, &bv, &xv, false)?,
            None => {
                let solver = Solver::new(self.hypre, raw, method, params)?;
                let report = solver.solve(&self.matrix, &bv, &xv, true)?;
                if keep {
                    *kept = Some((method, params, solver));
                }
                report
            }
        };
        xv.get(&self.indices, x)?;
        // r = b - A x, from a copy of b
        let rv = IjVector::new(self.hypre, raw, range, &self.indices, b)?;
        matvec(-1.0, &self.matrix, &xv, 1.0, &rv)?;
        let residual = inner(&rv, &rv)?.sqrt() / b_norm;
        tracing::debug!(
            iterations = report.iterations,
            hypre_residual = report.hypre_residual,
            residual,
            "hypre {method}"
        );
        Ok(outcome(method, report.iterations, residual, params))
    }
}

/// hypre's inclusive range of `indices` (`(lo, lo - 1)` when empty).
fn range(indices: &[HypreBigInt], lo: usize) -> (HypreBigInt, HypreBigInt) {
    let lo = lo as HypreBigInt;
    (lo, lo + indices.len() as HypreBigInt - 1)
}

/// Converged when the true residual meets the tolerance; otherwise why it stopped: not finite,
/// out of iterations, or stopped early by the method (a breakdown).
fn outcome(method: Method, iterations: usize, residual: f64, params: SolveParams) -> SolveOutcome {
    let info = SolveInfo {
        iterations,
        residual,
    };
    let reason = if !residual.is_finite() {
        StopReason::NotFinite
    } else if residual <= params.tolerance {
        return Ok(info);
    } else if iterations >= params.max_iterations {
        StopReason::IterationLimit
    } else {
        StopReason::Breakdown
    };
    Err(SolveError {
        info,
        reason,
        method,
    })
}

#[cfg(test)]
mod tests;
