//! What a rank's step knows at `t^n` (feature `mpi`; `parallel::simulation`), and the ALE
//! particles' motion to `x^{n+1}`: the serial `time::step_start` and `time::ale` on the
//! rank's configuration, every result for the owned particles.

use crate::error::Result;
use crate::geometry::vec2::Vec2;
use crate::parallel::comm;
use crate::parallel::decomposition::Decomposition;
use crate::parallel::distributed::{migrate, Ghosts};
use crate::parallel::simulation::{ghost_radius, RankSimulation};
use crate::time::advection::{advection, extrapolated, AdvectionGradient};
use crate::time::ale::{advanced_positions, shifting_velocity_at_speed};
use crate::time::model::{Motion, Scheme, StepStats};
use crate::time::shifting::max_speed;
use crate::time::step::kept_inside;
use crate::timings::Phase;

/// What step 1 knows at `t^n`, for the owned particles.
pub(super) struct Start {
    /// `u^n + (dt/2Re) [lap u^n] + dt (f - N^{n+1/2})` per component.
    pub rhs0: [Vec<f64>; 2],
    /// `u^n` per component, the first guesses of (5.1).
    pub u_n: [Vec<f64>; 2],
    /// `dt grad phi^n` (the walls' maps of `u*`).
    pub dt_gphi: Vec<Vec2>,
    /// PMII: `q = P^{n-1/2}` and `grad q` on `x^n`.
    pub q: Option<Vec<f64>>,
    pub grad_q_n: Option<Vec<Vec2>>,
    /// (A.5): `exp(-dt/tau) [div u^n]`.
    pub kept_divergence: Option<Vec<f64>>,
    /// Eulerian and ALE particles: `N^n`, the next step's `N^{n-1}`.
    pub advection: Option<Vec<Vec2>>,
    /// ALE particles: the transport velocity `v^n = u^n + du^n` (A.1), the next step's
    /// `v^{n-1}`.
    pub transport: Option<Vec<Vec2>>,
    /// `x^n` (moving particles: the middle of the path for the gravity part of `p`).
    pub pos_n: Vec<Vec2>,
}

impl RankSimulation<'_> {
    /// Step 1: (A.1), (E.2)-(E.3) or (A.2), the explicit half of (5.1), (A.5), `dt grad phi^n`,
    /// `q` and `grad q`, on the configuration of `x^n`. Collective.
    pub(super) fn step_start(&self) -> Result<Start> {
        let (m, conf) = (&self.model, &self.conf);
        let (ops, dt, n) = (m.params.operators, self.dt, self.owned.len());
        let u = self.local_vec(&self.owned.vel)?;
        let u_walls = conf.velocity_with_walls(&m.boundaries, &u, self.t);
        let fields = u_walls.fields(conf);
        let mut force = m
            .body_force
            .checked_at(&self.owned.pos, self.t + 0.5 * dt)?;
        // ALE: du^n with the largest speed of all ranks, v^n = u^n + du^n, the carrier u - v
        let shift = match m.params.motion {
            Motion::Ale => {
                let umax = comm::max(self.ranks.comm, max_speed(&self.owned.vel));
                Some(shifting_velocity_at_speed(conf, m, (dt, None), (&u, umax)))
            }
            _ => None,
        };
        let relative: Option<Vec<Vec2>> = match &shift {
            Some(du) if m.params.shifting.is_some() => Some(du.iter().map(|&d| -d).collect()),
            _ => None,
        };
        let transport = shift.map(|du| (0..n).map(|i| self.owned.vel[i] + du[i]).collect());
        let carrier = match m.params.motion {
            Motion::Eulerian => Some(u.as_slice()),
            Motion::Ale => relative.as_deref(),
            Motion::Lagrangian | Motion::Frozen => None,
        };
        let gradient = AdvectionGradient {
            ops,
            at_walls: m.params.quartic_wall_advection,
        };
        let walls = (m.boundaries.as_slice(), self.t);
        let advection = carrier.map(|w| advection(conf, walls, &fields, w, gradient));
        if let Some(now) = &advection {
            let half = extrapolated(now, &self.owned.advection, dt, self.last_dt);
            force.iter_mut().zip(half).for_each(|(f, a)| *f -= a);
        }
        // (A.5): none in the first step
        let kept_divergence = m.params.divergence_relaxation.map(|tau| {
            let keep = if self.steps == 0 {
                0.0
            } else {
                (-dt / tau).exp()
            };
            let div = conf.divergence(ops, fields[0], fields[1]);
            div.into_iter().map(|d| keep * d).collect()
        });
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
        let q = self.half_step_pressure(transport.as_deref())?;
        let grad_q_n = match &q {
            Some(q) => Some(conf.gradient(ops, conf.extend(&self.local(q)?, &vals))),
            None => None,
        };
        Ok(Start {
            rhs0,
            u_n: [0, 1].map(|c| u_walls.comps[c][..n].to_vec()),
            dt_gphi: g.iter().map(|g| *g * dt).collect(),
            q,
            grad_q_n,
            kept_divergence,
            advection,
            transport,
            pos_n: self.owned.pos.clone(),
        })
    }

    /// PMII's `q = P^{n-1/2} = p^{n-1/2} - Re g . x^{n-1/2}`, `x^{n-1/2} = x^n - (dt^{n-1}/2)
    /// v^n` for ALE particles under gravity (`time::step_start`'s rule), `x^n` otherwise;
    /// before the first step, a pressure that was not given anywhere (zero on every rank) is
    /// `P^{-1/2} = 0`. Collective.
    fn half_step_pressure(&self, transport: Option<&[Vec2]>) -> Result<Option<Vec<f64>>> {
        if self.model.params.scheme != Scheme::Pmii {
            return Ok(None);
        }
        let (p, m) = (&self.owned, &self.model);
        let given = p.pressure.iter().filter(|&&v| v != 0.0).count() as u64;
        if self.steps == 0 && comm::sum_count(self.ranks.comm, given) == 0 {
            return Ok(Some(vec![0.0; p.len()]));
        }
        let back = if self.steps == 0 {
            0.0
        } else {
            0.5 * self.last_dt
        };
        let moving = transport.filter(|_| m.gravity != Vec2::default());
        let q = (0..p.len()).map(|i| {
            let x = moving.map_or(p.pos[i], |w| p.pos[i] - w[i] * back);
            p.pressure[i] - m.gravity_pressure(x)
        });
        Ok(Some(q.collect()))
    }

    /// Step 0 of ALE particles: every particle to the owner of `x^n`, the cuts balanced
    /// again when the largest rank holds more than [`RankSimulation::rebalance_above`] times
    /// the mean (the particles then migrate once more), the ghost layer and the configuration
    /// of `x^n`. Collective.
    pub(super) fn redistribute(&mut self) -> Result<()> {
        let (comm, d, owned) = (self.ranks.comm, &self.decomposition, &self.owned);
        self.owned = self.charge(Phase::Exchange, || migrate(comm, d, owned))?;
        if self.imbalance() > self.rebalance_above {
            let (grid, pos) = (self.decomposition.grid, &self.owned.pos);
            self.decomposition = Decomposition::balance(comm, grid, pos, None)?;
            let (d, owned) = (&self.decomposition, &self.owned);
            self.owned = self.charge(Phase::Exchange, || migrate(comm, d, owned))?;
            self.rebalances += 1;
        }
        self.rebuild(ghost_radius(&self.model))?;
        self.moved = false;
        Ok(())
    }

    /// Step 2 of ALE particles: `x^{n+1}` by (A.3) from `v^n` and `v^{n-1}`, kept off the walls
    /// (`time::step::kept_inside`); the ghosts of `x^n` within the support, the skin and twice
    /// the largest displacement of any particle (so that every pair within the support at
    /// `x^{n+1}` is there), refreshed at `x^{n+1}`, and the configuration there. Collective.
    pub(super) fn advance_positions(&mut self, start: &Start, stats: &mut StepStats) -> Result<()> {
        let m = &self.model;
        let v_n = start.transport.as_deref().unwrap_or(&self.owned.vel);
        let (dt, last) = (self.dt, self.last_dt);
        let (pos, corrections) = self.charge(Phase::PositionUpdate, || {
            let before = &self.owned.transport;
            let ahead = advanced_positions(&m.domain, &start.pos_n, v_n, before, dt, last);
            kept_inside(m, &start.pos_n, ahead)
        });
        stats.wall_corrections += corrections;
        let moved = (pos.iter().zip(&start.pos_n))
            .map(|(&a, &b)| m.domain.min_image(a, b).norm())
            .fold(0.0f64, f64::max);
        let largest = comm::max(self.ranks.comm, moved);
        // the margin: rounding of the distances compared
        let radius = ghost_radius(m) + 2.0 * largest * (1.0 + 1e-9) + 1e-9 * m.dx;
        let comm = self.ranks.comm;
        let (d, owned) = (&self.decomposition, &self.owned);
        let ghosts = self.charge(Phase::Neighbours, || Ghosts::build(comm, d, owned, radius))?;
        self.ghosts = ghosts;
        self.owned.pos = pos;
        let clock = std::time::Instant::now();
        self.ghosts.refresh(comm, &self.owned)?;
        self.timings
            .borrow_mut()
            .add(Phase::Exchange, clock.elapsed());
        self.renumber()?;
        self.moved = true;
        Ok(())
    }
}
