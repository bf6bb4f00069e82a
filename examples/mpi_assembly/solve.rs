//! The pressure solve distributed against the serial one.
//!
//! Both systems are the same pinned matrix `A` (bit for bit, or within each row's slack
//! `s_g` with marker tangents, `main.rs`) with right sides made compatible on each side
//! (`b_P`, `b_1`) and solved to a relative residual of 1e-12. Every quantity that a check
//! compares is bounded a priori, from the tolerance, the slacks and the rounding unit `u`,
//! never from the difference it bounds:
//! - each side's true residual against the serial matrix, `|b - A x| <= rho = tol |b| +
//!   (E_A + m u |A|_F) (|x| + s) + m u |b|`, with `E_A = sqrt(sum_g m_g s_g^2)` (the rows'
//!   difference), `m` the most entries of a row or column, and `s = sqrt(n)` for the left
//!   null vector's solve (its right side `-(A^T 1 - e_0)` is a product with `1`), else 0;
//! - the right sides, `|b_P - b_1| <= beta = E_b + (delta + 2 (2n + 3) u) |b_raw|`, with
//!   `E_b = sqrt(sum_g s_g^2)` (the shifts' difference), the rounding of the mean or of the
//!   component along `l` on either side, and `delta = |l_P - l_1| / |l_1|` bounded by the
//!   left null vector's own check (`|P_l - P_l'| <= |l - l'| / |l|`), 0 for the mean;
//! - then `x_P - x_1 = A^-1 ((b_P - r_P) - (b_1 - r_1))`, so
//!   `|x_P - x_1| <= (rho_P + rho_1 + beta) / sigma_min(A)`, with `sigma_min` and
//!   `kappa_2` by power and inverse iteration on `A^T A` (dense LU: the cases are small).
//!
//! A wrong distributed matrix leaves `x_P` a solution of another system, whose residual
//! against the serial matrix is far above `rho`.

use super::{Case, Checks, Pressure};
use isph::linalg::amg::dense::DenseLu;
use isph::linalg::csr::Csr;
use isph::linalg::hypre::{DistributedMatrix, Hypre};
use isph::linalg::krylov::{Factor, Preconditioner};
use isph::linalg::solve::{Method, SolveParams};
use isph::parallel::comm;
use isph::parallel::compatibility::{make_compatible, Compatible, NullSolve};
use isph::sph::neighbourhood::Operators;

/// The solves' tolerance (relative residual).
const TOLERANCE: f64 = 1e-12;
/// `time::linear_solves::SYMMETRIC`: columns summing to this fraction of the largest entry
/// count as zero, and matrices this asymmetric as symmetric.
const SYMMETRIC: f64 = 1e-12;
/// Power and inverse iterations for the singular values.
const ITERATIONS: usize = 60;

fn params() -> SolveParams {
    SolveParams {
        tolerance: TOLERANCE,
        max_iterations: 1000,
    }
}

/// A smooth source over the domain, the same function of position on every rank.
fn source(case: &Case, x: isph::geometry::vec2::Vec2) -> f64 {
    let d = &case.model.domain;
    let tau = 2.0 * std::f64::consts::PI;
    let (u, v) = ((x.x - d.lo.x) / d.length(0), (x.y - d.lo.y) / d.length(1));
    (tau * u).sin() * (tau * v).cos() + 0.5 * u - 0.25 * v * v
}

/// The rule of `time::compatibility` for a pin of 1 (this example's matrices): the mean
/// removed when the pinned matrix's
/// columns sum to zero (`A^T 1 = e_0`), else the component along `l = 1 + d`,
/// `pinned^T d = -(pinned^T 1 - e_0)`, by ILU(0)-BiCGSTAB. Returns `l` and the solve's right
/// side.
fn serial_compatible(pinned: &Csr, b: &mut [f64]) -> isph::Result<Option<(Vec<f64>, Vec<f64>)>> {
    let mut defect = pinned.column_sums();
    defect[0] -= 1.0;
    let largest = defect.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if largest <= SYMMETRIC * pinned.max_abs() {
        let mean = b.iter().sum::<f64>() / b.len() as f64;
        b.iter_mut().for_each(|x| *x -= mean);
        return Ok(None);
    }
    let rhs: Vec<f64> = defect.iter().map(|v| -v).collect();
    let at = pinned.transpose();
    let mut d = vec![0.0; rhs.len()];
    let solved = Factor::new(&at, false, Preconditioner::Ic0)?.solve(&at, &rhs, &mut d, params());
    solved.map_err(|e| isph::Error::Distributed {
        message: format!("serial left null vector: {e}"),
    })?;
    let l: Vec<f64> = d.iter().map(|v| 1.0 + v).collect();
    let c = dot(&l, b) / dot(&l, &l);
    b.iter_mut().zip(&l).for_each(|(x, li)| *x -= c * li);
    Ok(Some((l, rhs)))
}

/// This rank's entries `lo..` of a global vector of `n`, on every rank.
fn gather(checks: &Checks, n: usize, lo: usize, mine: &[f64]) -> Vec<f64> {
    let mut full = vec![0.0; n];
    full[lo..lo + mine.len()].copy_from_slice(mine);
    comm::sum_each(checks.comm, &full)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

fn minus(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// `(sigma_max, sigma_min)` of `a`: `sqrt` of the largest eigenvalue of `a^T a` by power
/// iteration and of the smallest by inverse iteration (two dense LU solves per step).
fn singular_values(a: &Csr, at: &Csr) -> isph::Result<(f64, f64)> {
    let start: Vec<f64> = (0..a.n()).map(|i| 1.0 + (0.7 * i as f64).sin()).collect();
    let rayleigh = |step: &dyn Fn(&[f64]) -> Vec<f64>| {
        let mut v = start.clone();
        let mut ratio = 0.0;
        for _ in 0..ITERATIONS {
            let z = step(&v);
            ratio = norm(&z) / norm(&v);
            let s = 1.0 / norm(&z);
            v = z.iter().map(|x| x * s).collect();
        }
        ratio
    };
    let largest = rayleigh(&|v| at.mul(&a.mul(v)));
    let (lu, lut) = (DenseLu::new(a)?, DenseLu::new(at)?);
    let inverse = rayleigh(&|v| {
        let (mut w, mut z) = (vec![0.0; v.len()], vec![0.0; v.len()]);
        lut.solve(v, &mut w);
        lu.solve(&w, &mut z);
        z
    });
    Ok((largest.sqrt(), 1.0 / inverse.sqrt()))
}

/// The sizes the solves are bounded by (module comment).
struct Bounds {
    sigma_min: f64,
    kappa: f64,
    /// `|A|_F`, `m` (the most entries of a row or column), `E_A`, `E_b`.
    frobenius: f64,
    most: f64,
    rows_differ: f64,
    shifts_differ: f64,
}

impl Bounds {
    fn new(a: &Csr, at: &Csr, slacks: &[f64]) -> isph::Result<Self> {
        let (largest, sigma_min) = singular_values(a, at)?;
        let entries = |m: &Csr| (0..m.n()).map(|i| m.row(i).0.len()).max().unwrap_or(0);
        let rows_differ: f64 = (slacks.iter().enumerate())
            .map(|(g, s)| a.row(g).0.len() as f64 * s * s)
            .sum();
        Ok(Self {
            sigma_min,
            kappa: largest / sigma_min,
            frobenius: norm(&a.vals),
            most: entries(a).max(entries(at)) as f64,
            rows_differ: rows_differ.sqrt(),
            shifts_differ: norm(slacks),
        })
    }

    /// `rho`: the most `|b - A x|` of a solution `x` to the tolerance on either side.
    fn residual(&self, x: &[f64], b: &[f64], s: f64) -> f64 {
        let u = f64::EPSILON / 2.0;
        let product = self.rows_differ + self.most * u * self.frobenius;
        TOLERANCE * norm(b) + product * (norm(x) + s) + self.most * u * norm(b)
    }

    /// `beta`: the most `|b_P - b_1|` of right sides made compatible from `b_raw` (`n`
    /// entries) along left null vectors `delta` apart.
    fn right_sides(&self, b_raw: &[f64], delta: f64) -> f64 {
        let u = f64::EPSILON / 2.0;
        let n = b_raw.len() as f64;
        self.shifts_differ + (delta + 2.0 * (2.0 * n + 3.0) * u) * norm(b_raw)
    }
}

/// `a x = b` solved both ways (`[P, 1]`): whether both true residuals are within `rho` and
/// the right sides within `beta`; `|x_P - x_1| / |x_1|` and its bound.
struct Agreement {
    ok: bool,
    difference: f64,
    bound: f64,
}

fn agreement(
    bounds: &Bounds,
    a: &Csr,
    x: [&[f64]; 2],
    b: [&[f64]; 2],
    beta: f64,
    s: f64,
) -> Agreement {
    let rho = [0, 1].map(|k| bounds.residual(x[k], b[k], s));
    let within = (0..2).all(|k| norm(&minus(b[k], &a.mul(x[k]))) <= rho[k]);
    let scale = norm(x[1]);
    let difference = norm(&minus(x[0], x[1])) / scale;
    let bound = (rho[0] + rho[1] + beta) / bounds.sigma_min / scale;
    let sides = norm(&minus(b[0], b[1])) <= beta;
    Agreement {
        ok: within && sides && difference <= bound,
        difference,
        bound,
    }
}

/// The right sides made compatible on both sides (this rank's entries of `b_P`, all of
/// `b_1`), against each other: whether the left null vectors agree (`None` without one),
/// the bound `delta` on `|l_P - l_1| / |l_1|`, and what was done.
struct Compatibility {
    left: Option<bool>,
    delta: f64,
    detail: String,
}

fn compare_compatible(
    checks: &Checks,
    hypre: &Hypre,
    case: &Case,
    p: &Pressure,
    bounds: &Bounds,
    [bp, b1]: [&mut [f64]; 2],
) -> isph::Result<Compatibility> {
    let nb = &case.numbering;
    let serial_null = serial_compatible(&p.serial, b1)?;
    let null = NullSolve {
        threshold: SYMMETRIC,
        method: Method::Gmres,
        params: params(),
    };
    let compatible = make_compatible(hypre, checks.comm, nb, &p.rows, (0, 1.0), bp, null)?;
    let (left, delta, detail) = match (&compatible, serial_null) {
        (Compatible::Mean, None) => (None, 0.0, "mean removed".into()),
        (Compatible::LeftNull { l, outcome, .. }, Some((l1, rhs))) => {
            let lp = gather(checks, nb.n(), nb.lo(), l);
            // l = 1 + d: the transposed system's solutions are d
            let dp: Vec<f64> = lp.iter().map(|v| v - 1.0).collect();
            let d1: Vec<f64> = l1.iter().map(|v| v - 1.0).collect();
            let at = p.serial.transpose();
            let s = (nb.n() as f64).sqrt();
            let d = agreement(bounds, &at, [&dp, &d1], [&rhs, &rhs], 0.0, s);
            let its = outcome.as_ref().map_or(0, |i| i.iterations);
            let detail = format!(
                "left null vector ({its} its): d differs {:.1e} <= {:.1e}",
                d.difference, d.bound
            );
            (Some(d.ok), d.bound * norm(&d1) / norm(&l1), detail)
        }
        _ => (
            Some(false),
            0.0,
            "the two sides disagree on the left null vector".into(),
        ),
    };
    Ok(Compatibility {
        left,
        delta,
        detail,
    })
}

/// The compatible right side and the solve on P ranks against one.
pub fn compare_solves(
    checks: &mut Checks,
    hypre: &Hypre,
    case: &Case,
    p: Pressure,
) -> isph::Result<()> {
    let (nb, lo) = (&case.numbering, case.numbering.lo());
    let serial_pos = &case.serial.pos;
    let mut b1: Vec<f64> = (serial_pos.iter().zip(&p.serial_shift))
        .map(|(&x, s)| source(case, x) + s)
        .collect();
    let mut bp: Vec<f64> = (case.mine.pos[..nb.owned()].iter().zip(&p.shift))
        .map(|(&x, s)| source(case, x) + s)
        .collect();
    let b_raw = b1.clone();
    let bounds = Bounds::new(&p.serial, &p.serial.transpose(), &p.slacks)?;
    let c = match p.singular {
        true => compare_compatible(checks, hypre, case, &p, &bounds, [&mut bp, &mut b1])?,
        false => Compatibility {
            left: None,
            delta: 0.0,
            detail: "no pin".into(),
        },
    };
    let symmetric = case.model.params.operators != Operators::Corrected && p.asymmetry <= SYMMETRIC;
    let mut x1 = vec![0.0; b1.len()];
    let serial = Factor::new(&p.serial, symmetric, Preconditioner::Ic0)?;
    let s = serial.solve(&p.serial, &b1, &mut x1, params());
    let method = if symmetric {
        Method::Pcg
    } else {
        Method::Gmres
    };
    let matrix = DistributedMatrix::assemble(hypre, checks.comm, &p.rows)?;
    let mut xp = vec![0.0; bp.len()];
    let outcome = matrix.solve(method, &bp, &mut xp, params())?;
    let (xp, bp) = (
        gather(checks, nb.n(), lo, &xp),
        gather(checks, nb.n(), lo, &bp),
    );
    let beta = bounds.right_sides(&b_raw, c.delta);
    let phi = agreement(&bounds, &p.serial, [&xp, &x1], [&bp, &b1], beta, 0.0);
    let ok = s.is_ok() && outcome.is_ok() && phi.ok && c.left.unwrap_or(true);
    let its = |o: &isph::linalg::hypre::SolveOutcome| o.as_ref().map_or(0, |i| i.iterations);
    let detail = format!(
        "{}: {}; {method} {} its, serial {} its; kappa_2 {:.2e}; phi differs {:.1e} <= {:.1e}",
        case.name,
        c.detail,
        its(&outcome),
        its(&s),
        bounds.kappa,
        phi.difference,
        phi.bound
    );
    checks.check("pressure solve = serial to the bound", ok, &detail);
    Ok(())
}
