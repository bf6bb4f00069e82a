//! The pressure-stabilised projection (`time.pressure_stabilization`, docs/eulerian.md
//! (S.1)-(S.3)): (5.2) made to leave the divergence `[div u^{n+1}] = C ([lap p] - [div grad p])`
//! at `t^{n+1}`, `C = alpha dx^2`, instead of PMII's `dt ([lap] - [div grad]) phi`, which
//! vanishes at a steady state and leaves the collocated pressure's odd-even modes free to drift
//! by a fixed amount per step (the steady state and the periodic flows then depend on `dt`).
//! The difference of the two Laplacians vanishes to `O(h^2)` on a smooth pressure and is
//! the full Laplacian on an odd-even one: the momentum interpolation of Rhie & Chow (AIAA J. 21,
//! 1983), whose coefficient here does not depend on `dt`.

use crate::boundary::conditions::{FieldSet, VelocityMap};
use crate::boundary::images::ImageValues;
use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::linalg::csr::Csr;
use crate::linalg::gmres;
use crate::linalg::krylov::Factor;
use crate::linalg::solve::{SolveError, SolveInfo, SolveParams};
use crate::sph::neighbourhood::Neighbourhood;
use crate::time::compatibility::{pin_row, pin_value};
use crate::time::linear_solves::SYMMETRIC;
use crate::time::model::Model;
use crate::time::preconditioners::{KeptFactor, SolveEffort, System};
use crate::time::projection::Projection;
use crate::timings::Phase;

/// Restart length of the stabilised solve's GMRES.
const RESTART: usize = 40;

/// The smallest `kappa` of (S.3): below it the increment's odd-even modes, `kappa [lap]` of the
/// operator, are amplified by `1 / kappa` (measured on cases/channel_pulsating.toml at Re = 1:
/// `kappa = 0.06` ends with 33% velocity error, against 2.2% at `kappa = 1`).
const STABLE_KAPPA: f64 = 1.0;

impl Projection<'_> {
    /// (S.1): `C ([lap q] - [div grad q])`, the part without `phi` of the divergence the
    /// projection leaves, `C ([lap] - [div grad]) (q + (3/2) Re phi)`. `[lap]` is the pressure
    /// matrix of (5.2) (assembled here, pinned in row 0 when the problem is singular, and kept
    /// for it), `grad q` on the projection's configuration.
    pub(super) fn stabilization_divergence(
        &mut self,
        (q, grad_q): (&[f64], &[Vec2]),
        vals: &ImageValues,
    ) -> Vec<f64> {
        let m = self.model;
        let singular = Neighbourhood::phi_is_singular(&m.boundaries);
        let pin = |a: &mut Csr| {
            if singular {
                pin_row(a, 0);
            }
        };
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        let (matrix, shift) = self.system(System::Pressure, vals, 0.0, 2.0, coefficients, pin);
        let conf = self.conf;
        let s = self.timings.time(Phase::Assembly, || {
            let maps = homogeneous_maps(m, conf);
            stabilizer(m, conf, (&matrix, singular), &maps, (q, grad_q))
        });
        self.pressure_matrix = Some((matrix, shift));
        s
    }

    /// (S.2)-(S.3): (5.2) with the source `[div u*] - C ([lap q] - [div grad q])` in `rhs`
    /// (`-source / dt` plus the images' shift) and the operator `D G + kappa ([lap] - D G)`,
    /// `kappa = max(3 Re C / (2 dt), 1)`: the divergence left is then
    /// `C ([lap] - [div grad]) (q + (3/2) Re phi)`, the stabilisation at `t^{n+1}` (`q` is
    /// `p^{n-1/2}`, `Re phi` its change over one step), where the step is below
    /// `3 Re C / 2`; above it, `kappa = 1`, PMII's own matrix, whose increment keeps its `dt`
    /// ([`STABLE_KAPPA`]).
    pub(super) fn stabilized_potential(
        &mut self,
        matrix: &Csr,
        rhs: &[f64],
        phi: &mut [f64],
        vals: &ImageValues,
        singular: bool,
    ) -> Result<()> {
        let kappa = self.stabilization_kappa();
        self.stabilized_solve(matrix, rhs, phi, (kappa, singular), vals)
    }

    /// `kappa` of (S.2), `max(3 Re C / (2 dt), 1)` (`1` when the stabilisation is off).
    pub(super) fn stabilization_kappa(&self) -> f64 {
        let m = self.model;
        let c = m.params.pressure_stabilization.unwrap_or(0.0);
        (1.5 * m.re * c / self.dt).max(STABLE_KAPPA)
    }

    /// (S.3): `[kappa A - (1 - kappa) D G] phi = rhs` (`A = -[lap]`) by GMRES, matrix-free (products by `A`,
    /// `G` with `phi`'s images and `D`), right-preconditioned by `A`'s factor (the pressure
    /// system's, kept across steps): `A^-1` of the operator is `I` on smooth fields, where
    /// `D G = [lap]`, and `kappa I` on odd-even ones, where `D G` vanishes. `singular` (closed
    /// and periodic domains, `a` pinned in row 0): the bordered system of (S.4).
    fn stabilized_solve(
        &mut self,
        a: &Csr,
        rhs: &[f64],
        phi: &mut [f64],
        (kappa, singular): (f64, bool),
        vals: &ImageValues,
    ) -> Result<()> {
        let kept = match self.factors.take(System::Pressure) {
            Some(k) => k,
            None => {
                let symmetric = a.relative_asymmetry() <= SYMMETRIC;
                let kind = self.model.params.pressure_preconditioner;
                let transfers = self.model.params.amg_transfers;
                let factor = self.timings.time(Phase::Setup, || {
                    Factor::with_transfers(a, symmetric, kind, transfers)
                })?;
                self.stats.preconditioner_builds += 1;
                KeptFactor {
                    factor,
                    first_rate: None,
                }
            }
        };
        let (m, conf) = (self.model, self.conf);
        // once per solve, not per iteration
        let maps = homogeneous_maps(m, conf);
        let operator = |x: &[f64], y: &mut [f64]| {
            a.mul_into(x, y);
            let g = conf.gradient(m.params.operators, conf.extend(x, vals));
            let dg = div_through_maps(m, conf, &maps, &g);
            for (yi, d) in y.iter_mut().zip(dg) {
                *yi = kappa * *yi - (1.0 - kappa) * d;
            }
        };
        let params = SolveParams {
            tolerance: self.model.params.linear_solve.tolerance,
            max_iterations: self.model.params.linear_solve.max_iterations,
        };
        // the starting residual, for a hierarchy's rebuild rule (the other factors are not kept)
        let multigrid = matches!(kept.factor, Factor::Multigrid { .. });
        let start = if !multigrid {
            f64::NAN
        } else {
            let mut y = vec![0.0; phi.len()];
            operator(phi, &mut y);
            let r2: f64 = rhs.iter().zip(&y).map(|(b, v)| (b - v) * (b - v)).sum();
            let b2: f64 = rhs.iter().map(|b| b * b).sum();
            (r2 / b2).sqrt()
        };
        let solved = self.timings.time(Phase::PressureSolve, || {
            let pre = |r: &[f64], z: &mut [f64]| kept.factor.apply(a, r, z);
            match singular {
                false => gmres::solve_operator(operator, pre, rhs, phi, params, RESTART),
                true => bordered_solve(operator, pre, (rhs, phi), params, kappa * pin_value(a, 0)),
            }
        });
        let info = solved.map_err(|e| Error::SolverDiverged {
            step: self.step,
            system: "stabilised pressure".into(),
            iterations: e.info.iterations,
            residual: e.info.residual,
            tolerance: params.tolerance,
            reason: format!("{} stopped: {}", e.method, e.reason),
        })?;
        let effort = SolveEffort {
            iterations: info.iterations,
            reduction: (start / info.residual).ln(),
        };
        self.factors.put_back(System::Pressure, kept, effort);
        self.stats.pressure_iterations += info.iterations;
        self.stats.pressure_solves += 1;
        self.stats.max_residual = self.stats.max_residual.max(info.residual);
        crate::time::projection::check_finite(self.step, "phi", 1, phi.iter().copied())
    }
}

/// (S.4): the singular stabilised problem of closed and periodic domains, whose operator `M`
/// (`operator`, with row 0 of `A` pinned: `A + s e_0 e_0^T`, `pinned` the pin it holds) has
/// the constants for null vector
/// and a left null vector that is not known, solved as the bordered system
///
/// ```text
///     [ M  1 ] [phi]   [rhs]
///     [ e0 0 ] [ c ] = [ 0 ]
/// ```
///
/// `c` takes the right side's incompatible part as a uniform source (the divergence the
/// projection leaves gains the constant `c dt`), and `phi_0 = 0`. Preconditioned by the
/// bordered form of `A`: `c` the mean of the residual, `phi` from `A`'s pinned factor `pre`,
/// shifted to `phi_0` (`kappa A` on the odd-even modes is left to GMRES, as without border).
fn bordered_solve(
    operator: impl Fn(&[f64], &mut [f64]),
    pre: impl Fn(&[f64], &mut [f64]),
    (rhs, phi): (&[f64], &mut [f64]),
    params: SolveParams,
    pinned: f64,
) -> std::result::Result<SolveInfo, SolveError> {
    let n = rhs.len();
    let unpin = |x: &[f64], y: &mut [f64]| {
        operator(&x[..n], &mut y[..n]);
        // the pinned row back to A's own (`pinned`: the pin in the operator), and the border
        y[0] -= pinned * x[0];
        y[..n].iter_mut().for_each(|v| *v += x[n]);
        y[n] = x[0];
    };
    let bordered_pre = |r: &[f64], z: &mut [f64]| {
        let c = r[..n].iter().sum::<f64>() / n as f64;
        let shifted: Vec<f64> = r[..n].iter().map(|v| v - c).collect();
        pre(&shifted, &mut z[..n]);
        let lift = r[n] - z[0];
        z[..n].iter_mut().for_each(|v| *v += lift);
        z[n] = c;
    };
    let mut b = rhs.to_vec();
    b.push(0.0);
    let mut x = phi.to_vec();
    x.push(0.0);
    let shift = x[0];
    x[..n].iter_mut().for_each(|v| *v -= shift);
    let info = gmres::solve_operator(unpin, bordered_pre, &b, &mut x, params, RESTART)?;
    phi.copy_from_slice(&x[..n]);
    Ok(info)
}

/// `C ([lap p] - [div grad p])` with `grad_p` its gradient and `a` the pressure matrix
/// `-[lap]` (pinned in row 0 when `singular`: the pin taken out).
fn stabilizer(
    m: &Model,
    conf: &Neighbourhood,
    (a, singular): (&Csr, bool),
    maps: &[VelocityMap],
    (p, grad_p): (&[f64], &[Vec2]),
) -> Vec<f64> {
    let c = m
        .params
        .pressure_stabilization
        .expect("called with the stabilisation on");
    let mut minus_lap = a.mul(p);
    if singular {
        minus_lap[0] -= pin_value(a, 0) * p[0];
    }
    let div_grad = div_through_maps(m, conf, maps, grad_p);
    let lap = minus_lap.iter().zip(&div_grad);
    lap.map(|(a_p, dg)| c * (-a_p - dg)).collect()
}

/// The maps whose linear parts give a field that vanishes at the walls (`grad q`, `grad phi`)
/// its images: those of `u*` (the offsets are dropped).
fn homogeneous_maps(m: &Model, conf: &Neighbourhood) -> Vec<VelocityMap> {
    conf.velocity_maps(&m.boundaries, FieldSet::Intermediate(0.0), |_, _| {
        Vec2::ZERO
    })
}

/// `[div g]` on `conf` with the images of `g` through the linear parts of `maps`, as (A.6)
/// and (S.1) take it.
pub(crate) fn div_through_maps(
    m: &Model,
    conf: &Neighbourhood,
    maps: &[VelocityMap],
    g: &[Vec2],
) -> Vec<f64> {
    let [vx, vy] = conf.homogeneous_velocity_values(maps, g);
    let gx: Vec<f64> = g.iter().map(|g| g.x).collect();
    let gy: Vec<f64> = g.iter().map(|g| g.y).collect();
    let ops = m.params.operators;
    conf.divergence(ops, conf.extend(&gx, &vx), conf.extend(&gy, &vy))
}
