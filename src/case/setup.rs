//! The shipped flows: geometry, boundaries, forcing and exact solution from a [`CaseSettings`].

use crate::boundary::conditions::{Boundary, BoundaryKind};
use crate::case::settings::{CaseSettings, Flow};
use crate::flows::exact::{Couette, ExactSolution, Poiseuille};
use crate::geometry::domain::Domain;
use crate::linalg::pcg::PcgParams;
use crate::sph::kernel::CubicSpline;
use crate::sph::particles::Particles;
use crate::time::model::{Model, StepParams};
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

fn wall(name: &str, y: f64, outward: f64, kind: BoundaryKind) -> Boundary {
    Boundary {
        name: name.into(),
        point: [0.0, y],
        normal: [0.0, outward],
        kind,
    }
}

/// Builds the run described by `cfg`.
pub fn setup(cfg: &CaseSettings) -> Setup {
    let (n, dx, re) = (cfg.n, cfg.dx(), cfg.re());
    let (domain, boundaries, particles, body_force, exact): (_, _, _, _, Box<dyn ExactSolution>) =
        match cfg.flow {
            Flow::Poiseuille => (
                Domain {
                    lo: [-1.0, 0.0],
                    hi: [0.0, 0.5],
                    periodic: [true, false],
                },
                vec![
                    wall(
                        "wall",
                        0.5,
                        1.0,
                        BoundaryKind::RigidWall { velocity: [0.0; 2] },
                    ),
                    wall("symmetry", 0.0, -1.0, BoundaryKind::Symmetry),
                ],
                Particles::lattice(n, n / 2, dx, [-1.0, 0.0]),
                [8.0 / re, 0.0],
                Box::new(Poiseuille { re }),
            ),
            Flow::Couette => (
                Domain {
                    lo: [0.0, 0.0],
                    hi: [1.0, 1.0],
                    periodic: [true, false],
                },
                vec![
                    wall(
                        "fixed wall",
                        0.0,
                        -1.0,
                        BoundaryKind::RigidWall { velocity: [0.0; 2] },
                    ),
                    wall(
                        "moving wall",
                        1.0,
                        1.0,
                        BoundaryKind::RigidWall {
                            velocity: [1.0, 0.0],
                        },
                    ),
                ],
                Particles::lattice(n, n, dx, [0.0, 0.0]),
                [0.0, 0.0],
                Box::new(Couette { re }),
            ),
        };
    let params = StepParams {
        dt: cfg.dt,
        scheme: cfg.scheme,
        motion: cfg.motion,
        pcg: PcgParams {
            tolerance: cfg.tolerance,
            max_iterations: cfg.max_iterations,
        },
        position_tolerance: cfg.position_tolerance,
        max_position_iterations: cfg.max_position_iterations,
        position_rule: cfg.position_rule,
        preconditioner: cfg.preconditioner,
        broyden: BroydenParams {
            tolerance: cfg.broyden_tolerance,
            max_iterations: cfg.broyden_max_iterations,
        },
    };
    let model = Model {
        domain,
        boundaries,
        kernel: CubicSpline::new(cfg.k * dx),
        dx,
        re,
        body_force,
        params,
    };
    Setup {
        model,
        particles,
        exact: Some(exact),
    }
}
