//! What a step knows at `t^n`, before its outer iterations: the explicit half of
//! Crank–Nicolson (5.1) with the advection of Eulerian and ALE particles ((E.1)–(E.3), (A.2)),
//! `dt grad phi^n` (§8), `q^{n+1/2}` (§2) and the kept divergence of (A.5).

use crate::geometry::vec2::Vec2;
use crate::sph::corrected;
use crate::sph::free_surface::{normalised_laplacian, Surface};
use crate::sph::neighbourhood::Neighbourhood;
use crate::time::advection::{advection, extrapolated, AdvectionGradient};
use crate::time::ale::{relative_velocity, shifting_velocity, transport_velocity, volume_rate};
use crate::time::model::{AdvectionScheme, Motion, ParticleVolumes, Scheme};
use crate::time::projection::StepStart;
use crate::time::step::Simulation;
use crate::timings::Phase;

impl Simulation {
    /// (2)–(3) of the step: what it knows at `t^n` (the explicit half of (5.1), `dt grad phi^n`,
    /// `q^{n+1/2}`, the ALE transport velocity), shared by all outer iterations.
    pub(super) fn step_start(&mut self, conf_n: &Neighbourhood, force: Vec<Vec2>) -> StepStart {
        // §8: the free surface of x^n, kept for the outer iterations of the step
        let m = &self.model;
        let surface = m.free_surface.map(|params| {
            self.timings.time(Phase::Neighbours, || {
                Surface::find(&conf_n.list, &m.kernel, params)
            })
        });
        // ALE particles: du^n, v^n = u^n + du^n (A.1) and the carrier u - v of (A.2)
        let vel = &self.particles.vel;
        let shift = (self.model.params.motion == Motion::Ale)
            .then(|| shifting_velocity(conf_n, &self.model, (self.dt, surface.as_ref()), vel));
        // transported volumes: div du^n (A.7)
        let transported = self.model.params.volumes == ParticleVolumes::Transported;
        let volume_rate_n = match &shift {
            Some(du) if transported => {
                let operators = self.model.params.operators;
                let walls = (&self.model.boundaries[..], operators);
                Some(volume_rate(conf_n, walls, du, self.t))
            }
            _ => None,
        };
        let relative = match &shift {
            Some(du) if self.model.params.shifting.is_some() => Some(relative_velocity(du)),
            _ => None,
        };
        let transport_n = shift.map(|du| transport_velocity(&self.particles.vel, &du));
        let explicit = self.explicit_rhs(conf_n, surface.as_ref(), relative.as_deref(), force);
        let dt_gphi = self.scaled_phi_gradient(conf_n, self.dt);
        // PMII: q = P^{n-1/2}, the pressure without its gravity part (model.gravity); before
        // the first step, a pressure that was not given (zero) is P^{-1/2} = 0 (§2's
        // p^{-1/2} = 0 for the variable the projection solves for)
        let p = &self.particles;
        let unknown = self.steps == 0 && p.pressure.iter().all(|&v| v == 0.0);
        let motion = self.path_velocity(transport_n.as_deref());
        let q = (self.model.params.scheme == Scheme::Pmii).then(|| match unknown {
            true => vec![0.0; p.len()],
            false => self.half_step_pressure_without_gravity(motion),
        });
        let pos_n = motion.map(|_| self.particles.pos.clone());
        // grad q on configuration n: with grad q on x^{n+1} it makes grad q at the midpoint
        let grad_q_n = q.as_ref().map(|q| {
            let vals = conf_n.phi_values(&self.model.boundaries);
            conf_n.gradient(self.model.params.operators, conf_n.extend(q, &vals))
        });
        StepStart {
            rhs0: explicit.rhs,
            dt_gphi,
            q,
            grad_q_n,
            u_n: explicit.u_n,
            phi_n: self.particles.phi.clone(),
            surface,
            advection_n: explicit.advection_n,
            transport_n,
            volume_rate_n,
            kept_divergence: explicit.kept_divergence,
            t_next: self.t + self.dt,
            pos_n,
        }
    }

    /// With gravity on moving particles, the velocity the particles move with (Lagrangian:
    /// `u^n`, ALE: `v^n`); `None` for fixed particles and without gravity.
    fn path_velocity<'a>(&'a self, transport_n: Option<&'a [Vec2]>) -> Option<&'a [Vec2]> {
        if self.model.gravity == Vec2::default() {
            return None;
        }
        match self.model.params.motion {
            Motion::Lagrangian => Some(&self.particles.vel),
            Motion::Ale => transport_n,
            Motion::Eulerian | Motion::Frozen => None,
        }
    }

    /// `P^{n-1/2} = p^{n-1/2} - Re g . x^{n-1/2}`: the gravity part of the last step's pressure
    /// was taken at the middle of its path (`time::half_step_pressure`), here
    /// `x^n - (dt^{n-1}/2) w^n` with `w` the path's velocity (`O(dt^2)` from the exact middle);
    /// `x^n` on the first step and for fixed particles.
    fn half_step_pressure_without_gravity(&self, motion: Option<&[Vec2]>) -> Vec<f64> {
        let p = &self.particles;
        let back = if self.steps == 0 {
            0.0
        } else {
            0.5 * self.last_dt
        };
        (0..p.len())
            .map(|i| {
                let x = match motion {
                    Some(w) => p.pos[i] - w[i] * back,
                    None => p.pos[i],
                };
                p.pressure[i] - self.model.gravity_pressure(x)
            })
            .collect()
    }

    /// `u^n + (dt / 2Re) [lap u^n] + dt f` per component (`force`: `f^{n+1/2}` at `x^n`), on configuration `n` with the wall
    /// values of `u^n`; with a carrier `w` (Eulerian particles `u`, ALE `relative = u - v`)
    /// `- dt N^{n+1/2}` ((E.1), (A.2)), `N^{n+1/2}` extrapolated from `N^n = (w . grad) u^n`
    /// (E.2, returned) and the last step's `N^{n-1}` (E.3); with `time.divergence_relaxation`
    /// the kept divergence of (A.5). All from one set of `u^n`'s wall values.
    fn explicit_rhs(
        &mut self,
        conf: &Neighbourhood,
        surface: Option<&Surface>,
        relative: Option<&[Vec2]>,
        mut force: Vec<Vec2>,
    ) -> ExplicitSide {
        let m = &self.model;
        let u = &self.particles.vel;
        let carrier = match m.params.motion {
            Motion::Eulerian => Some(u.as_slice()),
            Motion::Ale => relative,
            Motion::Lagrangian | Motion::Frozen => None,
        };
        let (dt, coef) = (self.dt, self.dt / (2.0 * m.re));
        let before = &self.particles.advection;
        let last_dt = self.last_dt;
        self.timings.time(Phase::Assembly, || {
            let u_walls = conf.velocity_with_walls(&m.boundaries, u, self.t);
            let fields = u_walls.fields(conf);
            let ops = m.params.operators;
            let gradient = AdvectionGradient {
                ops,
                at_walls: m.params.quartic_wall_advection,
            };
            let walls = (m.boundaries.as_slice(), self.t);
            let now = carrier.map(|w| advection(conf, walls, &fields, w, gradient));
            if let Some(now) = &now {
                // Heun's predictor (E.5) takes N^n alone
                let half = match m.params.advection {
                    AdvectionScheme::AdamsBashforth => extrapolated(now, before, dt, last_dt),
                    AdvectionScheme::Heun => now.clone(),
                };
                for (f, a) in force.iter_mut().zip(half) {
                    *f -= a;
                }
            }
            // (A.5): exp(-dt/tau) [div u^n]; none in the first step, which projects the initial
            // state whole (a divergence it was given is not the projection's leftover)
            let first = self.steps == 0;
            let kept_divergence = m.params.divergence_relaxation.map(|tau| {
                let keep = if first { 0.0 } else { (-dt / tau).exp() };
                let div = conf.divergence(ops, fields[0], fields[1]);
                div.into_iter().map(|d| keep * d).collect()
            });
            // §8: the normalised kernel near the free surface
            let normalised = surface.and_then(|s| normalised_laplacian(conf, ops, &s.near));
            let rhs = [0, 1].map(|c| {
                let lap = match &normalised {
                    Some(coefs) => corrected::laplacian(&conf.list, coefs, fields[c]),
                    None => conf.laplacian(ops, fields[c]),
                };
                u_walls.comps[c]
                    .iter()
                    .zip(lap)
                    .zip(&force)
                    .map(|((ui, l), f)| ui + coef * l + dt * f[c])
                    .collect()
            });
            ExplicitSide {
                rhs,
                advection_n: now,
                kept_divergence,
                u_n: u_walls.comps,
            }
        })
    }

    /// Heun's corrector (E.5): the explicit side of (5.1) with `(N^n + N(u~^{n+1})) / 2` in
    /// place of the predictor's `N^n`, `N(u~^{n+1})` on `conf` with the walls' velocities at
    /// `t^{n+1}`.
    pub(super) fn heun_corrected_rhs(
        &mut self,
        conf: &Neighbourhood,
        start: &mut StepStart,
        advection_n: &[Vec2],
        predicted: &[Vec2],
    ) {
        let m = &self.model;
        let t_next = start.t_next;
        let half_dt = 0.5 * self.dt;
        let gradient = AdvectionGradient {
            ops: m.params.operators,
            at_walls: m.params.quartic_wall_advection,
        };
        self.timings.time(Phase::Assembly, || {
            let walls = conf.velocity_with_walls(&m.boundaries, predicted, t_next);
            let fields = walls.fields(conf);
            let bounds = (m.boundaries.as_slice(), t_next);
            let next = advection(conf, bounds, &fields, predicted, gradient);
            for c in 0..2 {
                let rhs = start.rhs0[c].iter_mut();
                for ((r, a), b) in rhs.zip(&next).zip(advection_n) {
                    *r -= half_dt * (a[c] - b[c]);
                }
            }
        });
    }

    fn scaled_phi_gradient(&mut self, conf: &Neighbourhood, dt: f64) -> Vec<Vec2> {
        let m = &self.model;
        let phi = &self.particles.phi;
        self.timings.time(Phase::Assembly, || {
            let vals = conf.phi_values(&m.boundaries);
            conf.gradient(m.params.operators, conf.extend(phi, &vals))
                .into_iter()
                .map(|g| g * dt)
                .collect()
        })
    }
}

/// What the explicit side of (5.1) computes from `u^n` on `x^n`.
struct ExplicitSide {
    /// `u^n + (dt/2Re) lap u^n + dt f` (and `- dt N^{n+1/2}`), per component (not `Vec<Vec2>`:
    /// each component is the contiguous right side of its own linear system).
    rhs: [Vec<f64>; 2],
    /// `u^n` per component.
    u_n: [Vec<f64>; 2],
    /// `N^n` (Eulerian and ALE particles).
    advection_n: Option<Vec<Vec2>>,
    /// `exp(-dt/tau) [div u^n]` (A.5).
    kept_divergence: Option<Vec<f64>>,
}
