//! The linear systems of a case's first step, exported and solved with each preconditioner:
//! `isph matrices` (Matrix Market files for pyamg, `scripts/pyamg_compare.py`).

use crate::boundary::conditions::FieldSet;
use crate::error::Result;
use crate::geometry::vec2::Vec2;
use crate::linalg::csr::Csr;
use crate::linalg::krylov::{Factor, Preconditioner};
use crate::linalg::solve::SolveParams;
use crate::sph::neighbourhood::Neighbourhood;
use crate::sph::particles::Particles;
use crate::time::model::Model;
use std::time::Instant;

/// One system: its name and matrix.
#[derive(Debug, Clone)]
pub struct System {
    /// `viscous_x` (eq. 5.1, first component) or `pressure` (eq. 5.2 with its pinned entry).
    pub name: &'static str,
    /// The matrix.
    pub matrix: Csr,
}

/// The matrices of (5.1) (x component) and (5.2) on the initial configuration, as the first
/// outer iteration assembles them (`grad phi^0 = 0`; the pinned entry when `phi` is singular).
pub fn first_systems(model: &Model, particles: &Particles) -> Vec<System> {
    let conf = Neighbourhood::new(
        particles.pos.clone(),
        &model.domain,
        &model.boundaries,
        &model.images,
        &model.kernel,
        particles.volume,
    );
    let c = conf.laplacian_coefficients(model.params.operators);
    let zero = |_: usize, _: usize| Vec2::default();
    let vals = conf.velocity_values(&model.boundaries, FieldSet::Intermediate(0.0), 0, zero);
    let coef = model.params.dt / model.re;
    let viscous = conf.pattern().assemble(&conf.list, &vals, 1.0, coef, c);
    let phi_vals = conf.phi_values(&model.boundaries);
    let mut pressure = conf
        .pattern()
        .assemble(&conf.list, &phi_vals, 0.0, 2.0, c)
        .matrix;
    if Neighbourhood::phi_is_singular(&model.boundaries) {
        crate::time::compatibility::pin_row(&mut pressure, 0);
    }
    vec![
        System {
            name: "viscous_x",
            matrix: viscous.matrix,
        },
        System {
            name: "pressure",
            matrix: pressure,
        },
    ]
}

/// The manufactured solution of the comparison, `x_i = sin(i) + cos(0.37 i)` (the same formula
/// in `scripts/pyamg_compare.py`), and its right side `b = A x_true`.
pub fn manufactured(a: &Csr) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..a.n())
        .map(|i| (i as f64).sin() + (0.37 * i as f64).cos())
        .collect();
    let b = a.mul(&x);
    (x, b)
}

/// What one preconditioner did on one system.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Trial {
    /// The preconditioner tried (`isph matrices`: `ic0`, `amg`, `direct`).
    pub preconditioner: Preconditioner,
    /// `pcg` or `bicgstab`.
    pub method: crate::linalg::solve::Method,
    /// Seconds to build the preconditioner (factor or hierarchy).
    pub setup_s: f64,
    /// Seconds of the Krylov solve from `x = 0`.
    pub solve_s: f64,
    /// Iterations to the tolerance.
    pub iterations: usize,
    /// Relative residual reached.
    pub residual: f64,
    /// Largest `|x - x_true|` over `max |x_true|`.
    pub error: f64,
    /// Multigrid levels (1 for an incomplete factorisation).
    pub levels: usize,
    /// Multigrid operator complexity (1 for an incomplete factorisation).
    pub operator_complexity: f64,
}

/// Solves `a x = A x_true` from zero with `kind` to the relative residual `tolerance`.
pub fn trial(a: &Csr, kind: Preconditioner, tolerance: f64) -> Result<Trial> {
    // the projection's rule (`time::projection`), without its operator check
    let symmetric = a.relative_asymmetry() <= crate::time::linear_solves::SYMMETRIC;
    let (x_true, b) = manufactured(a);
    let clock = Instant::now();
    let factor = Factor::new(a, symmetric, kind)?;
    let setup_s = clock.elapsed().as_secs_f64();
    let mut x = vec![0.0; a.n()];
    let params = SolveParams {
        tolerance,
        max_iterations: 20_000,
    };
    let clock = Instant::now();
    let info = factor
        .solve(a, &b, &mut x, params)
        .unwrap_or_else(|e| e.info);
    let solve_s = clock.elapsed().as_secs_f64();
    let scale = x_true.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let error = x
        .iter()
        .zip(&x_true)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    let (levels, operator_complexity) = match &factor {
        Factor::Multigrid { amg, .. } => (amg.levels(), amg.operator_complexity()),
        // the fill: entries of L (lower triangle with the diagonal) over those of A
        Factor::Direct(l) => (1, l.nnz() as f64 / a.nnz() as f64),
        _ => (1, 1.0),
    };
    Ok(Trial {
        preconditioner: kind,
        method: factor.method(),
        setup_s,
        solve_s,
        iterations: info.iterations,
        residual: info.residual,
        error,
        levels,
        operator_complexity,
    })
}
