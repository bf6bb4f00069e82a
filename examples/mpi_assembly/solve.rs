//! The pressure solve distributed against the serial one.
//!
//! Both systems are the same matrix `A` (bit for bit, `main.rs`) with right sides made
//! compatible on each side (`b_P`, `b_1`: equal to rounding) and solved to a relative
//! residual of 1e-12. Then `x_P - x_1 = A^-1 ((b_P - r_P) - (b_1 - r_1))` and
//! `|x_1| >= (|b_1| - |r_1|) / |A|`, so
//! `|x_P - x_1| / |x_1| <= kappa_2(A) (|r_P| + |r_1| + |b_P - b_1|) / (|b_1| - |r_1|)`,
//! with the true residuals `r = b - A x` and `kappa_2` from the largest and smallest singular
//! values (power and inverse iteration on `A^T A`, dense LU: the cases are small). The left
//! null vector's transposed solve is bounded the same way.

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

/// The serial rule of `time::compatibility`: the mean removed when the pinned matrix's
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

/// `kappa_2(a)`: `sqrt` of the largest eigenvalue of `a^T a` by power iteration and of the
/// smallest by inverse iteration (two dense LU solves per step).
fn condition_number(a: &Csr) -> isph::Result<f64> {
    let at = a.transpose();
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
    let (lu, lut) = (DenseLu::new(a)?, DenseLu::new(&at)?);
    let inverse = rayleigh(&|v| {
        let (mut w, mut z) = (vec![0.0; v.len()], vec![0.0; v.len()]);
        lut.solve(v, &mut w);
        lu.solve(&w, &mut z);
        z
    });
    Ok((largest * inverse).sqrt())
}

/// `|x_P - x_1| / |x_1|` and its bound (module comment) for `a x = b` solved both ways.
fn difference_and_bound(a: &Csr, kappa: f64, x: [&[f64]; 2], b: [&[f64]; 2]) -> (f64, f64) {
    let r = [0, 1].map(|k| norm(&minus(b[k], &a.mul(x[k]))));
    let db = norm(&minus(b[0], b[1]));
    let difference = norm(&minus(x[0], x[1])) / norm(x[1]);
    (difference, kappa * (r[0] + r[1] + db) / (norm(b[1]) - r[1]))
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
    let kappa = condition_number(&p.serial)?;
    let (mut left, mut null_detail) = (None, String::from("no pin"));
    if p.singular {
        let serial_null = serial_compatible(&p.serial, &mut b1)?;
        let null = NullSolve {
            threshold: SYMMETRIC,
            method: Method::Gmres,
            params: params(),
        };
        let compatible = make_compatible(hypre, checks.comm, nb, &p.rows, 0, &mut bp, null)?;
        null_detail = match (&compatible, serial_null) {
            (Compatible::Mean, None) => "mean removed".into(),
            (Compatible::LeftNull { l, outcome, .. }, Some((l1, rhs))) => {
                let lp = gather(checks, nb.n(), lo, l);
                // l = 1 + d: the transposed system's solutions are d
                let dp: Vec<f64> = lp.iter().map(|v| v - 1.0).collect();
                let d1: Vec<f64> = l1.iter().map(|v| v - 1.0).collect();
                let at = p.serial.transpose();
                let (diff, bound) = difference_and_bound(&at, kappa, [&dp, &d1], [&rhs, &rhs]);
                let its = outcome.as_ref().map_or(0, |i| i.iterations);
                left = Some(diff <= bound);
                format!("left null vector ({its} its): d differs {diff:.1e} <= {bound:.1e}")
            }
            _ => {
                left = Some(false);
                "the two sides disagree on the left null vector".into()
            }
        };
    }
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
    let (diff, bound) = difference_and_bound(&p.serial, kappa, [&xp, &x1], [&bp, &b1]);
    let ok = s.is_ok() && outcome.is_ok() && diff <= bound && left.unwrap_or(true);
    let its = |o: &isph::linalg::hypre::SolveOutcome| o.as_ref().map_or(0, |i| i.iterations);
    let detail = format!(
        "{}: {null_detail}; {method} {} its, serial {} its; kappa_2 {kappa:.2e}; \
         phi differs {diff:.1e} <= {bound:.1e}",
        case.name,
        its(&outcome),
        its(&s)
    );
    checks.check("pressure solve = serial to the bound", ok, &detail);
    Ok(())
}
