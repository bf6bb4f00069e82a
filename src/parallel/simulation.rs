//! One simulation on several ranks (feature `mpi`, issue 21): fixed particles (Eulerian or
//! frozen), each rank stepping its own particles with the ghost layer of its neighbours.
//!
//! The step is the serial one of `time::step` for fixed particles, METHOD.md §2 and §5, on the
//! rank's configuration (`Neighbourhood::build_owned`: rows for the owned particles, in the
//! global order, so that every row adds as the serial row does); each field a row reads is
//! completed by its ghosts' values before it is read, and the systems are solved by hypre:
//!
//! 1. `u^n` with its ghosts; (E.2)-(E.3) `N^{n+1/2}` of Eulerian particles; the explicit half
//!    of (5.1), `dt grad phi^n` (with ghosts: wall images take their parents') and PMII's
//!    `q = P^{n-1/2}` with `grad q`;
//! 2. (5.1) one distributed solve per component;
//! 3. `u*` with its ghosts, `div u*`; (5.2) the pinned pressure solve, its right side made
//!    compatible (`parallel::systems`);
//! 4. `phi` with its ghosts; (5.3) `u^{n+1} = u* - dt grad phi`; (5.4) `p^{n+1/2}`, its mean
//!    removed over all ranks.
//!
//! Not yet distributed (refused, naming the key): moving particles (Lagrangian, ALE), free
//! surfaces, open boundaries, the pressure stabilisation, (A.5), (A.6), Heun's advection and
//! images that couple the velocity components.

use crate::boundary::conditions::{FieldSet, VelocityMap};
use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::parallel::comm;
use crate::parallel::decomposition::Decomposition;
use crate::parallel::distributed::{migrate, Ghosts};
use crate::parallel::grid::Grid;
use crate::parallel::numbering::Numbering;
use crate::parallel::records::select;
use crate::parallel::systems::{KeptSystem, PressureSystem, Ranks};
use crate::sph::assembly::rhs_shift;
use crate::sph::neighbourhood::{Neighbourhood, Reuse};
use crate::sph::particles::Particles;
use crate::sph::wall_velocity::WallVelocity;
use crate::time::advection::{advection, extrapolated, AdvectionGradient};
use crate::time::model::{Model, Motion, StepStats};
use crate::time::projection::check_finite;

/// A rank's part of one simulation of fixed particles.
pub struct RankSimulation<'h> {
    /// Fixed data (the same on every rank).
    pub model: Model,
    /// This rank's particles, in the global order (cell key, id).
    pub owned: Particles,
    /// The time reached and the steps done.
    pub t: f64,
    /// See `t`.
    pub steps: usize,
    /// The step's `dt` (`time.dt`).
    pub dt: f64,
    last_dt: f64,
    ranks: Ranks<'h>,
    ghosts: Ghosts,
    numbering: Numbering,
    conf: Neighbourhood,
    viscous: [Option<KeptSystem<'h>>; 2],
    pressure: Option<PressureSystem<'h>>,
}

/// Why a model cannot run on several ranks yet: the key and what it asks for.
fn not_distributed(model: &Model) -> Option<(&'static str, &'static str)> {
    let p = &model.params;
    if !matches!(p.motion, Motion::Eulerian | Motion::Frozen) {
        return Some(("particles.motion", "moving particles"));
    }
    if model.free_surface.is_some() {
        return Some(("free_surface", "a free surface"));
    }
    if model.open.is_some() {
        return Some(("wall.condition", "open boundaries"));
    }
    if p.pressure_stabilization.is_some() {
        return Some(("time.pressure_stabilization", "the pressure stabilisation"));
    }
    if p.divergence_relaxation.is_some() {
        return Some(("time.divergence_relaxation", "the divergence relaxation"));
    }
    if p.pressure_update != crate::time::model::PressureUpdate::Incremental {
        return Some(("time.pressure_update", "the recomputed pressure"));
    }
    if p.advection != crate::time::model::AdvectionScheme::AdamsBashforth {
        return Some(("time.advection", "Heun's advection"));
    }
    None
}

impl<'h> RankSimulation<'h> {
    /// The simulation of `all` (every particle, the same on every rank; `source` names the
    /// case for errors) split over the ranks: each takes the ids equal to its rank modulo P,
    /// the cuts are balanced and the particles migrate to their owners. Collective.
    pub fn new(ranks: Ranks<'h>, model: Model, all: &Particles, source: &str) -> Result<Self> {
        if let Some((key, what)) = not_distributed(&model) {
            return Err(Error::Config {
                source_name: source.into(),
                key: key.into(),
                message: format!("{what} do not run on several ranks yet (issue 21)"),
            });
        }
        let comm = ranks.comm;
        let (p, r) = (comm_size(ranks), comm_rank(ranks));
        let share: Vec<u32> = (0..all.len() as u32)
            .filter(|&id| id as usize % p == r)
            .collect();
        let support = model.kernel.support();
        let grid = Grid::new(&model.domain, support)?;
        let mine = select(all, &share);
        let d = Decomposition::balance(comm, grid, &mine.pos, None)?;
        let owned = migrate(comm, &d, &mine)?;
        let radius = support + model.params.neighbour_skin * model.dx;
        let ghosts = Ghosts::build(comm, &d, &owned, radius)?;
        let numbering = Numbering::new(comm, owned.len(), &ghosts)?;
        let mut pos = owned.pos.clone();
        pos.extend_from_slice(&ghosts.particles.pos);
        let (b, i, k) = (&model.boundaries, &model.images, &model.kernel);
        let (rows, volume) = (numbering.rows(), all.volume);
        let conf =
            Neighbourhood::build_owned(pos, rows, &model.domain, b, i, k, volume, Reuse::default());
        Ok(Self {
            dt: model.params.dt,
            model,
            owned,
            t: 0.0,
            steps: 0,
            last_dt: 0.0,
            ranks,
            ghosts,
            numbering,
            conf,
            viscous: [None, None],
            pressure: None,
        })
    }

    /// The global rows (every rank's owned particles in rank order).
    pub fn numbering(&self) -> &Numbering {
        &self.numbering
    }

    /// Continues from a restored state: time `t` after `steps` steps, the last of `last_dt`
    /// (the weights of (E.3)).
    pub fn resume(&mut self, t: f64, steps: usize, last_dt: f64) {
        (self.t, self.steps, self.last_dt) = (t, steps, last_dt);
    }

    /// The communicator of the ranks.
    pub fn numbering_comm(&self) -> &'h mpi::topology::SimpleCommunicator {
        self.ranks.comm
    }

    /// `owned` with its ghosts' values appended (the local points' field). Collective.
    fn local(&self, owned: &[f64]) -> Result<Vec<f64>> {
        let mut v = owned.to_vec();
        v.extend(self.ghosts.values(self.ranks.comm, owned)?);
        Ok(v)
    }

    /// [`Self::local`] of a vector field.
    fn local_vec(&self, owned: &[Vec2]) -> Result<Vec<Vec2>> {
        let [x, y] = [0, 1].map(|c| owned.iter().map(|v| v[c]).collect::<Vec<f64>>());
        let (x, y) = (self.local(&x)?, self.local(&y)?);
        Ok(x.into_iter().zip(y).map(|(a, b)| Vec2::new(a, b)).collect())
    }

    /// Advances from `t^n` to `t^{n+1}` (collective: every rank calls it).
    pub fn step(&mut self) -> Result<StepStats> {
        let step = self.steps + 1;
        let mut stats = StepStats::default();
        let vel = self.owned.vel.iter().flat_map(|v| v.to_array());
        let bad = check_finite(step, "u^n", 2, vel)
            .err()
            .map(|e| e.to_string());
        comm::agree(self.ranks.comm, bad)?;
        // 1. the explicit side of (5.1) on x^n, dt grad phi^n and q^{n+1/2}
        let start = self.step_start()?;
        // 2. (5.1) A u* = a per component
        let ustar = self.intermediate_velocity(&start, step, &mut stats)?;
        // 3. div u*, (5.2) -B phi = -(1/dt) div u*
        let ops = self.model.params.operators;
        let [ux, uy] = ustar.fields(&self.conf);
        let div = self.conf.divergence(ops, ux, uy);
        let phi = self.potential(&div, step, &mut stats)?;
        // 4. (5.3) u^{n+1} = u* - dt grad phi, (5.4) p^{n+1/2} = q + Re phi - (1/2) div u*
        let vals = self.conf.phi_values(&self.model.boundaries);
        let g = self.conf.gradient(ops, self.conf.extend(&phi, &vals));
        let n = self.owned.len();
        let dt = self.dt;
        let vel: Vec<Vec2> = (0..n)
            .map(|i| {
                Vec2::new(
                    ustar.comps[0][i] - dt * g[i].x,
                    ustar.comps[1][i] - dt * g[i].y,
                )
            })
            .collect();
        let m = &self.model;
        let mut p: Vec<f64> = (0..n)
            .map(|i| {
                let q = start.q.as_ref().map_or(0.0, |q| q[i]);
                q + m.re * phi[i] - 0.5 * div[i] + m.gravity_pressure(self.owned.pos[i])
            })
            .collect();
        if Neighbourhood::phi_is_singular(&m.boundaries) {
            crate::parallel::compatibility::subtract_mean(
                self.ranks.comm,
                self.numbering.n(),
                &mut p,
            );
        }
        let values = vel.iter().flat_map(|v| v.to_array());
        let bad = check_finite(step, "u^{n+1}", 2, values)
            .err()
            .map(|e| e.to_string());
        comm::agree(self.ranks.comm, bad)?;
        stats.max_divergence = self.max_divergence(&vel)?;
        self.owned.vel = vel;
        self.owned.phi = phi[..n].to_vec();
        self.owned.pressure = p;
        if let Some(a) = start.advection {
            self.owned.advection = a;
        }
        self.last_dt = self.dt;
        self.t += self.dt;
        self.steps = step;
        Ok(stats)
    }
}

fn comm_size(ranks: Ranks) -> usize {
    use mpi::traits::Communicator;
    ranks.comm.size() as usize
}

fn comm_rank(ranks: Ranks) -> usize {
    use mpi::traits::Communicator;
    ranks.comm.rank() as usize
}

/// What step 1 knows at `t^n` (owned rows, but where said).
struct Start {
    /// `u^n + (dt/2Re) [lap u^n] + dt (f - N^{n+1/2})` per component.
    rhs0: [Vec<f64>; 2],
    /// `u^n` per component, the first guesses of (5.1).
    u_n: [Vec<f64>; 2],
    /// `dt grad phi^n` at every local point (ghosts too: the walls' maps read their parents').
    dt_gphi: Vec<Vec2>,
    /// PMII: `q = P^{n-1/2}` and `grad q`.
    q: Option<Vec<f64>>,
    grad_q: Option<Vec<Vec2>>,
    /// Eulerian particles: `N^n`, the next step's `N^{n-1}`.
    advection: Option<Vec<Vec2>>,
}

impl RankSimulation<'_> {
    /// Step 1: (E.2)-(E.3), the explicit half of (5.1), `dt grad phi^n`, `q` and `grad q`.
    fn step_start(&self) -> Result<Start> {
        let (m, conf) = (&self.model, &self.conf);
        let (ops, dt, n) = (m.params.operators, self.dt, self.owned.len());
        let u = self.local_vec(&self.owned.vel)?;
        let u_walls = conf.velocity_with_walls(&m.boundaries, &u, self.t);
        let fields = u_walls.fields(conf);
        let mut force = m
            .body_force
            .checked_at(&self.owned.pos, self.t + 0.5 * dt)?;
        let advection = (m.params.motion == Motion::Eulerian).then(|| {
            let gradient = AdvectionGradient {
                ops,
                at_walls: m.params.quartic_wall_advection,
            };
            advection(conf, (&m.boundaries, self.t), &fields, &u, gradient)
        });
        if let Some(now) = &advection {
            let half = extrapolated(now, &self.owned.advection, dt, self.last_dt);
            force.iter_mut().zip(half).for_each(|(f, a)| *f -= a);
        }
        let coef = dt / (2.0 * m.re);
        let rhs0 = [0, 1].map(|c| {
            let lap = conf.laplacian(ops, fields[c]);
            (0..n)
                .map(|i| u_walls.comps[c][i] + coef * lap[i] + dt * force[i][c])
                .collect()
        });
        let vals = conf.phi_values(&m.boundaries);
        let phi = self.local(&self.owned.phi)?;
        let g = conf.gradient(ops, conf.extend(&phi, &vals));
        let dt_gphi = self.local_vec(&g.iter().map(|g| *g * dt).collect::<Vec<_>>())?;
        let q = self.half_step_pressure()?;
        let grad_q = match &q {
            Some(q) => Some(conf.gradient(ops, conf.extend(&self.local(q)?, &vals))),
            None => None,
        };
        Ok(Start {
            rhs0,
            u_n: [0, 1].map(|c| u_walls.comps[c][..n].to_vec()),
            dt_gphi,
            q,
            grad_q,
            advection,
        })
    }

    /// `max |[div u^{n+1}]|` over all ranks, with the walls' values of `u^{n+1}` at `t^{n+1}`
    /// (as `time::step`'s). Collective.
    fn max_divergence(&self, vel: &[Vec2]) -> Result<f64> {
        let (m, conf) = (&self.model, &self.conf);
        let u = conf.velocity_with_walls(&m.boundaries, &self.local_vec(vel)?, self.t + self.dt);
        let [ux, uy] = u.fields(conf);
        let div = conf.divergence(m.params.operators, ux, uy);
        let mine = div.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        Ok(comm::max(self.ranks.comm, mine))
    }

    /// PMII's `q = P^{n-1/2} = p^{n-1/2} - Re g . x` (fixed particles); before the first step,
    /// a pressure that was not given anywhere (zero on every rank) is `P^{-1/2} = 0`.
    fn half_step_pressure(&self) -> Result<Option<Vec<f64>>> {
        if self.model.params.scheme != crate::time::model::Scheme::Pmii {
            return Ok(None);
        }
        let p = &self.owned;
        let given = p.pressure.iter().filter(|&&v| v != 0.0).count() as u64;
        if self.steps == 0 && comm::sum_count(self.ranks.comm, given) == 0 {
            return Ok(Some(vec![0.0; p.len()]));
        }
        let q = (p.pressure.iter().zip(&p.pos)).map(|(&v, &x)| v - self.model.gravity_pressure(x));
        Ok(Some(q.collect()))
    }

    /// Step 2: (5.1) with `-(dt/Re) grad q` (PMII) on the right, one distributed solve per
    /// component (the matrix kept while `dt` is the same); `u*` with its ghosts.
    fn intermediate_velocity(
        &mut self,
        start: &Start,
        step: usize,
        stats: &mut StepStats,
    ) -> Result<WallVelocity> {
        let (m, n) = (&self.model, self.owned.len());
        let coef = self.dt / m.re;
        let set = FieldSet::Intermediate(self.t + self.dt);
        let gphi = &start.dt_gphi;
        let maps = self.conf.velocity_maps(&m.boundaries, set, |_, p| gphi[p]);
        if maps.iter().any(VelocityMap::mixes) {
            return Err(Error::Distributed {
                message: "walls whose images couple the velocity components (symmetry on an \
                          inclined or curved wall) do not run on several ranks yet"
                    .into(),
            });
        }
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        let mut comps = [Vec::new(), Vec::new()];
        let mut values = [Default::default(), Default::default()];
        for c in 0..2 {
            let vals = self
                .conf
                .velocity_values(&m.boundaries, set, c, |_, p| gphi[p]);
            if self.viscous[c].as_ref().is_none_or(|k| k.gamma != coef) {
                let (rows, _) = self
                    .numbering
                    .assemble(&self.conf, &vals, 1.0, coef, coefficients);
                self.viscous[c] = Some(self.ranks.keep(&self.numbering, &rows, coef)?);
            }
            let shift = rhs_shift((&self.conf.list, self.conf.n()), &vals, coef, coefficients);
            let mut rhs: Vec<f64> = (0..n).map(|i| start.rhs0[c][i] + shift[i]).collect();
            if let Some(g) = &start.grad_q {
                rhs.iter_mut().zip(g).for_each(|(r, g)| *r -= coef * g[c]);
            }
            let mut x = start.u_n[c].clone();
            let system = self.viscous[c].as_ref().expect("assembled above");
            let name = if c == 0 { "viscous u_x" } else { "viscous u_y" };
            let how = (m.params.linear_solve, step, name);
            stats.viscous_iterations += self.ranks.solve(system, &rhs, &mut x, how)?;
            stats.viscous_solves += 1;
            comps[c] = self.local(&x)?;
            values[c] = vals;
        }
        Ok(WallVelocity { comps, values })
    }

    /// Step 3: (5.2) with the pinned pressure matrix (assembled once), the right side
    /// `-(1/dt) div u*` plus the images' shift made compatible; `phi` with its ghosts.
    fn potential(&mut self, div: &[f64], step: usize, stats: &mut StepStats) -> Result<Vec<f64>> {
        let m = &self.model;
        let vals = self.conf.phi_values(&m.boundaries);
        let coefficients = self.conf.laplacian_coefficients(m.params.operators);
        if self.pressure.is_none() {
            let singular = Neighbourhood::phi_is_singular(&m.boundaries);
            let how = (coefficients, singular);
            let system = self.ranks.pressure(
                &self.numbering,
                &self.conf,
                &vals,
                how,
                m.params.linear_solve,
            )?;
            self.pressure = Some(system);
        }
        let shift = rhs_shift((&self.conf.list, self.conf.n()), &vals, 2.0, coefficients);
        let dt = self.dt;
        let mut rhs: Vec<f64> = div.iter().zip(&shift).map(|(d, s)| -d / dt + s).collect();
        let pressure = self.pressure.as_ref().expect("assembled above");
        pressure.make_compatible(self.ranks.comm, self.numbering.n(), &mut rhs);
        let mut phi = self.owned.phi.clone();
        let how = (m.params.linear_solve, step, "pressure");
        stats.pressure_iterations += self.ranks.solve(&pressure.system, &rhs, &mut phi, how)?;
        stats.pressure_solves += 1;
        self.local(&phi)
    }
}
