//! Restart files: the solver state at a step, written atomically next to the outputs, from
//! which `isph run --restart` continues bit for bit.

use crate::case::limits::MAX_STEPS;
use crate::case::settings::CaseSettings;
use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::io::output::write_atomic;
use crate::io::settings_record::{differences, solution_settings};
use crate::io::wall_side::NearestMarker;
use crate::sph::particles::Particles;
use crate::time::model::StepStats;
use crate::time::step::Simulation;
use std::path::Path;

const FORMAT: &str = "isph-checkpoint-3";

/// The format before the settings were recorded as the case's own table.
const FORMAT_WITH_TEXT_SETTINGS: &str = "isph-checkpoint-2";

/// The state of a run after `step` steps.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// File format tag.
    pub format: String,
    /// Case name, resolution and step of the run that wrote it (checked on restart).
    pub case: String,
    /// Every setting that affects the solution, as the case file's own table with its defaults
    /// (`io::settings_record`; checked on restart).
    pub settings: toml::Table,
    /// The step `dt` the case derived (fixed steps; 0 for adaptive ones): with `time.cfl` it
    /// depends on `time.t_end`, which the settings leave out.
    #[serde(default)]
    pub dt: f64,
    /// Iteration counts summed over all steps so far (the summary's means continue).
    pub totals: StepStats,
    /// Steps done.
    pub step: usize,
    /// Time reached.
    pub t: f64,
    /// Positions.
    pub pos: Vec<Vec2>,
    /// Velocities.
    pub vel: Vec<Vec2>,
    /// `p^{n-1/2}` (needed by PMII).
    pub pressure: Vec<f64>,
    /// `phi^n` (needed by the wall condition of `u*`).
    pub phi: Vec<f64>,
    /// Particle identities, in the memory order of the arrays above (a restart continues with
    /// the same order, bit for bit); absent in older checkpoints: the initial order.
    #[serde(default)]
    pub id: Vec<u32>,
    /// `N^{n-1} = (u . grad) u` of the last step's start, in memory order (Eulerian particles'
    /// Adams–Bashforth advection); empty for the other motions and before the first step.
    #[serde(default)]
    pub advection: Vec<Vec2>,
    /// `v^{n-1}`, the transport velocity of the last step's start, in memory order (ALE
    /// particles' Adams–Bashforth positions); empty for the other motions and before the first
    /// step.
    #[serde(default)]
    pub transport: Vec<Vec2>,
    /// `u^n`, the velocity at the last step's start, in memory order (fixed particles with wall
    /// markers: the unsteady volume loads); empty otherwise and before the first step.
    #[serde(default)]
    pub last_velocity: Vec<Vec2>,
    /// ALE particles' transported volumes, in memory order (`particles.volumes =
    /// "transported"`); empty otherwise.
    #[serde(default)]
    pub volumes: Vec<f64>,
    /// `div du^{n-1}` of the last step's start (the Adams–Bashforth volumes); empty otherwise
    /// and before the first step.
    #[serde(default)]
    pub volume_rate: Vec<f64>,
    /// The last step's `dt` (the Adams–Bashforth weights of an adaptive step); 0 before the
    /// first step.
    #[serde(default)]
    pub last_dt: f64,
    /// `(t, kinetic energy)` over the last unit of time (`time.steady_tolerance` compares the
    /// energy with its value one time unit back): a restart finds a steady state at the step
    /// the uninterrupted run does. Absent in older checkpoints: the history starts afresh.
    #[serde(default)]
    pub energy: Vec<(f64, f64)>,
    /// Moving particles with inflows: each inflow column's last particle depth
    /// (`time::open_flux`); empty otherwise.
    #[serde(default)]
    pub inflow_depth: Vec<f64>,
    /// Moving particles with open boundaries: the identity of the next particle created (their
    /// number changes, so the ids are not a permutation of `0..len`); 0 otherwise.
    #[serde(default)]
    pub next_id: u32,
}

impl Checkpoint {
    /// The state of `solver`, with the energy history `energy` (`(t, KE)`, oldest first) from
    /// its last entry at least `window` before the end on.
    pub fn of(
        cfg: &CaseSettings,
        solver: &Simulation,
        totals: &StepStats,
        (energy, window): (&[(f64, f64)], f64),
    ) -> Self {
        let t = energy.last().map_or(0.0, |e| e.0);
        let from = energy.iter().rposition(|e| t - e.0 >= window).unwrap_or(0);
        let p = &solver.particles;
        Self {
            format: FORMAT.into(),
            case: cfg.name.clone(),
            settings: solution_settings(cfg),
            dt: if cfg.adaptive.is_some() { 0.0 } else { cfg.dt },
            totals: *totals,
            step: solver.steps,
            t: solver.t,
            pos: p.pos.clone(),
            vel: p.vel.clone(),
            pressure: p.pressure.clone(),
            phi: p.phi.clone(),
            id: p.id.clone(),
            advection: p.advection.clone(),
            transport: p.transport.clone(),
            last_velocity: p.last_velocity.clone(),
            volumes: p.volumes.clone(),
            volume_rate: p.volume_rate.clone(),
            last_dt: solver.last_dt,
            energy: energy[from..].to_vec(),
            inflow_depth: solver.inflow.depth.clone(),
            next_id: solver.inflow.next_id,
        }
    }

    /// Writes it to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(
            path,
            serde_json::to_string(self)
                .expect("serialisable")
                .as_bytes(),
        )
    }

    /// Reads `path`; errors name the `--restart` flag.
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |m: String| Error::Argument {
            flag: format!("--restart {}", path.display()),
            message: m,
        };
        let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
        let format = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| v["format"].as_str().map(String::from));
        if format.as_deref() == Some(FORMAT_WITH_TEXT_SETTINGS) {
            return Err(bad(format!(
                "format `{FORMAT_WITH_TEXT_SETTINGS}` records its settings as text (isph before \
                 0.1 of 2026-12-20) and cannot be checked against the case: run it from the \
                 start"
            )));
        }
        let c: Checkpoint =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a checkpoint: {e}")))?;
        if c.format != FORMAT {
            return Err(bad(format!("format `{}`, expected `{FORMAT}`", c.format)));
        }
        Ok(c)
    }

    /// Puts the state into `solver` after checking that it belongs to this case and is a valid
    /// state; returns the iteration totals so far.
    pub fn restore(
        self,
        cfg: &CaseSettings,
        solver: &mut Simulation,
        path: &Path,
    ) -> Result<StepStats> {
        let bad = |m: String| Error::Argument {
            flag: format!("--restart {}", path.display()),
            message: m,
        };
        let mut differ = differences(&self.settings, &solution_settings(cfg));
        let dt = if cfg.adaptive.is_some() { 0.0 } else { cfg.dt };
        if self.dt != 0.0 && self.dt != dt {
            differ.push(format!(
                "the step dt = {:e} in the checkpoint, {dt:e} in the case",
                self.dt
            ));
        }
        if !differ.is_empty() {
            return Err(bad(format!(
                "written by another case: {}",
                differ.join("; ")
            )));
        }
        self.check_state(cfg, solver, &bad)?;
        let volume = solver.particles.volume;
        let id = if self.id.is_empty() {
            (0..self.pos.len() as u32).collect()
        } else {
            self.id
        };
        solver.particles = Particles {
            pos: self.pos,
            vel: self.vel,
            pressure: self.pressure,
            phi: self.phi,
            volume,
            id,
            // found again on x^n at the next step
            surface: Vec::new(),
            advection: self.advection,
            transport: self.transport,
            last_velocity: self.last_velocity,
            volumes: self.volumes,
            volume_rate: self.volume_rate,
        };
        if solver.model.open.is_some() {
            solver.inflow.depth = self.inflow_depth;
            solver.inflow.next_id = self.next_id;
        }
        solver.last_dt = self.last_dt;
        solver.t = self.t;
        solver.steps = self.step;
        Ok(self.totals)
    }

    /// Lengths match the case, values are finite, particles are inside the box, `t = step dt`.
    fn check_state(
        &self,
        cfg: &CaseSettings,
        solver: &Simulation,
        bad: &dyn Fn(String) -> Error,
    ) -> Result<()> {
        // with open boundaries moving particles come and go: the checkpoint's own count
        let open = solver.model.open.as_ref();
        let len = open.map_or(solver.particles.len(), |_| self.pos.len());
        let lens = [
            self.pos.len(),
            self.vel.len(),
            self.pressure.len(),
            self.phi.len(),
        ];
        let history = [
            self.advection.len(),
            self.transport.len(),
            self.last_velocity.len(),
            self.volumes.len(),
            self.volume_rate.len(),
        ];
        if lens.iter().any(|&l| l != len) || history.iter().any(|&h| h != 0 && h != len) {
            return Err(bad(format!(
                "holds {lens:?} values, the case has {len} particles"
            )));
        }
        if let Some(o) = open {
            self.check_open_state(o.columns(), len).map_err(bad)?;
        }
        let ids = if open.is_some() {
            self.next_id as usize
        } else {
            len
        };
        let mut seen = vec![false; if self.id.is_empty() { 0 } else { ids }];
        for &i in &self.id {
            match seen.get_mut(i as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(bad(format!("particle ids are not a permutation (id {i})"))),
            }
        }
        if !self.id.is_empty() && self.id.len() != len {
            return Err(bad(format!(
                "holds {} ids for {len} particles",
                self.id.len()
            )));
        }
        self.check_time(cfg).map_err(bad)?;
        let fields = self.pos.iter().chain(&self.vel).chain(&self.advection);
        let fields = fields.chain(&self.transport).chain(&self.last_velocity);
        let fields = fields.flat_map(|v| v.to_array());
        let fields = fields.chain(self.energy.iter().flat_map(|&(t, e)| [t, e]));
        let scalars = self
            .pressure
            .iter()
            .chain(&self.phi)
            .chain(&self.volume_rate);
        if !fields.chain(scalars.copied()).all(|v| v.is_finite()) {
            return Err(bad("holds a value that is not finite".into()));
        }
        if self.volumes.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(bad("holds a volume that is not positive".into()));
        }
        let d = &solver.model.domain;
        let outside = self
            .pos
            .iter()
            .position(|p| (0..2).any(|a| p[a] < d.lo[a] - 1e-9 || p[a] > d.hi[a] + 1e-9));
        if let Some(i) = outside {
            let msg = format!(
                "particle {i} at {:?} is outside the domain",
                self.pos[i].to_array()
            );
            return Err(bad(msg));
        }
        if let Some((i, wall)) = in_a_wall(&self.pos, cfg, solver) {
            let msg = format!(
                "particle {i} at {:?} is inside the solid behind wall `{wall}`, not in the fluid",
                self.pos[i].to_array()
            );
            return Err(bad(msg));
        }
        Ok(())
    }

    /// With open boundaries: one depth per inflow column, each finite, ids for every particle.
    fn check_open_state(&self, columns: usize, len: usize) -> std::result::Result<(), String> {
        if self.inflow_depth.len() != columns {
            let n = self.inflow_depth.len();
            return Err(format!(
                "holds {n} inflow depths, the case's inflows have {columns} columns"
            ));
        }
        if self.inflow_depth.iter().any(|d| !d.is_finite()) {
            return Err("holds an inflow depth that is not finite".into());
        }
        if self.id.len() != len {
            return Err(format!("holds {} ids for {len} particles", self.id.len()));
        }
        Ok(())
    }

    /// `t` and `step` fit the case: finite, `0 <= t <= t_end`, at most [`MAX_STEPS`] steps of
    /// at most `dt` each (adaptive steps), exactly `t = step dt` (fixed steps), `last_dt` a
    /// step that could have been taken.
    fn check_time(&self, cfg: &CaseSettings) -> std::result::Result<(), String> {
        let (t, step, dt) = (num(self.t), self.step, cfg.dt);
        if !self.t.is_finite() || self.t < 0.0 || (step == 0) != (self.t == 0.0) {
            return Err(format!("has t = {t} at step {step}"));
        }
        if cfg.adaptive.is_none() && step > cfg.n_steps() {
            let n = cfg.n_steps();
            return Err(format!("is at step {step}, past the case's {n} steps"));
        }
        if step as f64 > MAX_STEPS {
            return Err(format!(
                "is at step {step}, past the limit of {MAX_STEPS:.0e} steps"
            ));
        }
        if self.t > cfg.t_end * (1.0 + 1e-9) {
            let t_end = cfg.t_end;
            return Err(format!("has t = {t}, past the case's time.t_end = {t_end}"));
        }
        // adaptive steps: t is whatever the steps added up to, each at most dt
        let exact = (self.t - step as f64 * dt).abs() <= 1e-9 * cfg.t_end;
        let possible = self.t <= step as f64 * dt * (1.0 + 1e-9);
        let fits = if cfg.adaptive.is_some() {
            possible
        } else {
            exact
        };
        if !fits {
            return Err(format!("has t = {t} at step {step} (dt = {dt})"));
        }
        let last = self.last_dt;
        if !(last.is_finite() && last >= 0.0 && last <= dt * (1.0 + 1e-9)) {
            let last = num(last);
            return Err(format!("has a last step of {last} (dt = {dt})"));
        }
        Ok(())
    }
}

/// A number for a message: plain in [1e-4, 1e6), else in `e` notation (never 300 digits).
fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// The first particle (and the wall) on the solid side of a wall: beyond a mirror wall's line,
/// or on the outer side of its nearest wall marker (whose normal points away from the fluid),
/// as a particle inside a cylinder is.
fn in_a_wall(pos: &[Vec2], cfg: &CaseSettings, solver: &Simulation) -> Option<(usize, String)> {
    use rayon::prelude::*;
    let markers = &cfg.flow.markers.markers;
    // with markers the boundaries are their tangent lines, each seen only near its marker
    let lines = match markers.is_empty() {
        true => &solver.model.boundaries[..],
        false => &[],
    };
    let lookup = NearestMarker::new(markers, &solver.model.domain);
    let beyond = |p: &Vec2| -> Option<String> {
        if let Some(b) = lines.iter().find(|b| b.inside_distance(*p) < -1e-9) {
            return Some(b.name.clone());
        }
        let nearest = lookup.nearest(*p)?;
        let wall = || cfg.flow.walls.get(nearest.wall).map(|w| w.name.clone());
        ((*p - nearest.pos).dot(nearest.normal) > 1e-9)
            .then(wall)
            .flatten()
    };
    pos.par_iter()
        .enumerate()
        .find_first(|(_, p)| beyond(p).is_some())
        .and_then(|(i, p)| beyond(p).map(|w| (i, w)))
}
