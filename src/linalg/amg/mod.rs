//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996) as a preconditioner:
//! one W-cycle per application ([`Cycle`]), Chebyshev smoothing (parallel), a dense LU on the
//! coarsest level.

pub mod aggregation;
pub mod dense;
pub mod product;
mod renumber;
pub mod smoother;
mod transfer;

use crate::error::{Error, Result};
use crate::linalg::csr::Csr;
use dense::DenseLu;
use smoother::{Chebyshev, Work};
use std::sync::Mutex;
use transfer::{Aggregates, Transfer, TransferWork};

/// Settings of the hierarchy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmgParams {
    /// Strength threshold `theta` of [`aggregation::strength`]: 0.03 on the SPH matrices keeps the
    /// iterations flat with N (0, pyamg's default, lets them grow: 10, 14, 17 at 1e4, 1e5, 4e5).
    pub strength: f64,
    /// Stop coarsening at this many unknowns or fewer.
    pub max_coarse: usize,
    /// At most this many levels.
    pub max_levels: usize,
    /// Jacobi weight of the prolongator smoothing, over the spectral radius (4/3 as pyamg).
    pub omega: f64,
    /// Chebyshev degree of each pre- and post-smoothing.
    pub degree: usize,
    /// The smoother damps the eigenvalues of `D^-1 A` in `[rho / ratio, rho]` (7 measured best on
    /// the SPH pressure matrices: 14 iterations at 1e5 unknowns, against 25 with 20).
    pub ratio: f64,
    /// The cycle each application runs.
    pub cycle: Cycle,
    /// Whether `P` and `R` are stored or formed in the cycle ([`Transfers`]).
    pub transfers: Transfers,
}

/// How each level's prolongator `P` and restriction `R = P^T` are kept: `solver.amg_transfers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Transfers {
    /// Stored (the fastest cycle).
    #[default]
    Stored,
    /// Formed in the cycle from the aggregates and each level's matrix, for symmetric
    /// matrices only: one more sparse product each way per level, about 200 bytes per unknown
    /// less per hierarchy at the finest level (`transfer`).
    Formed,
}

/// The multigrid cycle of one application: how many times each level above the coarsest
/// solves its coarse problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Cycle {
    /// Once (the V-cycle).
    V,
    /// Twice, the second time on what the first left (the W-cycle): each level's coarse
    /// problem is solved about as well as the finest level's, so the iterations do not grow
    /// with the number of levels; with aggregates of about nine points a level costs
    /// `(2/9)^l` of the finest, the whole cycle about 1.3 finest-level sweeps against 1.1.
    #[default]
    W,
}

impl Default for AmgParams {
    fn default() -> Self {
        Self {
            strength: 0.03,
            max_coarse: 300,
            max_levels: 20,
            omega: 4.0 / 3.0,
            degree: 2,
            ratio: 7.0,
            cycle: Cycle::default(),
            transfers: Transfers::Stored,
        }
    }
}

/// A coarsest level above this size is smoothed, not factored (dense LU is cubic).
const DIRECT_LIMIT: usize = 1500;
/// Coarsening that keeps more than this fraction of the unknowns has stalled.
const STALLED: f64 = 0.9;
/// Smoothing sweeps standing in for the solve on a coarsest level too large to factor.
const COARSE_SWEEPS: usize = 10;

/// One level above the coarsest: its smoother, transfers and the next level's matrix.
#[derive(Debug, Clone)]
struct Level {
    smoother: Chebyshev,
    /// `P` and `R = P^T`.
    transfer: Transfer,
    /// `R A P`, the next level's matrix.
    coarse: Csr,
}

#[derive(Debug, Clone)]
enum Coarsest {
    Direct(DenseLu),
    Smoothed(Chebyshev),
}

/// A smoothed-aggregation hierarchy for one matrix (the finest matrix is not stored: it is
/// passed to [`Amg::apply`], as to the Krylov solver).
#[derive(Debug)]
pub struct Amg {
    levels: Vec<Level>,
    coarsest: Coarsest,
    /// Unknowns and stored entries per level, finest first.
    sizes: Vec<(usize, usize)>,
    cycle: Cycle,
    work: Mutex<Vec<LevelWork>>,
}

impl Clone for Amg {
    fn clone(&self) -> Self {
        Self {
            levels: self.levels.clone(),
            coarsest: self.coarsest.clone(),
            sizes: self.sizes.clone(),
            cycle: self.cycle,
            work: Mutex::new(Vec::new()),
        }
    }
}

#[derive(Debug, Clone, Default)]
struct LevelWork {
    smooth: Work,
    transfer: TransferWork,
    residual: Vec<f64>,
    coarse_b: Vec<f64>,
    coarse_x: Vec<f64>,
    /// The W-cycle's second coarse solve: what the first left, and its correction.
    coarse_r: Vec<f64>,
    coarse_dx: Vec<f64>,
}

fn inverse_diagonal(a: &Csr) -> Result<Vec<f64>> {
    (0..a.n())
        .map(|i| match a.get(i, i) {
            d if d != 0.0 && d.is_finite() => Ok(1.0 / d),
            d => Err(Error::Breakdown { row: i, pivot: d }),
        })
        .collect()
}

fn chebyshev(a: &Csr, params: &AmgParams) -> Result<Chebyshev> {
    let inv = inverse_diagonal(a)?;
    let rho = smoother::spectral_radius(a, &inv);
    Ok(Chebyshev::new(inv, rho, params.ratio, params.degree))
}

impl Amg {
    /// Builds the hierarchy of `a` (square, non-zero diagonal).
    pub fn new(a: &Csr, params: AmgParams) -> Result<Self> {
        let mut levels: Vec<Level> = Vec::new();
        let mut sizes = vec![(a.n(), a.nnz())];
        loop {
            let current = levels.last().map_or(a, |l| &l.coarse);
            let n = current.n();
            if n <= params.max_coarse || levels.len() + 1 >= params.max_levels {
                break;
            }
            let smoother = chebyshev(current, &params)?;
            let (of, count) =
                aggregation::aggregate(&aggregation::strength(current, params.strength));
            if count as f64 > STALLED * n as f64 || count == 0 {
                break;
            }
            let scale = params.omega / smoother.hi;
            let t = aggregation::tentative(&of, count);
            let p = aggregation::smoothed(current, &t, params.omega, smoother.hi);
            let r = product::transpose(&p, count);
            let coarse = product::galerkin(&r, current, &p);
            sizes.push((coarse.n(), coarse.nnz()));
            let transfer = match params.transfers {
                Transfers::Formed => Transfer::Aggregates(Aggregates::new(of, count, scale)),
                Transfers::Stored => Transfer::Stored { p, r },
            };
            levels.push(Level {
                smoother,
                transfer,
                coarse,
            });
        }
        let last = levels.last().map_or(a, |l| &l.coarse);
        let coarsest = if last.n() <= DIRECT_LIMIT {
            Coarsest::Direct(DenseLu::new(last)?)
        } else {
            Coarsest::Smoothed(chebyshev(last, &params)?)
        };
        Ok(Self {
            levels,
            coarsest,
            sizes,
            cycle: params.cycle,
            work: Mutex::new(Vec::new()),
        })
    }

    /// The hierarchy of `a^T` (`a_transposed`) from this one of `a`, without a new set-up:
    /// the same transfers (`R a^T P = (R a P)^T`), the same smoothers (`D^-1 a^T` has the
    /// spectrum of `D^-1 a`, and the same diagonal), each coarse matrix transposed and the
    /// coarsest factored again. For a nearly symmetric `a` (the corrected operators' pressure
    /// matrix and its adjoint, `time::compatibility`) the aggregates of `a` serve `a^T`.
    pub fn transposed(&self, a_transposed: &Csr) -> Result<Self> {
        let levels: Vec<Level> = self
            .levels
            .iter()
            .map(|l| Level {
                smoother: l.smoother.clone(),
                transfer: l.transfer.clone(),
                coarse: l.coarse.transpose(),
            })
            .collect();
        let last = levels.last().map_or(a_transposed, |l| &l.coarse);
        let coarsest = match &self.coarsest {
            Coarsest::Direct(_) => Coarsest::Direct(DenseLu::new(last)?),
            Coarsest::Smoothed(s) => Coarsest::Smoothed(s.clone()),
        };
        Ok(Self {
            levels,
            coarsest,
            sizes: self.sizes.clone(),
            cycle: self.cycle,
            work: Mutex::new(Vec::new()),
        })
    }

    /// Number of levels, the coarsest included.
    pub fn levels(&self) -> usize {
        self.sizes.len()
    }

    /// Unknowns and stored entries per level, finest first.
    pub fn sizes(&self) -> &[(usize, usize)] {
        &self.sizes
    }

    /// Stored entries of all levels over those of the finest (the operator complexity).
    pub fn operator_complexity(&self) -> f64 {
        let total: usize = self.sizes.iter().map(|s| s.1).sum();
        total as f64 / self.sizes[0].1.max(1) as f64
    }

    /// `z = M^-1 r`: one cycle on `a x = r` from `x = 0` (`a` the matrix of [`Amg::new`]).
    pub fn apply(&self, a: &Csr, r: &[f64], z: &mut [f64]) {
        let mut work = self.work.lock().unwrap_or_else(|e| e.into_inner());
        if work.len() != self.levels.len() + 1 {
            let n = |l: usize| self.sizes.get(l).map_or(0, |s| s.0);
            let implicit = |l: usize| self.levels.get(l).is_some_and(|v| v.transfer.implicit());
            *work = (0..self.sizes.len())
                .map(|l| level_work(n(l), n(l + 1), implicit(l)))
                .collect();
        }
        self.cycle(0, a, r, z, &mut work);
    }

    fn cycle(&self, l: usize, a: &Csr, b: &[f64], x: &mut [f64], work: &mut [LevelWork]) {
        let (here, below) = work.split_at_mut(1);
        let w = &mut here[0];
        let Some(level) = self.levels.get(l) else {
            return self.coarse_solve(a, b, x, &mut w.smooth);
        };
        x.iter_mut().for_each(|v| *v = 0.0);
        level.smoother.smooth(a, b, x, true, &mut w.smooth);
        a.mul_into(x, &mut w.residual);
        w.residual
            .iter_mut()
            .zip(b)
            .for_each(|(q, bi)| *q = bi - *q);
        let at = (a, level.smoother.inv_diag.as_slice());
        let transfer = &mut w.transfer;
        level
            .transfer
            .restrict(at, &w.residual, &mut w.coarse_b, transfer);
        self.cycle(l + 1, &level.coarse, &w.coarse_b, &mut w.coarse_x, below);
        // the W-cycle's second coarse solve (the coarsest level's solve is exact or smoothing)
        if self.cycle == Cycle::W && l + 1 < self.levels.len() {
            level.coarse.mul_into(&w.coarse_x, &mut w.coarse_r);
            let left = w.coarse_r.iter_mut().zip(&w.coarse_b);
            left.for_each(|(r, b)| *r = b - *r);
            self.cycle(l + 1, &level.coarse, &w.coarse_r, &mut w.coarse_dx, below);
            let x = w.coarse_x.iter_mut().zip(&w.coarse_dx);
            x.for_each(|(x, d)| *x += d);
        }
        level
            .transfer
            .prolong(at, &w.coarse_x, &mut w.residual, &mut w.transfer);
        x.iter_mut().zip(&w.residual).for_each(|(xi, c)| *xi += c);
        level.smoother.smooth(a, b, x, false, &mut w.smooth);
    }

    fn coarse_solve(&self, a: &Csr, b: &[f64], x: &mut [f64], work: &mut Work) {
        match &self.coarsest {
            Coarsest::Direct(lu) => lu.solve(b, x),
            Coarsest::Smoothed(s) => {
                x.iter_mut().for_each(|v| *v = 0.0);
                for sweep in 0..COARSE_SWEEPS {
                    s.smooth(a, b, x, sweep == 0, work);
                }
            }
        }
    }
}

fn level_work(n: usize, coarse: usize, implicit: bool) -> LevelWork {
    LevelWork {
        smooth: Work::new(n),
        transfer: TransferWork::new(n, implicit),
        residual: vec![0.0; n],
        coarse_b: vec![0.0; coarse],
        coarse_x: vec![0.0; coarse],
        coarse_r: vec![0.0; coarse],
        coarse_dx: vec![0.0; coarse],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::krylov::{Factor, Preconditioner};
    use crate::linalg::solve::SolveParams;

    /// The 5-point Laplacian on an `m x m` grid, Dirichlet (`shift = 0`) or with every boundary
    /// row's missing neighbours dropped (Neumann) and row 0 pinned.
    fn laplacian(m: usize, neumann: bool) -> Csr {
        let id = |i: usize, j: usize| (i + m * j) as u32;
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let mut row = Vec::new();
                // the neighbour's column, `None` past the boundary
                let mut link = |c: Option<u32>| {
                    if let Some(c) = c {
                        row.push((c, -1.0));
                    }
                    if c.is_some() || !neumann {
                        row.push((k as u32, 1.0));
                    }
                };
                link(i.checked_sub(1).map(|i| id(i, j)));
                link((i + 1 < m).then(|| id(i + 1, j)));
                link(j.checked_sub(1).map(|j| id(i, j)));
                link((j + 1 < m).then(|| id(i, j + 1)));
                row
            })
            .collect();
        let mut a = Csr::from_rows(rows);
        if neumann {
            a.add_to_diagonal(0, 1.0);
        }
        a
    }

    fn solve(a: &Csr, symmetric: bool) -> (usize, f64) {
        solve_transfers(a, symmetric, Transfers::Stored)
    }

    fn solve_transfers(a: &Csr, symmetric: bool, transfers: Transfers) -> (usize, f64) {
        let factor = Factor::with_transfers(a, symmetric, Preconditioner::Amg, transfers);
        solve_with(a, &factor.unwrap())
    }

    /// `rhs = A x_true` solved to 1e-10 with `factor`: the iterations and the largest error.
    fn solve_with(a: &Csr, factor: &Factor) -> (usize, f64) {
        let x_true: Vec<f64> = (0..a.n()).map(|i| (i as f64).sin() + 1.0).collect();
        let b = a.mul(&x_true);
        let mut x = vec![0.0; a.n()];
        let params = SolveParams {
            tolerance: 1e-10,
            max_iterations: 200,
        };
        let info = factor.solve(a, &b, &mut x, params).expect("converges");
        let err = x
            .iter()
            .zip(&x_true)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        (info.iterations, err)
    }

    /// Multigrid's defining property: the iteration count does not grow with the grid (IC(0)
    /// grows as `m`). Dirichlet and pinned Neumann Laplacians from 32^2 to 128^2 unknowns,
    /// with the transfers stored and formed in the cycle.
    #[test]
    fn iterations_do_not_grow_with_the_grid() {
        let cases = [false, true].map(|n| [Transfers::Stored, Transfers::Formed].map(|t| (n, t)));
        for (neumann, transfers) in cases.into_iter().flatten() {
            let its: Vec<usize> = [32, 64, 128]
                .iter()
                .map(|&m| {
                    let (its, err) = solve_transfers(&laplacian(m, neumann), true, transfers);
                    let cond = (m * m) as f64; // the error is at most cond(A) times the residual
                    assert!(err < 1e-10 * cond * 10.0, "m {m}: error {err}");
                    its
                })
                .collect();
            assert!(its[2] <= 25, "neumann {neumann}: {its:?}");
            assert!(its[2] * 2 <= its[0] * 3, "neumann {neumann}: {its:?} grows");
        }
    }

    /// PCG with the hierarchy of `a` and `cycle`.
    fn solve_cycle(a: &Csr, cycle: Cycle) -> (usize, f64) {
        let params = AmgParams {
            cycle,
            ..AmgParams::default()
        };
        let amg = Amg::new(a, params).unwrap();
        let factor = Factor::Multigrid {
            amg,
            symmetric: true,
        };
        solve_with(a, &factor)
    }

    /// The W-cycle's iterations stay flat as levels are added (within 1.2x from 64^2 to 512^2
    /// unknowns, three to five levels; the V-cycle's grow with each level whose coarse
    /// problem is solved less well: 9, 9, 10, 11 and 10, 10, 11, 11 measured), and it needs
    /// no more than the V-cycle (fewer at 512^2).
    #[test]
    fn w_cycle_iterations_stay_flat_as_levels_are_added() {
        for neumann in [false, true] {
            let mut its = Vec::new();
            for m in [64, 128, 256, 512] {
                let a = laplacian(m, neumann);
                let (w, err) = solve_cycle(&a, Cycle::W);
                let (v, _) = solve_cycle(&a, Cycle::V);
                assert!(err < 1e-10 * (m * m) as f64 * 10.0, "m {m}: error {err}");
                assert!(w <= v, "m {m}, neumann {neumann}: W {w} against V {v}");
                if m == 512 {
                    assert!(w < v, "m {m}, neumann {neumann}: W {w} against V {v}");
                }
                its.push(w);
            }
            let most = its.iter().copied().max().unwrap_or(0);
            assert!(most * 5 <= its[0] * 6, "neumann {neumann}: {its:?} grows");
        }
    }

    /// The W-cycle is a symmetric preconditioner for a symmetric matrix (symmetric
    /// smoothing around each of its two coarse solves), as PCG needs: `s . B r = r . B s`.
    #[test]
    fn the_w_cycle_is_symmetric() {
        for transfers in [Transfers::Stored, Transfers::Formed] {
            w_cycle_is_symmetric(transfers);
        }
    }

    fn w_cycle_is_symmetric(transfers: Transfers) {
        let a = laplacian(96, true);
        let params = AmgParams {
            transfers,
            ..AmgParams::default()
        };
        let amg = Amg::new(&a, params).unwrap();
        assert!(amg.levels() >= 3, "{:?}", amg.sizes());
        let n = a.n();
        let r: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
        let s: Vec<f64> = (0..n).map(|i| (0.11 * i as f64 + 1.0).cos()).collect();
        let (mut br, mut bs) = (vec![0.0; n], vec![0.0; n]);
        amg.apply(&a, &r, &mut br);
        amg.apply(&a, &s, &mut bs);
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let (left, right) = (dot(&s, &br), dot(&r, &bs));
        assert!(
            (left - right).abs() <= 1e-12 * right.abs(),
            "{left} against {right}"
        );
    }

    /// The hierarchy coarsens to the direct solve and its coarse matrices stay sparse.
    #[test]
    fn the_hierarchy_coarsens_geometrically() {
        let a = laplacian(64, false);
        let amg = Amg::new(&a, AmgParams::default()).unwrap();
        let sizes = amg.sizes();
        assert!(sizes.last().unwrap().0 <= AmgParams::default().max_coarse);
        for w in sizes.windows(2) {
            assert!(w[1].0 * 4 <= w[0].0, "{sizes:?}");
        }
        assert!(amg.operator_complexity() < 1.6, "{sizes:?}");
    }

    /// Upwind convection-diffusion on an `m x m` grid: not symmetric.
    fn upwind(m: usize) -> Csr {
        let mut a = laplacian(m, false);
        for i in 0..a.n() {
            let (start, end) = (a.offsets[i], a.offsets[i + 1]);
            for p in start..end {
                if a.cols[p] as usize + 1 == i {
                    a.vals[p] -= 0.5; // upwind in x
                }
            }
            a.add_to_diagonal(i, 0.5);
        }
        a
    }

    /// A non-symmetric matrix (upwind convection-diffusion) through BiCGSTAB with the V-cycle.
    #[test]
    fn a_non_symmetric_system_is_solved_through_bicgstab() {
        let a = upwind(48);
        assert!(a.asymmetry() > 0.1);
        let (its, err) = solve(&a, false);
        assert!(its < 40 && err < 1e-6, "{its} iterations, error {err}");
    }

    /// The transposed hierarchy's V-cycle is the transpose of the V-cycle, `B(A^T) = B(A)^T`
    /// (the same transfers and smoother polynomials, `D^-1 p(A D^-1) = p(D^-1 A) D^-1`, and the
    /// coarsest solve of `A_c^T`): `s . B(A^T) r = r . B(A) s` for any `r`, `s`, to rounding.
    #[test]
    fn the_transposed_hierarchy_is_the_transposed_v_cycle() {
        let a = upwind(64);
        let a_t = a.transpose();
        let amg = Amg::new(&a, AmgParams::default()).unwrap();
        assert!(amg.levels() >= 2, "{:?}", amg.sizes());
        let amg_t = amg.transposed(&a_t).unwrap();
        let n = a.n();
        let r: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
        let s: Vec<f64> = (0..n).map(|i| (0.11 * i as f64 + 1.0).cos()).collect();
        let (mut bs, mut bt_r) = (vec![0.0; n], vec![0.0; n]);
        amg.apply(&a, &s, &mut bs);
        amg_t.apply(&a_t, &r, &mut bt_r);
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let (left, right) = (dot(&s, &bt_r), dot(&r, &bs));
        assert!(
            (left - right).abs() <= 1e-12 * right.abs(),
            "{left} against {right}"
        );
        // and the V-cycle of A is not symmetric, so the check has something to see
        let mut br = vec![0.0; n];
        amg.apply(&a, &r, &mut br);
        assert!((dot(&s, &br) - right).abs() > 1e-6 * right.abs());
    }
}
