//! What a time step is given: the scheme, the particle motion, the numerical settings, the fixed
//! model (geometry, boundaries, physics) and the iteration counts a step reports.

use crate::boundary::conditions::Boundary;
use crate::boundary::tangents::ImageMethod;
use crate::error::{Error, Result};
use crate::expression::Expression;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::linalg::amg::Transfers;
use crate::linalg::krylov::Preconditioner;
use crate::linalg::solve::SolveParams;
use crate::sph::free_surface::SurfaceParams;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbourhood::Operators;
use crate::time::open_flux::OpenBoundaries;
use crate::time::position::{BroydenParams, PositionRule};
use crate::time::shifting::ShiftParams;

/// The projection scheme (METHOD.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// `q^{n+1/2} = 0`.
    #[default]
    Pmiii,
    /// `q^{n+1/2} = p^{n-1/2}`.
    Pmii,
}

/// How PMII's pressure `p^{n+1/2}` is obtained (`time.pressure_update`, docs/eulerian.md
/// (A.6)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PressureUpdate {
    /// METHOD.md §2: `p^{n+1/2} = q^{n+1/2} + Re phi^{n+1} - (1/2) div u*`.
    #[default]
    Incremental,
    /// The whole pressure solved again from the velocity before its pressure gradient:
    /// `p^{n+1/2} = Re phi + chi - (1/2) div u*`, `[lap chi] = [div grad q]` (A.6).
    Recomputed,
}

/// How Eulerian particles take the advection term to second order in time
/// (`time.advection`, docs/eulerian.md (E.3), (E.5)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AdvectionScheme {
    /// `N^{n+1/2} = (3/2) N^n - (1/2) N^{n-1}` (E.3): one projection per step.
    #[default]
    AdamsBashforth,
    /// Heun's predictor–corrector (E.5): a projection with `N^n` predicts `u~^{n+1}`, a second
    /// one takes `(N^n + N(u~^{n+1})) / 2`: two projections per step, a larger stable step.
    Heun,
}

/// Whether particles move with the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// Lagrangian: positions follow METHOD.md §6.
    #[default]
    Lagrangian,
    /// Particles held at their initial positions with no advection term: the Stokes limit
    /// (an Eulerian check of the spatial scheme).
    Frozen,
    /// Particles held at their initial positions, with the advection term `(u . grad) u`
    /// (consistent gradient) extrapolated to `t^{n+1/2}` by Adams–Bashforth
    /// (docs/eulerian.md, eqs. (E.1)-(E.3)).
    Eulerian,
    /// Arbitrary Lagrangian–Eulerian: particles carried by `v = u + du` (`du` the Fickian
    /// shifting velocity, zero without `particles.shifting`), the correction `((u - v) . grad) u`
    /// in the momentum equation and explicit second-order positions (docs/eulerian.md,
    /// (A.1)-(A.4)).
    Ale,
}

impl Motion {
    /// True when particles stay where they are (one configuration for the whole run).
    pub fn is_fixed(self) -> bool {
        matches!(self, Motion::Frozen | Motion::Eulerian)
    }
}

/// The volumes the particles carry in the operators (`particles.volumes`, docs/eulerian.md
/// (A.7)); the shifting's concentration counts particles whatever they carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParticleVolumes {
    /// `dx^2` each (METHOD.md).
    #[default]
    Uniform,
    /// ALE: `dV/dt = V div du`, integrated along each path as the positions are.
    Transported,
    /// ALE: each configuration's own, `V_i = 1 / sum_j W_ij` scaled to the fluid's area.
    NumberDensity,
}

/// Numerical settings of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParams {
    /// Time step (dimensionless): the fixed step, or with `time.adaptive` the largest allowed
    /// (the step taken is run state, `Simulation::dt`).
    pub dt: f64,
    /// Projection scheme.
    pub scheme: Scheme,
    /// `tau` of (A.5): the divergence the last projection left is removed over this time, not in
    /// one step (`None`: in every step, METHOD.md §2).
    pub divergence_relaxation: Option<f64>,
    /// `C` of the pressure-stabilised projection (docs/eulerian.md (S.1)): `[div u^{n+1}] =
    /// C ([lap p] - [div grad p])` at `p^{n+1/2}`; `None`: off.
    pub pressure_stabilization: Option<f64>,
    /// PMII's pressure update (`time.pressure_update`).
    pub pressure_update: PressureUpdate,
    /// Eulerian particles' advection in time (`time.advection`).
    pub advection: AdvectionScheme,
    /// Particle motion.
    pub motion: Motion,
    /// Linear solver settings (both systems).
    pub linear_solve: SolveParams,
    /// `solver.change_tolerance`: a solve also stops once `|b - A x|` is this fraction of the
    /// warm start's `|b - A x_0|` (`time::linear_solves`).
    pub change_tolerance: Option<f64>,
    /// Preconditioner of the viscous systems (and of the pressure unless
    /// `pressure_preconditioner` differs).
    pub preconditioner: Preconditioner,
    /// Preconditioner of the pressure system.
    pub pressure_preconditioner: Preconditioner,
    /// Keep multigrid hierarchies across steps (`time::preconditioners`).
    pub reuse_hierarchy: bool,
    /// `solver.amg_transfers`: hierarchies of symmetric matrices store their transfers or
    /// form them in the cycle.
    pub amg_transfers: Transfers,
    /// Steps between re-sorts of the particles along the Morton curve of the cells (0: never).
    pub sort_interval: usize,
    /// Skin of the Verlet neighbour candidates, in units of `dx` (0: a fresh search each time).
    pub neighbour_skin: f64,
    /// Closest approach to a marker wall a step may end at (`boundary.min_wall_distance`, `dx`).
    pub min_wall_distance: f64,
    /// Outer iterations stop when no particle moves more than this times `dx`.
    pub position_tolerance: f64,
    /// At most this many outer iterations per step.
    pub max_position_iterations: usize,
    /// Per-particle Broyden settings.
    pub broyden: BroydenParams,
    /// How the velocity at a trial position is evaluated in §6.
    pub position_rule: PositionRule,
    /// Fickian particle shifting after each step (moving particles only), if any.
    pub shifting: Option<ShiftParams>,
    /// The volumes ALE particles carry (`particles.volumes`, docs/eulerian.md (A.7)).
    pub volumes: ParticleVolumes,
    /// Standard (METHOD.md §4) or corrected operators.
    pub operators: Operators,
    /// `kernel.wall_advection = "quartic"` (`time::advection`).
    pub quartic_wall_advection: bool,
    /// Keep `u^n` after each step (`Particles::last_velocity`: the unsteady volume loads of
    /// fixed particles next to wall markers).
    pub keep_last_velocity: bool,
}

/// The fixed data of a run: geometry, boundaries and physics (dimensionless).
#[derive(Debug, Clone)]
pub struct Model {
    /// The box and its periodic axes.
    pub domain: Domain,
    /// Reflection lines: straight boundaries (mirror images) or marker tangents.
    pub boundaries: Vec<Boundary>,
    /// How images are made across them (§7).
    pub images: ImageMethod,
    /// The kernel, `h = k dx`.
    pub kernel: CubicSpline,
    /// Initial spacing.
    pub dx: f64,
    /// Reynolds number.
    pub re: f64,
    /// Body force `f` of (5.1) (dimensionless), gravity apart.
    pub body_force: BodyForce,
    /// Uniform gravity `g` (dimensionless, `1 / Fr^2` along `-y`): it enters through the
    /// pressure, `p = P + Re g . x`, so that (5.1)-(5.4) solve for `P` with no body force and
    /// the walls' `dphi/dn = 0` of §8 holds for a fluid at rest (`time::projection`).
    pub gravity: Vec2,
    /// Free-surface detection (METHOD.md §8), when the fluid has a free surface.
    pub free_surface: Option<SurfaceParams>,
    /// Numerical settings.
    pub params: StepParams,
    /// Moving particles' inflows and outflows, where particles are created and removed
    /// (`time::open_flux`); `None` without open boundaries or with fixed particles.
    pub open: Option<OpenBoundaries>,
}

/// Iteration counts of one step (or summed over steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepStats {
    /// Krylov iterations over all viscous solves of the step, each solve's from the attempt that
    /// converged (PCG or BiCGSTAB; GMRES when a fallback solved it).
    pub viscous_iterations: usize,
    /// Number of viscous solves (two per outer iteration).
    pub viscous_solves: usize,
    /// Krylov iterations over all pressure solves.
    pub pressure_iterations: usize,
    /// Number of pressure solves.
    pub pressure_solves: usize,
    /// Outer position iterations (0 for frozen particles).
    pub position_iterations: usize,
    /// Largest per-particle Broyden iteration count.
    pub broyden_iterations: usize,
    /// `max |div u^{n+1}|` on the last configuration of the step.
    pub max_divergence: f64,
    /// Largest final relative residual of the step's linear solves.
    #[serde(default)]
    pub max_residual: f64,
    /// `max |B_ij - B_ji| / max |B_ij|` of the pressure matrix, measured when its factor is
    /// built.
    #[serde(default)]
    pub pressure_matrix_asymmetry: f64,
    /// The same for the viscous matrices `A`.
    #[serde(default)]
    pub viscous_matrix_asymmetry: f64,
    /// Particles put back at the minimum distance from a wall after the step.
    #[serde(default)]
    pub wall_corrections: usize,
    /// Viscous solves over both components at once (images mixing the components).
    #[serde(default)]
    pub coupled_viscous_solves: usize,
    /// Solves done by PCG (symmetric matrices).
    #[serde(default)]
    pub pcg_solves: usize,
    /// Solves done by BiCGSTAB (non-symmetric matrices).
    #[serde(default)]
    pub bicgstab_solves: usize,
    /// Preconditioners built (factorisations, hierarchies).
    #[serde(default)]
    pub preconditioner_builds: usize,
    /// Solves retried after their method stagnated or broke down (`linalg::fallback`: GMRES,
    /// a rebuilt factor, the other preconditioner family), counted per attempt.
    #[serde(default)]
    pub solve_retries: usize,
    /// Re-sorts of the particle memory order that changed it.
    #[serde(default)]
    pub resorts: usize,
    /// Free-surface particles found on `x^n` (Dirichlet `phi`); over a run, the largest count.
    #[serde(default)]
    pub surface_particles: usize,
    /// Particles removed past an open boundary (moving particles).
    #[serde(default)]
    pub particles_removed: usize,
    /// Particles created at an inflow (moving particles).
    #[serde(default)]
    pub particles_created: usize,
    /// Particles near the free surface given `p = 0` because their pressure came out negative.
    #[serde(default)]
    pub positivity_fixes: usize,
    /// `|l . b| / l . l` of the singular non-symmetric pressure problem, the part of its right
    /// side removed along the left null vector `l` (`time::compatibility`); over a run, the
    /// largest.
    #[serde(default)]
    pub incompatibility: f64,
}

impl StepStats {
    /// Adds the counts of the step `other` to these totals over the run: sums, the largest
    /// (Broyden iterations, residual, asymmetries, surface particles) and the last step's
    /// `max |div u|`.
    pub fn add(&mut self, other: &StepStats) {
        self.viscous_iterations += other.viscous_iterations;
        self.viscous_solves += other.viscous_solves;
        self.pressure_iterations += other.pressure_iterations;
        self.pressure_solves += other.pressure_solves;
        self.position_iterations += other.position_iterations;
        self.broyden_iterations = self.broyden_iterations.max(other.broyden_iterations);
        // the last step's, and the largest
        self.max_divergence = other.max_divergence;
        self.max_residual = self.max_residual.max(other.max_residual);
        self.incompatibility = self.incompatibility.max(other.incompatibility);
        self.pressure_matrix_asymmetry = self
            .pressure_matrix_asymmetry
            .max(other.pressure_matrix_asymmetry);
        self.viscous_matrix_asymmetry = self
            .viscous_matrix_asymmetry
            .max(other.viscous_matrix_asymmetry);
        self.pcg_solves += other.pcg_solves;
        self.coupled_viscous_solves += other.coupled_viscous_solves;
        self.wall_corrections += other.wall_corrections;
        self.bicgstab_solves += other.bicgstab_solves;
        self.preconditioner_builds += other.preconditioner_builds;
        self.solve_retries += other.solve_retries;
        self.resorts += other.resorts;
        self.surface_particles = self.surface_particles.max(other.surface_particles);
        self.positivity_fixes += other.positivity_fixes;
        self.particles_removed += other.particles_removed;
        self.particles_created += other.particles_created;
    }
}

/// The body force `f` of (5.1) (dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub enum BodyForce {
    /// The same vector everywhere at all times.
    Uniform(Vec2),
    /// Components as expressions in `x, y, t`.
    Field(Box<[Expression; 2]>),
}

impl BodyForce {
    /// From expressions: uniform when neither depends on `x, y, t`.
    pub fn from_expressions(f: [Expression; 2]) -> Self {
        if f.iter().all(Expression::is_constant) {
            BodyForce::Uniform(Vec2::new(
                f[0].eval(0.0, 0.0, 0.0),
                f[1].eval(0.0, 0.0, 0.0),
            ))
        } else {
            BodyForce::Field(Box::new(f))
        }
    }

    /// `f(x_i, t)` at every position; fails on the first non-finite component, naming its key
    /// (`forcing.x`, `forcing.y`).
    pub fn checked_at(&self, pos: &[Vec2], t: f64) -> Result<Vec<Vec2>> {
        let force: Vec<Vec2> = pos.iter().map(|x| self.at(*x, t)).collect();
        let bad = force
            .iter()
            .enumerate()
            .find_map(|(i, f)| (0..2).find(|&c| !f[c].is_finite()).map(|c| (i, c)));
        match bad {
            None => Ok(force),
            Some((i, c)) => Err(Error::ExpressionNotFinite {
                key: ["forcing.x", "forcing.y"][c].to_string(),
                t,
                x: pos[i],
            }),
        }
    }

    /// `f(x, t)`.
    pub fn at(&self, x: Vec2, t: f64) -> Vec2 {
        match self {
            BodyForce::Uniform(f) => *f,
            BodyForce::Field(f) => Vec2::new(f[0].eval(x.x, x.y, t), f[1].eval(x.x, x.y, t)),
        }
    }
}

impl Model {
    /// `Re g . x`: the part of the pressure that balances gravity at `x` (`p = P + Re g . x`).
    pub fn gravity_pressure(&self, x: Vec2) -> f64 {
        self.re * self.gravity.dot(x)
    }
}
