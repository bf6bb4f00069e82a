//! [`CaseSettings`]: a validated case, the data every layer below the reader is given
//! (`case::settings` reads and validates it).

use crate::case::flow::FlowSpec;
use crate::case::probes_reader::Probe;
use crate::linalg::amg::Transfers;
use crate::linalg::krylov::Preconditioner;
use crate::sph::free_surface::SurfaceParams;
use crate::sph::neighbourhood::Operators;
use crate::time::model::{AdvectionScheme, Motion, ParticleVolumes, PressureUpdate, Scheme};
use crate::time::position::PositionRule;
use crate::time::shifting::ShiftParams;
use crate::time::step_size::AdaptiveStep;

/// The length and speed that make a wall's force a coefficient, `c = 2 F / (Re U^2 D)` with
/// `F` in the units `eta U_case` of walls.csv (per unit depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadReference {
    /// `D`, in units of `physics.length`.
    pub length: f64,
    /// `U`, in units of `physics.velocity`.
    pub speed: f64,
}

/// How the `.vtu` arrays are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VtkFormat {
    /// Inline base64 of little-endian values, each array preceded by its UInt32 byte count
    /// (VTK XML `format="binary"`): about 2.7 times smaller than ASCII and much faster to write.
    #[default]
    Binary,
    /// Decimal text, 10 significant digits.
    Ascii,
}

/// The unit system of the written fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// `x*, u*, t*, p*, phi*` as the solver has them.
    #[default]
    Dimensionless,
    /// SI: `x = H x*`, `u = U u*`, `t = (H/U) t*`, `p = (eta U / H) p*`, `phi = U^2 phi*`.
    Physical,
}

/// A validated case. (`Default` is only the blank that the reader fills: every required key is
/// checked to be present.)
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CaseSettings {
    /// Case name (`case.name`, default `"case"`).
    pub name: String,
    /// The case as it runs: the file's table after `--set`, with every default the reader
    /// took written in, in the file's own names and spelling (summary.json's `settings`; its
    /// solution part is what a restart compares, `io::checkpoint`).
    pub resolved: toml::Table,
    /// Geometry, walls, initial fields, forcing and exact solution.
    pub flow: FlowSpec,
    /// `physics.rho` (kg/m^3).
    pub rho: f64,
    /// `physics.eta` (Pa s).
    pub eta: f64,
    /// `physics.length`: the reference length `H` (m).
    pub length: f64,
    /// The reference velocity `U` (m/s): `physics.velocity`, or `sqrt(g L)` from
    /// `physics.gravity`.
    pub velocity: f64,
    /// `resolution.n`: particles per reference length.
    pub n: usize,
    /// `kernel.k = h / dx`.
    pub k: f64,
    /// `solver.max_speed`: a run stops (exit 1) at the step where a particle goes faster
    /// (dimensionless, units of the reference velocity).
    pub max_speed: f64,
    /// `output.images_of_particle`: write `row_<i>.vtu` (neighbours and images of particle
    /// `i` at `t = 0`).
    pub images_of_particle: Option<usize>,
    /// `[[probe]]`: where fields are sampled at every output step.
    pub probes: Vec<Probe>,
    /// `[loads] reference_length, reference_speed` (dimensionless): the drag and lift
    /// coefficients of every wall piece are written with them.
    pub load_reference: Option<LoadReference>,
    /// `time.steady_tolerance`: stop once the kinetic energy `sum V |u|^2 / 2` changes by less
    /// than this per unit time over the last time unit; `None` runs to `t_end`.
    pub steady_tolerance: Option<f64>,
    /// `kernel.operators`: `standard` (METHOD.md §4) or `corrected`.
    pub operators: Operators,
    /// `kernel.wall_advection = "quartic"`: with the quartic operators the advection term of
    /// rows holding wall images (corner images aside) takes the fourth-order gradient; `false`
    /// (`"corrected"`, the default): the Bonet–Lok gradient (E.2) there.
    pub quartic_wall_advection: bool,
    /// `time.dt` (dimensionless), given or from `time.cfl`.
    pub dt: f64,
    /// `time.cfl`, when the step comes from the advective condition `dt <= C dx / max |u_0|`.
    pub cfl: Option<f64>,
    /// `time.t_end` (dimensionless).
    pub t_end: f64,
    /// `time.scheme`.
    pub scheme: Scheme,
    /// `time.divergence_relaxation`: the time over which the divergence an approximate
    /// projection leaves is removed (docs/eulerian.md (A.5)); `None`: in every step (§2).
    pub divergence_relaxation: Option<f64>,
    /// `time.pressure_stabilization`: `alpha` of the pressure-stabilised projection
    /// (docs/eulerian.md (S.1), `C = alpha dx^2`); `None`: off.
    pub pressure_stabilization: Option<f64>,
    /// `time.pressure_update`: PMII's `p^{n+1/2}` incremented (METHOD.md §2) or recomputed
    /// (docs/eulerian.md (A.6)).
    pub pressure_update: PressureUpdate,
    /// `time.advection`: Eulerian particles' advection term by Adams–Bashforth (E.3) or
    /// Heun's predictor–corrector (E.5).
    pub advection: AdvectionScheme,
    /// `particles.motion`.
    pub motion: Motion,
    /// `particles.position_update`: `interpolated` (METHOD.md §6) or `anchored`.
    pub position_rule: PositionRule,
    /// `particles.shifting = "fickian"` with `particles.shifting_coefficient` (default none).
    pub shifting: Option<ShiftParams>,
    /// `particles.volumes`: what ALE particles carry (docs/eulerian.md (A.7)).
    pub volumes: ParticleVolumes,
    /// `particles.sort_interval`: steps between re-sorts along the Morton curve (0: never).
    pub sort_interval: usize,
    /// `particles.neighbour_skin`: skin of the Verlet candidates in `dx` (0: search every time).
    pub neighbour_skin: f64,
    /// `solver.tolerance`: relative residual of both linear solves.
    pub tolerance: f64,
    /// `solver.change_tolerance`: with it a solve also stops once its residual has fallen by
    /// this factor from the warm start's (the residual of the step's own change).
    pub change_tolerance: Option<f64>,
    /// `solver.preconditioner`, one of five: `auto` (the default: IC(0) or ILU(0) below 6,000
    /// unknowns, AMG from there), `ic0` (METHOD.md §5), `mic0`, `amg`, or `direct` (sparse
    /// Cholesky of symmetric matrices).
    pub preconditioner: Preconditioner,
    /// `solver.pressure_preconditioner`: the pressure system's own choice (default: the same
    /// as `solver.preconditioner`), e.g. `direct` for the pressure of fixed particles while the
    /// near-identity viscous systems keep IC(0).
    pub pressure_preconditioner: Preconditioner,
    /// `solver.reuse_hierarchy`: keep AMG hierarchies across steps until they slow down.
    pub reuse_hierarchy: bool,
    /// `solver.amg_transfers`: `stored` (the default) or `formed` in each cycle from the
    /// aggregates (symmetric matrices: less memory, a slower cycle).
    pub amg_transfers: Transfers,
    /// `solver.threads`: threads of the parallel loops (0: the current pool, all cores).
    pub threads: usize,
    /// `solver.max_iterations`.
    pub max_iterations: usize,
    /// `solver.position_tolerance` (in units of dx).
    pub position_tolerance: f64,
    /// `solver.max_position_iterations`.
    pub max_position_iterations: usize,
    /// `solver.broyden_tolerance` (in units of dx).
    pub broyden_tolerance: f64,
    /// `solver.broyden_max_iterations`.
    pub broyden_max_iterations: usize,
    /// `output.interval`: steps between ParaView frames (0: first and last only).
    pub output_interval: usize,
    /// `output.vtk`: write the ParaView series.
    pub vtk: bool,
    /// `output.vtk_format`: `binary` (default) or `ascii` `.vtu` arrays.
    pub vtk_format: VtkFormat,
    /// `output.units`: units of the ParaView series and the profile.
    pub units: Units,
    /// `[free_surface]`: the fluid has a free surface, found by these thresholds (METHOD.md §8).
    pub free_surface: Option<SurfaceParams>,
    /// `physics.gravity` (m/s^2, along `-y`; 0 without).
    pub gravity: f64,
    /// `time.adaptive`: the step of each step from the advective and gravity-wave conditions,
    /// at most `dt` (`time.dt` or the step of `time.cfl`).
    pub adaptive: Option<AdaptiveStep>,
    /// What the set-up warns about (the fluid above nothing under gravity, ...): printed when
    /// the run starts and recorded in `summary.json`.
    pub warnings: Vec<String>,
}

impl CaseSettings {
    /// Reynolds number `rho U H / eta`.
    pub fn re(&self) -> f64 {
        self.rho * self.velocity * self.length / self.eta
    }

    /// Gravity as a dimensionless body force `g H / U^2 = 1 / Fr^2` (along `-y`).
    pub fn gravity_dimensionless(&self) -> f64 {
        self.gravity * self.length / (self.velocity * self.velocity)
    }

    /// Froude number `U / sqrt(g H)` (`None` without gravity).
    pub fn froude(&self) -> Option<f64> {
        (self.gravity > 0.0).then(|| self.velocity / (self.gravity * self.length).sqrt())
    }

    /// Number of steps to reach `t_end`.
    pub fn n_steps(&self) -> usize {
        (self.t_end / self.dt).round() as usize
    }

    /// Initial spacing `dx = 1 / n`.
    pub fn dx(&self) -> f64 {
        1.0 / self.n as f64
    }
}
