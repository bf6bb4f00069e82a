//! One simulation on several ranks (feature `mpi`, issue 21): fixed particles (Eulerian or
//! frozen) and ALE particles, each rank stepping its own particles with the ghost layer of its
//! neighbours.
//!
//! The step is the serial one of `time::step`, METHOD.md §2 and §5, on the rank's
//! configuration (`Neighbourhood::build_owned`: rows for the owned particles, in the global
//! order, so that every row adds as the serial row does); each field a row reads is completed
//! by its ghosts' values before it is read, and the systems are solved by hypre:
//!
//! 0. ALE particles: the particles migrate to the owners of `x^n` (the cuts balanced again
//!    above an imbalance of [`REBALANCE_ABOVE`]), with a new ghost layer and configuration
//!    (`parallel::rank_start`);
//! 1. on `x^n` (`parallel::rank_start`): `u^n` with its ghosts; the ALE shifting velocity
//!    (A.1) with the largest speed over all ranks; (E.2)-(E.3) `N^{n+1/2}`; the explicit half
//!    of (5.1); (A.5)'s kept divergence; `dt grad phi^n`; PMII's `q` and `grad q`;
//! 2. ALE particles: `x^{n+1}` by (A.3), the ghosts of `x^n` within the support, the skin and
//!    twice the largest displacement, refreshed at `x^{n+1}`, and the configuration there;
//! 3. (5.1)-(5.4) on the configuration (`parallel::rank_projection`), (A.6) when asked.
//!
//! Not yet distributed (refused, naming the key): Lagrangian particles, free surfaces, open
//! boundaries, the pressure stabilisation, Heun's advection, transported volumes and images
//! that couple the velocity components.

use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::parallel::comm;
use crate::parallel::decomposition::Decomposition;
use crate::parallel::distributed::{migrate, Ghosts};
use crate::parallel::grid::Grid;
use crate::parallel::numbering::Numbering;
use crate::parallel::records::select;
use crate::parallel::systems::{KeptSystem, PressureSystem, Ranks};
use crate::sph::neighbourhood::{Neighbourhood, Reuse};
use crate::sph::particles::Particles;
use crate::time::model::{AdvectionScheme, Model, Motion, ParticleVolumes, StepStats};
use crate::time::projection::check_finite;
use crate::timings::{Phase, Timings};
use mpi::topology::SimpleCommunicator;
use mpi::traits::Communicator;
use std::time::Instant;

/// A rank's part of one simulation.
pub struct RankSimulation<'h> {
    /// Fixed data (the same on every rank).
    pub model: Model,
    /// This rank's particles, in the global order (cell key, id, at the last migration).
    pub owned: Particles,
    /// The time reached and the steps done.
    pub t: f64,
    /// See `t`.
    pub steps: usize,
    /// The step's `dt` (`time.dt`).
    pub dt: f64,
    pub(super) last_dt: f64,
    pub(super) ranks: Ranks<'h>,
    pub(super) decomposition: Decomposition,
    pub(super) ghosts: Ghosts,
    pub(super) numbering: Numbering,
    /// The configuration the next projection runs on (fixed particles: every step's).
    pub(super) conf: Neighbourhood,
    /// ALE particles: the configuration is that of the last step's `x^{n+1}`, whose owners
    /// have not been brought up to date.
    pub(super) moved: bool,
    pub(super) viscous: [Option<KeptSystem<'h>>; 2],
    pub(super) pressure: Option<PressureSystem<'h>>,
    volume: f64,
    /// Time per phase on this rank (`Exchange`: the ghosts' values; `Assembly`: what no other
    /// phase took of a step).
    pub(super) timings: std::cell::RefCell<Timings>,
    /// Moving particles: the cuts are balanced again at a step's start when the largest
    /// owned count exceeds this many times the mean ([`REBALANCE_ABOVE`] unless set).
    pub rebalance_above: f64,
    /// Times the cuts were balanced again.
    pub rebalances: usize,
}

/// The imbalance (largest owned count over the mean) above which moving particles' cuts are
/// balanced again: the step's time is the slowest rank's, so 10% more particles on one rank
/// costs up to 10% of every rank's time.
pub const REBALANCE_ABOVE: f64 = 1.1;

/// Why a model cannot run on several ranks yet: the key and what it asks for.
fn not_distributed(model: &Model) -> Option<(&'static str, &'static str)> {
    let p = &model.params;
    let checks = [
        (
            p.motion == Motion::Lagrangian,
            "particles.motion",
            "Lagrangian particles",
        ),
        (
            model.free_surface.is_some(),
            "free_surface",
            "a free surface",
        ),
        (model.open.is_some(), "wall.condition", "open boundaries"),
        (
            p.pressure_stabilization.is_some(),
            "time.pressure_stabilization",
            "the pressure stabilisation",
        ),
        (
            p.advection != AdvectionScheme::AdamsBashforth,
            "time.advection",
            "Heun's advection",
        ),
        (
            p.volumes != ParticleVolumes::Uniform,
            "particles.volumes",
            "particle volumes that change",
        ),
    ];
    checks.into_iter().find(|c| c.0).map(|c| (c.1, c.2))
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
                message: format!("{what}: not on several ranks yet (issue 21)"),
            });
        }
        let comm = ranks.comm;
        let (p, r) = (comm.size() as usize, comm.rank() as usize);
        let share: Vec<u32> = (0..all.len() as u32)
            .filter(|&id| id as usize % p == r)
            .collect();
        let grid = Grid::new(&model.domain, model.kernel.support())?;
        let mine = select(all, &share);
        let decomposition = Decomposition::balance(comm, grid, &mine.pos, None)?;
        let owned = migrate(comm, &decomposition, &mine)?;
        let ghosts = Ghosts::build(comm, &decomposition, &owned, ghost_radius(&model))?;
        let numbering = Numbering::new(comm, owned.len(), &ghosts)?;
        let conf = configuration(&model, &owned, &ghosts, &numbering, all.volume);
        Ok(Self {
            dt: model.params.dt,
            model,
            owned,
            t: 0.0,
            steps: 0,
            last_dt: 0.0,
            ranks,
            decomposition,
            ghosts,
            numbering,
            conf,
            moved: false,
            viscous: [None, None],
            pressure: None,
            volume: all.volume,
            timings: Default::default(),
            rebalance_above: REBALANCE_ABOVE,
            rebalances: 0,
        })
    }

    /// Continues from a restored state: time `t` after `steps` steps, the last of `last_dt`
    /// (the weights of (E.3) and (A.3)).
    pub fn resume(&mut self, t: f64, steps: usize, last_dt: f64) {
        (self.t, self.steps, self.last_dt) = (t, steps, last_dt);
    }

    /// The global rows (every rank's owned particles in rank order).
    pub fn numbering(&self) -> &Numbering {
        &self.numbering
    }

    /// The largest owned particle count over the mean (collective).
    pub fn imbalance(&self) -> f64 {
        let owned = self.owned.len() as f64;
        let largest = comm::max(self.ranks.comm, owned);
        let mean = comm::sum(self.ranks.comm, owned) / self.ranks.comm.size() as f64;
        largest / mean
    }

    /// The ghosts this rank holds.
    pub fn ghost_count(&self) -> usize {
        self.ghosts.particles.len()
    }

    /// The communicator of the ranks.
    pub fn communicator(&self) -> &'h SimpleCommunicator {
        self.ranks.comm
    }

    /// This rank's time per phase so far.
    pub fn timings(&self) -> Timings {
        *self.timings.borrow()
    }

    /// Runs `work`, charging its time to `phase`.
    pub fn charge<T>(&self, phase: Phase, work: impl FnOnce() -> T) -> T {
        let clock = Instant::now();
        let out = work();
        self.timings.borrow_mut().add(phase, clock.elapsed());
        out
    }

    /// `owned` with its ghosts' values appended (the local points' field). Collective.
    pub(super) fn local(&self, owned: &[f64]) -> Result<Vec<f64>> {
        let mut v = owned.to_vec();
        let ghosts = self.charge(Phase::Exchange, || {
            self.ghosts.values(self.ranks.comm, owned)
        })?;
        v.extend(ghosts);
        Ok(v)
    }

    /// [`Self::local`] of a vector field.
    pub(super) fn local_vec(&self, owned: &[Vec2]) -> Result<Vec<Vec2>> {
        let [x, y] = [0, 1].map(|c| owned.iter().map(|v| v[c]).collect::<Vec<f64>>());
        let (x, y) = (self.local(&x)?, self.local(&y)?);
        Ok(x.into_iter().zip(y).map(|(a, b)| Vec2::new(a, b)).collect())
    }

    /// The ghosts within `radius` of this rank's region for the owned particles as they are,
    /// their rows and the configuration of owned and ghost positions; the systems of the
    /// last configuration dropped. Collective.
    pub(super) fn rebuild(&mut self, radius: f64) -> Result<()> {
        let comm = self.ranks.comm;
        let (d, owned) = (&self.decomposition, &self.owned);
        let ghosts = self.charge(Phase::Neighbours, || Ghosts::build(comm, d, owned, radius))?;
        self.ghosts = ghosts;
        self.renumber()
    }

    /// The rows and the configuration of the owned particles and the current ghosts, the
    /// systems of the last configuration dropped. Collective.
    pub(super) fn renumber(&mut self) -> Result<()> {
        let clock = Instant::now();
        let comm = self.ranks.comm;
        self.numbering = Numbering::new(comm, self.owned.len(), &self.ghosts)?;
        let (m, v) = (&self.model, self.volume);
        self.conf = configuration(m, &self.owned, &self.ghosts, &self.numbering, v);
        self.timings
            .borrow_mut()
            .add(Phase::Neighbours, clock.elapsed());
        self.viscous = [None, None];
        self.pressure = None;
        Ok(())
    }

    /// Advances from `t^n` to `t^{n+1}` (collective: every rank calls it).
    pub fn step(&mut self) -> Result<StepStats> {
        let (clock, before) = (Instant::now(), self.timings.borrow().total());
        let stats = self.step_phases()?;
        // what no phase took: the explicit operators and the assembly
        let taken = self.timings.borrow().total() - before;
        let rest = (clock.elapsed().as_secs_f64() - taken).max(0.0);
        self.timings.borrow_mut().assembly += rest;
        Ok(stats)
    }

    fn step_phases(&mut self) -> Result<StepStats> {
        let step = self.steps + 1;
        let mut stats = StepStats::default();
        let vel = self.owned.vel.iter().flat_map(|v| v.to_array());
        let bad = check_finite(step, "u^n", 2, vel)
            .err()
            .map(|e| e.to_string());
        comm::agree(self.ranks.comm, bad)?;
        // 0. ALE particles: their owners and configuration at x^n
        if self.moved {
            self.redistribute()?;
        }
        // 1. on x^n: the explicit side of (5.1), dt grad phi^n, q^{n+1/2}; ALE's v^n
        let start = self.step_start()?;
        // 2. ALE particles: x^{n+1} (A.3) and its configuration
        if self.model.params.motion == Motion::Ale {
            self.advance_positions(&start, &mut stats)?;
        }
        // 3. (5.1)-(5.4) on the configuration
        let out = self.project(&start, step, &mut stats)?;
        self.owned.vel = out.vel;
        self.owned.phi = out.phi;
        self.owned.pressure = out.pressure;
        if let Some(a) = start.advection {
            self.owned.advection = a;
        }
        if let Some(v) = start.transport {
            self.owned.transport = v;
        }
        self.last_dt = self.dt;
        self.t += self.dt;
        self.steps = step;
        Ok(stats)
    }
}

/// The ghost radius of a configuration: the support and the Verlet skin.
pub(super) fn ghost_radius(model: &Model) -> f64 {
    model.kernel.support() + model.params.neighbour_skin * model.dx
}

/// The configuration of the owned particles then the ghosts, rows for the owned ones.
fn configuration(
    model: &Model,
    owned: &Particles,
    ghosts: &Ghosts,
    numbering: &Numbering,
    volume: f64,
) -> Neighbourhood {
    let mut pos = owned.pos.clone();
    pos.extend_from_slice(&ghosts.particles.pos);
    let (b, i, k) = (&model.boundaries, &model.images, &model.kernel);
    let (rows, domain) = (numbering.rows(), &model.domain);
    Neighbourhood::build_owned(pos, rows, domain, b, i, k, volume, Reuse::default())
}
