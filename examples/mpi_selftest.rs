//! Checks of the MPI layer on P ranks (feature `mpi`):
//!
//! ```text
//! cargo build --release --features mpi --example mpi_selftest
//! mpirun -np 3 target/release/examples/mpi_selftest
//! ```
//!
//! Reductions; a 2D Poisson matrix (5-point, Dirichlet neighbours eliminated) solved by
//! BoomerAMG-PCG and an upwind convection-diffusion matrix by GMRES and BiCGSTAB, each
//! partitioned by rows over the ranks, against `x_true` (bounds from the tolerance and the
//! condition number) and against the same system solved on one rank; an empty rank; the
//! stops (zero right side, iteration limit); inconsistent rows refused on every rank, and a
//! second hypre token. Rank 0
//! prints one line per check and `mpi: N passed, M failed`; the exit code is 1 on a failure.

use checks::{exit_code, refused, Checks};
use isph::linalg::hypre::{DistributedMatrix, Hypre, RowBlock, SolveOutcome};
use isph::linalg::solve::{Method, SolveParams, StopReason};
use isph::parallel::comm::{self, Mpi};
use mpi::topology::SimpleCommunicator;
use std::process::ExitCode;

#[path = "mpi_common/checks.rs"]
mod checks;

/// Grid points per side: `N = M * M` unknowns.
const M: usize = 40;
/// The tolerance of the comparisons between P ranks and one.
const TOLERANCE: f64 = 1e-12;

fn main() -> ExitCode {
    exit_code("mpi_selftest", run())
}

/// The checks; how many failed.
fn run() -> isph::Result<usize> {
    let mpi = Mpi::init()?;
    let hypre = mpi.hypre()?;
    let mut checks = Checks::new(mpi.world());
    reductions(&mut checks, &mpi);
    let second = mpi.hypre().err().map(|e| e.to_string()).unwrap_or_default();
    let ok = second.contains("already initialised");
    checks.check("a second hypre token refused", ok, &second);
    for (name, beta, method) in [
        ("Poisson, BoomerAMG-PCG", 0.0, Method::Pcg),
        ("convection-diffusion, BoomerAMG-GMRES", 1.0, Method::Gmres),
        (
            "convection-diffusion, BoomerAMG-BiCGSTAB",
            1.0,
            Method::Bicgstab,
        ),
    ] {
        against_exact_and_one_rank(&mut checks, &hypre, name, beta, method)?;
    }
    with_an_empty_rank(&mut checks, &hypre)?;
    repeated_entries(&mut checks, &hypre)?;
    stops(&mut checks, &hypre)?;
    refusals(&mut checks, &hypre)?;
    Ok(checks.finish("mpi"))
}

fn reductions(checks: &mut Checks, mpi: &Mpi) {
    let (r, p) = (mpi.rank() as f64, mpi.size() as f64);
    let world = mpi.world();
    let sum = comm::sum(world, r + 1.0);
    let max = comm::max(world, r);
    let each = comm::sum_each(world, &[1.0, r]);
    let count = comm::sum_count(world, 2);
    let ok = sum == p * (p + 1.0) / 2.0
        && max == p - 1.0
        && each == [p, p * (p - 1.0) / 2.0]
        && count == 2 * mpi.size() as u64;
    let detail = format!("sum {sum}, max {max}, entry-wise {each:?}, count {count}");
    checks.check("reductions", ok, &detail);
}

/// Row `k = i + M j` of the `M x M` grid: the 5-point Laplacian with the Dirichlet
/// neighbours eliminated, plus (for `beta > 0`) upwind convection `beta (u_k - u_west)` and
/// `beta (u_k - u_south)` (a non-symmetric M-matrix).
fn stencil(beta: f64, k: usize) -> Vec<(usize, f64)> {
    let (i, j) = (k % M, k / M);
    let mut row = vec![(k, 4.0 + 2.0 * beta)];
    let mut push = |inside: bool, c: usize, v: f64| inside.then(|| row.push((c, v)));
    push(i > 0, k.wrapping_sub(1), -1.0 - beta);
    push(j > 0, k.wrapping_sub(M), -1.0 - beta);
    push(i + 1 < M, k + 1, -1.0);
    push(j + 1 < M, k + M, -1.0);
    row
}

/// Rows `lo..hi`.
fn block(beta: f64, (lo, hi): (usize, usize)) -> RowBlock {
    let mut b = RowBlock {
        n: M * M,
        lo,
        offsets: vec![0],
        ..Default::default()
    };
    for k in lo..hi {
        for (c, v) in stencil(beta, k) {
            b.cols.push(c);
            b.vals.push(v);
        }
        b.offsets.push(b.cols.len());
    }
    b
}

fn x_true(k: usize) -> f64 {
    1.0 + (0.37 * k as f64).sin() + (k / M) as f64 / M as f64
}

/// `(A x_true)` on the rows of `b`, from the stencil (not from hypre).
fn rhs(b: &RowBlock) -> Vec<f64> {
    b.offsets
        .windows(2)
        .map(|w| (w[0]..w[1]).map(|e| b.vals[e] * x_true(b.cols[e])).sum())
        .collect()
}

/// Rank `r`'s equal share of `0..n` out of `p`.
fn share(n: usize, p: usize, r: usize) -> (usize, usize) {
    (n * r / p, n * (r + 1) / p)
}

/// This rank's rows `range` solved on `comm` from a zero guess.
fn solve_on(
    hypre: &Hypre,
    comm: &SimpleCommunicator,
    beta: f64,
    method: Method,
    range: (usize, usize),
    params: SolveParams,
) -> isph::Result<(Vec<f64>, SolveOutcome)> {
    let rows = block(beta, range);
    let a = DistributedMatrix::assemble(hypre, comm, &rows)?;
    let b = rhs(&rows);
    let mut x = vec![0.0; b.len()];
    let outcome = a.solve(method, &b, &mut x, params)?;
    Ok((x, outcome))
}

fn params() -> SolveParams {
    SolveParams {
        tolerance: TOLERANCE,
        max_iterations: 500,
    }
}

/// The bound on the relative error from the relative residual `TOLERANCE`: for the Poisson
/// matrix `kappa_2 = (1 + cos(pi h)) / (1 - cos(pi h))`, `h = 1 / (M + 1)`, in the 2-norm;
/// for the convection-diffusion M-matrix, `A v >= 1` for `v = i / beta` gives
/// `|A^-1|_inf <= M / beta` and `|A|_inf = 8 + 4 beta`, in the max norm, where the 2-norm
/// residual allows `sqrt(N)` more.
fn error_bound(beta: f64) -> f64 {
    if beta == 0.0 {
        let c = (std::f64::consts::PI / (M + 1) as f64).cos();
        (1.0 + c) / (1.0 - c) * TOLERANCE
    } else {
        (8.0 + 4.0 * beta) * M as f64 / beta * M as f64 * TOLERANCE
    }
}

/// `|x - y| / |y|` over all ranks of `comm`: in the 2-norm, or the max norm.
fn relative(comm: &SimpleCommunicator, x: &[f64], y: &[f64], max_norm: bool) -> f64 {
    let pairs = x.iter().zip(y);
    if max_norm {
        let d = pairs
            .clone()
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let s = y.iter().map(|b| b.abs()).fold(0.0, f64::max);
        comm::max(comm, d) / comm::max(comm, s)
    } else {
        let d = pairs.map(|(a, b)| (a - b) * (a - b)).sum();
        let s = y.iter().map(|b| b * b).sum();
        (comm::sum(comm, d) / comm::sum(comm, s)).sqrt()
    }
}

fn against_exact_and_one_rank(
    checks: &mut Checks,
    hypre: &Hypre,
    name: &str,
    beta: f64,
    method: Method,
) -> isph::Result<()> {
    let world = checks.comm;
    let range = share(M * M, checks.size(), checks.rank());
    let (x, outcome) = solve_on(hypre, world, beta, method, range, params())?;
    let exact: Vec<f64> = (range.0..range.1).map(x_true).collect();
    let error = relative(world, &x, &exact, beta > 0.0);
    let bound = error_bound(beta);
    // the same system on this rank alone (MPI_COMM_SELF), its rows of the answer kept
    let own = SimpleCommunicator::self_comm();
    let (whole, serial) = solve_on(hypre, &own, beta, method, (0, M * M), params())?;
    let difference = relative(world, &x, &whole[range.0..range.1], false);
    let detail = match (&outcome, &serial) {
        (Ok(p), Ok(s)) => format!(
            "{} iterations, residual {:.1e}, error {error:.1e} <= {bound:.1e}; one rank: {} \
             iterations, difference {difference:.1e} <= 1e-8",
            p.iterations, p.residual, s.iterations
        ),
        _ => format!("{outcome:?}, one rank {serial:?}"),
    };
    let ok = outcome.is_ok() && serial.is_ok() && error <= bound && difference <= 1e-8;
    checks.check(name, ok, &detail);
    Ok(())
}

/// Rank 1 owns no rows: the last rank on two ranks (rank 0 has them all), a middle one on
/// more (rank 0 has half, the others the rest).
fn with_an_empty_rank(checks: &mut Checks, hypre: &Hypre) -> isph::Result<()> {
    let (n, p, r) = (M * M, checks.size(), checks.rank());
    if p < 2 {
        return Ok(());
    }
    let range = match r {
        0 if p == 2 => (0, n),
        1 if p == 2 => (n, n),
        0 => (0, n / 2),
        1 => (n / 2, n / 2),
        _ => {
            let (lo, hi) = share(n - n / 2, p - 2, r - 2);
            (n / 2 + lo, n / 2 + hi)
        }
    };
    let (x, outcome) = solve_on(hypre, checks.comm, 0.0, Method::Pcg, range, params())?;
    let exact: Vec<f64> = (range.0..range.1).map(x_true).collect();
    let error = relative(checks.comm, &x, &exact, false);
    let detail = format!("{outcome:?}, error {error:.1e}");
    let ok = outcome.is_ok() && error <= error_bound(0.0);
    checks.check("an empty rank, BoomerAMG-PCG", ok, &detail);
    Ok(())
}

/// Each diagonal given as two halves, at both ends of its row: repeats are summed.
fn repeated_entries(checks: &mut Checks, hypre: &Hypre) -> isph::Result<()> {
    let range = share(M * M, checks.size(), checks.rank());
    let whole = block(0.0, range);
    let mut halves = RowBlock {
        n: whole.n,
        lo: whole.lo,
        offsets: vec![0],
        ..Default::default()
    };
    for w in whole.offsets.windows(2) {
        for e in w[0]..w[1] {
            let diagonal = e == w[0];
            halves.cols.push(whole.cols[e]);
            halves
                .vals
                .push(whole.vals[e] * if diagonal { 0.5 } else { 1.0 });
        }
        halves.cols.push(whole.cols[w[0]]);
        halves.vals.push(0.5 * whole.vals[w[0]]);
        halves.offsets.push(halves.cols.len());
    }
    let a = DistributedMatrix::assemble(hypre, checks.comm, &halves)?;
    let mut x = vec![0.0; whole.offsets.len() - 1];
    let outcome = a.solve(Method::Pcg, &rhs(&whole), &mut x, params())?;
    let exact: Vec<f64> = (range.0..range.1).map(x_true).collect();
    let error = relative(checks.comm, &x, &exact, false);
    let ok = outcome.is_ok() && error <= error_bound(0.0);
    let detail = format!("{outcome:?}, error {error:.1e}");
    checks.check("repeated entries summed", ok, &detail);
    Ok(())
}

/// A zero right side (`x = 0`, no iteration) and the iteration limit, on every rank.
fn stops(checks: &mut Checks, hypre: &Hypre) -> isph::Result<()> {
    let range = share(M * M, checks.size(), checks.rank());
    let rows = block(0.0, range);
    let a = DistributedMatrix::assemble(hypre, checks.comm, &rows)?;
    let zero = vec![0.0; rows.offsets.len() - 1];
    let mut x = vec![1.0; zero.len()];
    let outcome = a.solve(Method::Pcg, &zero, &mut x, params())?;
    let ok = matches!(outcome, Ok(i) if i.iterations == 0) && x.iter().all(|&v| v == 0.0);
    checks.check("zero right side", ok, &format!("{outcome:?}"));
    let short = SolveParams {
        tolerance: 1e-14,
        max_iterations: 2,
    };
    let mut x = vec![0.0; zero.len()];
    let outcome = a.solve(Method::Pcg, &rhs(&rows), &mut x, short)?;
    let ok = matches!(&outcome, Err(e) if e.reason == StopReason::IterationLimit
        && e.info.iterations == 2);
    checks.check("iteration limit", ok, &format!("{outcome:?}"));
    Ok(())
}

/// Rows that do not tile `0..n`, a column out of range on the last rank only, and a right
/// side of the wrong length on rank 0 only: every rank gets the error, none hangs.
fn refusals(checks: &mut Checks, hypre: &Hypre) -> isph::Result<()> {
    let (p, r) = (checks.size(), checks.rank());
    let last = r + 1 == p;
    let range = share(M * M, p, r);
    let mut short = block(0.0, range);
    if last {
        short.offsets.pop();
        short.cols.truncate(*short.offsets.last().unwrap_or(&0));
        short.vals.truncate(short.cols.len());
    }
    let error = DistributedMatrix::assemble(hypre, checks.comm, &short).err();
    let ok = refused(&error, None, "ends at row 1599, not n = 1600");
    checks.check("rows not tiling 0..n refused", ok, &format!("{error:?}"));
    let mut wide = block(0.0, range);
    if last {
        wide.cols[0] = M * M;
    }
    let error = DistributedMatrix::assemble(hypre, checks.comm, &wide).err();
    let ok = refused(&error, Some(last), "column 1600 is not below n = 1600");
    checks.check("a column out of range refused", ok, &format!("{error:?}"));
    let rows = block(0.0, range);
    let a = DistributedMatrix::assemble(hypre, checks.comm, &rows)?;
    let local = rows.offsets.len() - 1;
    let b = vec![1.0; local - usize::from(r == 0)];
    let error = a
        .solve(Method::Pcg, &b, &mut vec![0.0; local], params())
        .err();
    let ok = refused(&error, Some(r == 0), "rank 0: b has");
    checks.check(
        "a right side of the wrong length refused",
        ok,
        &format!("{error:?}"),
    );
    Ok(())
}
