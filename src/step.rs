//! One time step of METHOD.md §2, §5 and §6: PMIII or PMII projection with Crank–Nicolson
//! viscosity and the implicit position update.

use crate::assembly::assemble;
use crate::boundary::{Boundary, FieldSet};
use crate::configuration::Configuration;
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::ic0::Ic0;
use crate::kernel::CubicSpline;
use crate::operators::{divergence, gradient, laplacian};
use crate::particles::Particles;
use crate::pcg::{self, PcgParams};
use crate::position::{update_positions, BroydenParams, Trajectory};
use crate::sparse::Csr;
use crate::timings::{Phase, Timings};

/// The projection scheme (METHOD.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// `q^{n+1/2} = 0`.
    Pmiii,
    /// `q^{n+1/2} = p^{n-1/2}`.
    Pmii,
}

/// Whether particles move with the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// Lagrangian: positions follow METHOD.md §6.
    Lagrangian,
    /// Particles held at their initial positions (an Eulerian check of the spatial scheme).
    Frozen,
}

/// Numerical settings of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParams {
    /// Time step (dimensionless).
    pub dt: f64,
    /// Projection scheme.
    pub scheme: Scheme,
    /// Particle motion.
    pub motion: Motion,
    /// Linear solver settings (both systems).
    pub pcg: PcgParams,
    /// Outer iterations stop when no particle moves more than this times `dx`.
    pub position_tolerance: f64,
    /// At most this many outer iterations per step.
    pub max_position_iterations: usize,
    /// Per-particle Broyden settings.
    pub broyden: BroydenParams,
}

/// The fixed data of a run: geometry, boundaries and physics (dimensionless).
#[derive(Debug, Clone)]
pub struct Model {
    /// The box and its periodic axes.
    pub domain: Domain,
    /// Straight boundaries.
    pub boundaries: Vec<Boundary>,
    /// The kernel, `h = k dx`.
    pub kernel: CubicSpline,
    /// Initial spacing.
    pub dx: f64,
    /// Reynolds number.
    pub re: f64,
    /// Body force `f` (dimensionless, constant in time).
    pub body_force: [f64; 2],
    /// Numerical settings.
    pub params: StepParams,
}

/// Iteration counts of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// PCG iterations over all viscous solves of the step.
    pub viscous_iterations: usize,
    /// Number of viscous solves (two per outer iteration).
    pub viscous_solves: usize,
    /// PCG iterations over all pressure solves.
    pub pressure_iterations: usize,
    /// Number of pressure solves.
    pub pressure_solves: usize,
    /// Outer position iterations (0 for frozen particles).
    pub position_iterations: usize,
    /// Largest per-particle Broyden iteration count.
    pub broyden_iterations: usize,
}

/// Preconditioner slot of the pressure system.
const PRESSURE: usize = 2;

/// Fields produced by one projection on one configuration.
struct Projected {
    ustar: [Vec<f64>; 2],
    vel: Vec<[f64; 2]>,
    phi: Vec<f64>,
    pressure: Vec<f64>,
}

/// The solver: model, particles and time.
#[derive(Debug, Clone)]
pub struct Solver {
    /// Fixed data.
    pub model: Model,
    /// Particle state at `t`.
    pub particles: Particles,
    /// Current time.
    pub t: f64,
    /// Steps done.
    pub steps: usize,
    /// Time spent per phase.
    pub timings: Timings,
    frozen: Option<Configuration>,
    /// IC(0) factors of the viscous x, viscous y and pressure matrices, reused by the later outer
    /// iterations of a step (and by every step when particles are frozen): PCG converges with any
    /// SPD preconditioner, and the configuration changes little between outer iterations.
    preconditioners: [Option<Ic0>; 3],
}

impl Solver {
    /// A solver at `t = 0` for `particles`.
    pub fn new(model: Model, particles: Particles) -> Self {
        Self {
            model,
            particles,
            t: 0.0,
            steps: 0,
            timings: Timings::default(),
            frozen: None,
            preconditioners: Default::default(),
        }
    }

    fn configure(&mut self, pos: Vec<[f64; 2]>) -> Configuration {
        let m = &self.model;
        let v = self.particles.volume;
        self.timings.time(Phase::Neighbours, || {
            Configuration::new(pos, &m.domain, &m.boundaries, &m.kernel, v)
        })
    }

    /// Advances from `t^n` to `t^{n+1}`.
    pub fn step(&mut self) -> Result<StepStats> {
        let step = self.steps + 1;
        if self.model.params.motion == Motion::Lagrangian {
            self.preconditioners = Default::default();
        }
        let dt = self.model.params.dt;
        let mut stats = StepStats::default();
        check_finite(step, "u^n", 2, self.particles.vel.iter().flatten().copied())?;
        // (1) configuration at t^n (reused when particles are frozen)
        let conf_n = match self.frozen.take() {
            Some(c) => c,
            None => self.configure(self.particles.pos.clone()),
        };
        // (2) explicit half of Crank–Nicolson, eq. (5.1) right: u^n + sum_j a^n_ij u^n_ij + dt f
        let rhs0 = self.explicit_rhs(&conf_n);

        // (3) dt grad phi^n, the tangential u* correction at rigid walls (§8)
        let dt_gphi = self.scaled_phi_gradient(&conf_n, dt);
        let result = if self.model.params.motion == Motion::Frozen {
            let out = self.project(&conf_n, &rhs0, &dt_gphi, None, step, &mut stats)?;
            self.frozen = Some(conf_n);
            (self.particles.pos.clone(), out)
        } else {
            // (4) x^{n,[0]} = x^n + dt u^n, then outer iterations of §6
            let start = self
                .particles
                .pos
                .iter()
                .zip(&self.particles.vel)
                .map(|(x, u)| self.model.domain.wrap([x[0] + dt * u[0], x[1] + dt * u[1]]))
                .collect();
            let mut conf = self.configure(start);
            let mut previous: Option<Projected> = None;
            loop {
                // (5) eqs. (5.1)-(5.4) on x^{n,[k]}, warm-started from iteration k-1
                let out =
                    self.project(&conf, &rhs0, &dt_gphi, previous.as_ref(), step, &mut stats)?;
                // (6) Broyden per particle: x^{n,[k+1]} from g_i(z) = 0
                let next = self.move_particles(&conf, &out.vel, step, &mut stats)?;
                let change = max_displacement(&self.model.domain, &next, &conf.pos);
                if change <= self.model.params.position_tolerance * self.model.dx {
                    break (next, out);
                }
                if stats.position_iterations >= self.model.params.max_position_iterations {
                    return Err(Error::PositionDiverged {
                        step,
                        message: format!(
                            "{} outer iterations, last change {:.3e} dx",
                            stats.position_iterations,
                            change / self.model.dx
                        ),
                    });
                }
                conf = self.configure(next);
                previous = Some(out);
            }
        };
        // (7) accept x^{n+1}, u^{n+1}, phi^{n+1}, p^{n+1/2}
        let (pos, out) = result;
        check_finite(step, "position", 2, pos.iter().flatten().copied())?;
        self.particles.pos = pos;
        self.particles.vel = out.vel;
        self.particles.phi = out.phi;
        self.particles.pressure = out.pressure;
        self.t += dt;
        self.steps = step;
        Ok(stats)
    }

    /// `u^n + (dt / 2Re) [lap u^n] + dt f` per component, on configuration `n` with the wall
    /// values of `u^n`.
    fn explicit_rhs(&mut self, conf: &Configuration) -> [Vec<f64>; 2] {
        let m = &self.model;
        let u = &self.particles.vel;
        let coef = m.params.dt / (2.0 * m.re);
        self.timings.time(Phase::Assembly, || {
            [0, 1].map(|c| {
                let real: Vec<f64> = u.iter().map(|v| v[c]).collect();
                let vals = conf.velocity_values(&m.boundaries, FieldSet::Velocity, c, |_, _| 0.0);
                let lap = laplacian(&conf.list, conf.extend(&real, &vals));
                real.iter()
                    .zip(lap)
                    .map(|(ui, l)| ui + coef * l + m.params.dt * m.body_force[c])
                    .collect()
            })
        })
    }

    fn scaled_phi_gradient(&mut self, conf: &Configuration, dt: f64) -> Vec<[f64; 2]> {
        let m = &self.model;
        let phi = &self.particles.phi;
        self.timings.time(Phase::Assembly, || {
            let vals = conf.phi_values(&m.boundaries);
            gradient(&conf.list, conf.extend(phi, &vals))
                .into_iter()
                .map(|g| [dt * g[0], dt * g[1]])
                .collect()
        })
    }

    /// The projection of METHOD.md §5 on one configuration.
    fn project(
        &mut self,
        conf: &Configuration,
        rhs0: &[Vec<f64>; 2],
        dt_gphi: &[[f64; 2]],
        guess: Option<&Projected>,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Projected> {
        let m = self.model.clone();
        let (dt, re) = (m.params.dt, m.re);
        let phi_vals = conf.phi_values(&m.boundaries);
        // PMII: q^{n+1/2} = p^{n-1/2}; PMIII: q = 0
        let q: Vec<f64> = match m.params.scheme {
            Scheme::Pmiii => vec![0.0; conf.n()],
            Scheme::Pmii => self.particles.pressure.clone(),
        };
        let grad_q = match m.params.scheme {
            Scheme::Pmiii => None,
            Scheme::Pmii => Some(gradient(&conf.list, conf.extend(&q, &phi_vals))),
        };
        // (5.1) A u* = a, one SPD system per component
        let mut ustar = [Vec::new(), Vec::new()];
        let mut ustar_vals = [Default::default(), Default::default()];
        for c in 0..2 {
            let vals = conf.velocity_values(&m.boundaries, FieldSet::Intermediate, c, |b, p| {
                dt_gphi[p][1 - m.boundaries[b].normal_axis()]
            });
            let sys = self.timings.time(Phase::Assembly, || {
                assemble(&conf.list, &conf.images, &vals, 1.0, dt / re)
            });
            let mut rhs: Vec<f64> = rhs0[c]
                .iter()
                .zip(&sys.rhs_shift)
                .map(|(a, s)| a + s)
                .collect();
            if let Some(g) = &grad_q {
                rhs.iter_mut()
                    .zip(g)
                    .for_each(|(r, g)| *r -= dt / re * g[c]);
            }
            // initial guess: the previous outer iteration's u*, else u^n
            let mut x: Vec<f64> = match guess {
                Some(g) => g.ustar[c].clone(),
                None => self.particles.vel.iter().map(|v| v[c]).collect(),
            };
            let name = if c == 0 { "viscous u_x" } else { "viscous u_y" };
            let it = self.solve(&sys.matrix, &rhs, &mut x, c, step, name)?;
            stats.viscous_iterations += it;
            stats.viscous_solves += 1;
            check_finite(step, "u*", 1, x.iter().copied())?;
            ustar[c] = x;
            ustar_vals[c] = vals;
        }
        let div = divergence(
            &conf.list,
            conf.extend(&ustar[0], &ustar_vals[0]),
            conf.extend(&ustar[1], &ustar_vals[1]),
        );
        // (5.2) -B phi = -b, with b = (1/dt) div u*; compatibility + pinned entry when singular
        let sys = self.timings.time(Phase::Assembly, || {
            assemble(&conf.list, &conf.images, &phi_vals, 0.0, 2.0)
        });
        let mut matrix = sys.matrix;
        let mut rhs: Vec<f64> = div
            .iter()
            .zip(&sys.rhs_shift)
            .map(|(d, s)| -d / dt + s)
            .collect();
        let singular = Configuration::phi_is_singular(&m.boundaries);
        if singular {
            let mean = rhs.iter().sum::<f64>() / rhs.len() as f64;
            rhs.iter_mut().for_each(|r| *r -= mean);
            matrix.add_to_diagonal(0, 1.0);
        }
        let mut phi = guess.map_or_else(|| self.particles.phi.clone(), |g| g.phi.clone());
        let it = self.solve(&matrix, &rhs, &mut phi, PRESSURE, step, "pressure")?;
        stats.pressure_iterations += it;
        stats.pressure_solves += 1;
        check_finite(step, "phi", 1, phi.iter().copied())?;
        // (5.3) u^{n+1} = u* - sum_j e_ij (phi_i + phi_j)
        let gphi = gradient(&conf.list, conf.extend(&phi, &phi_vals));
        let vel: Vec<[f64; 2]> = (0..conf.n())
            .map(|i| [ustar[0][i] - dt * gphi[i][0], ustar[1][i] - dt * gphi[i][1]])
            .collect();
        check_finite(step, "u^{n+1}", 2, vel.iter().flatten().copied())?;
        // (5.4) p^{n+1/2} = q + Re phi - (1/2) div u* + K, with K making the mean zero
        let mut pressure: Vec<f64> = (0..conf.n())
            .map(|i| q[i] + re * phi[i] - 0.5 * div[i])
            .collect();
        if singular {
            let mean = pressure.iter().sum::<f64>() / pressure.len() as f64;
            pressure.iter_mut().for_each(|p| *p -= mean);
        }
        Ok(Projected {
            ustar,
            vel,
            phi,
            pressure,
        })
    }

    /// IC(0) + PCG on system `slot` (0, 1: viscous components; [`PRESSURE`]), mapping
    /// non-convergence to an error naming step and system.
    fn solve(
        &mut self,
        a: &Csr,
        b: &[f64],
        x: &mut [f64],
        slot: usize,
        step: usize,
        name: &str,
    ) -> Result<usize> {
        let pre = match self.preconditioners[slot].take() {
            Some(p) => p,
            None => self.timings.time(Phase::Assembly, || Ic0::new(a))?,
        };
        let params = self.model.params.pcg;
        let phase = if slot == PRESSURE {
            Phase::PressureSolve
        } else {
            Phase::ViscousSolve
        };
        let info = self
            .timings
            .time(phase, || pcg::solve(a, &pre, b, x, params));
        self.preconditioners[slot] = Some(pre);
        info.map(|i| i.iterations)
            .map_err(|e| Error::SolverDiverged {
                step,
                system: name.to_string(),
                iterations: e.info.iterations,
                residual: e.info.residual,
                tolerance: params.tolerance,
            })
    }

    /// METHOD.md §6 for every particle on configuration `conf`.
    fn move_particles(
        &mut self,
        conf: &Configuration,
        vel: &[[f64; 2]],
        step: usize,
        stats: &mut StepStats,
    ) -> Result<Vec<[f64; 2]>> {
        let m = &self.model;
        let comps: [Vec<f64>; 2] = [0, 1].map(|c| vel.iter().map(|v| v[c]).collect());
        let vals =
            [0, 1].map(|c| conf.velocity_values(&m.boundaries, FieldSet::Velocity, c, |_, _| 0.0));
        let traj = Trajectory {
            x_n: &self.particles.pos,
            u_n: &self.particles.vel,
            u_next: [
                conf.extend(&comps[0], &vals[0]),
                conf.extend(&comps[1], &vals[1]),
            ],
            dt: m.params.dt,
        };
        let params = m.params.broyden;
        let (domain, kernel, dx) = (m.domain, m.kernel, m.dx);
        let update = self.timings.time(Phase::PositionUpdate, || {
            update_positions(conf, &domain, &kernel, &traj, dx, params)
        });
        let update = update.map_err(|i| Error::PositionDiverged {
            step,
            message: format!(
                "Broyden did not converge for particle {i} in {} iterations",
                params.max_iterations
            ),
        })?;
        stats.position_iterations += 1;
        stats.broyden_iterations = stats.broyden_iterations.max(update.max_iterations);
        Ok(update.pos)
    }
}

fn max_displacement(domain: &Domain, a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            let d = domain.min_image(*p, *q);
            (d[0] * d[0] + d[1] * d[1]).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Fails on the first non-finite value; `per` values belong to each particle.
fn check_finite(
    step: usize,
    quantity: &str,
    per: usize,
    values: impl Iterator<Item = f64>,
) -> Result<()> {
    for (k, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                step,
                quantity: quantity.to_string(),
                particle: k / per,
            });
        }
    }
    Ok(())
}
