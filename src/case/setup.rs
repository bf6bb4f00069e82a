//! A run's model and initial particles from its [`CaseSettings`].

use crate::case::case_settings::CaseSettings;
use crate::case::fields_reader::ExactSpec;
use crate::flows::exact::{Couette, ExactSolution, FieldSolution, Poiseuille};
use crate::flows::strained_patch::StrainedPatch;
use crate::geometry::vec2::Vec2;
use crate::linalg::solve::SolveParams;
use crate::sph::kernel::CubicSpline;
use crate::sph::particles::Particles;
use crate::time::model::{BodyForce, Model, StepParams};
use crate::time::open_flux::OpenBoundaries;
use crate::time::position::BroydenParams;

/// Everything a run starts from.
pub struct Setup {
    /// Geometry, physics, settings.
    pub model: Model,
    /// Initial particles.
    pub particles: Particles,
    /// The exact solution, if the flow has one.
    pub exact: Option<Box<dyn ExactSolution>>,
}

/// Builds the run described by `cfg` (already checked when it was read).
pub fn setup(cfg: &CaseSettings) -> Setup {
    let (dx, re) = (cfg.dx(), cfg.re());
    let flow = &cfg.flow;
    let nodes = flow.region.fill(&flow.domain, dx);
    let mut particles = Particles::at_rest(nodes.clone(), dx * dx);
    if let Some(init) = &flow.initial {
        for (i, p) in nodes.iter().enumerate() {
            particles.vel[i] = Vec2::new(init.u.eval(p.x, p.y, 0.0), init.v.eval(p.x, p.y, 0.0));
            particles.pressure[i] = init.p.as_ref().map_or(0.0, |q| q.eval(p.x, p.y, 0.0));
        }
    }
    let body_force = flow
        .forcing
        .clone()
        .map_or(BodyForce::Uniform(Vec2::ZERO), |f| {
            BodyForce::from_expressions(f)
        });
    let exact: Option<Box<dyn ExactSolution>> = flow.exact.as_ref().map(|e| match e {
        ExactSpec::Poiseuille => Box::new(Poiseuille { re }) as Box<dyn ExactSolution>,
        ExactSpec::Couette => Box::new(Couette { re }),
        ExactSpec::StrainedPatch => Box::new(StrainedPatch::new(re)),
        ExactSpec::Fields(f) => Box::new(FieldSolution::clone(f)),
    });
    let model = Model {
        domain: flow.domain,
        boundaries: flow.boundaries.clone(),
        images: flow.images.clone(),
        kernel: CubicSpline::new(cfg.k * dx),
        dx,
        re,
        body_force,
        gravity: Vec2::new(0.0, -cfg.gravity_dimensionless()),
        free_surface: cfg.free_surface,
        params: step_params(cfg),
        open: (!cfg.motion.is_fixed())
            .then(|| OpenBoundaries::from_walls(&flow.walls, &nodes, dx))
            .flatten(),
    };
    Setup {
        model,
        particles,
        exact,
    }
}

fn step_params(cfg: &CaseSettings) -> StepParams {
    StepParams {
        dt: cfg.dt,
        scheme: cfg.scheme,
        divergence_relaxation: cfg.divergence_relaxation,
        pressure_stabilization: cfg.pressure_stabilization.map(|a| a * cfg.dx() * cfg.dx()),
        pressure_update: cfg.pressure_update,
        advection: cfg.advection,
        motion: cfg.motion,
        linear_solve: SolveParams {
            tolerance: cfg.tolerance,
            max_iterations: cfg.max_iterations,
        },
        change_tolerance: cfg.change_tolerance,
        position_tolerance: cfg.position_tolerance,
        min_wall_distance: cfg.flow.options.min_wall_distance,
        max_position_iterations: cfg.max_position_iterations,
        position_rule: cfg.position_rule,
        preconditioner: cfg.preconditioner,
        pressure_preconditioner: cfg.pressure_preconditioner,
        reuse_hierarchy: cfg.reuse_hierarchy,
        amg_transfers: cfg.amg_transfers,
        sort_interval: cfg.sort_interval,
        neighbour_skin: cfg.neighbour_skin,
        shifting: cfg.shifting,
        volumes: cfg.volumes,
        operators: cfg.operators,
        quartic_wall_advection: cfg.quartic_wall_advection,
        keep_last_velocity: cfg.motion.is_fixed() && !cfg.flow.markers.markers.is_empty(),
        broyden: BroydenParams {
            tolerance: cfg.broyden_tolerance,
            max_iterations: cfg.broyden_max_iterations,
        },
    }
}
