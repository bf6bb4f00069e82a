//! Restart files: the solver state at a step, written atomically next to the outputs, from
//! which `isph run --restart` continues bit for bit.

use crate::case::settings::CaseSettings;
use crate::error::{Error, Result};
use crate::io::output::write_atomic;
use crate::sph::particles::Particles;
use crate::time::step::Solver;
use std::path::Path;

const FORMAT: &str = "isph-checkpoint-1";

/// The state of a run after `step` steps.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// File format tag.
    pub format: String,
    /// Case name, resolution and step of the run that wrote it (checked on restart).
    pub case: String,
    /// `resolution.n`.
    pub n: usize,
    /// `kernel.k`.
    pub k: f64,
    /// `time.dt`.
    pub dt: f64,
    /// Steps done.
    pub step: usize,
    /// Time reached.
    pub t: f64,
    /// Positions.
    pub pos: Vec<[f64; 2]>,
    /// Velocities.
    pub vel: Vec<[f64; 2]>,
    /// `p^{n-1/2}` (needed by PMII).
    pub pressure: Vec<f64>,
    /// `phi^n` (needed by the wall condition of `u*`).
    pub phi: Vec<f64>,
}

impl Checkpoint {
    /// The state of `solver`.
    pub fn of(cfg: &CaseSettings, solver: &Solver) -> Self {
        let p = &solver.particles;
        Self {
            format: FORMAT.into(),
            case: cfg.name.clone(),
            n: cfg.n,
            k: cfg.k,
            dt: cfg.dt,
            step: solver.steps,
            t: solver.t,
            pos: p.pos.clone(),
            vel: p.vel.clone(),
            pressure: p.pressure.clone(),
            phi: p.phi.clone(),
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
        let c: Checkpoint =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a checkpoint: {e}")))?;
        if c.format != FORMAT {
            return Err(bad(format!("format `{}`, expected `{FORMAT}`", c.format)));
        }
        Ok(c)
    }

    /// Puts the state into `solver` after checking that it belongs to this case.
    pub fn restore(self, cfg: &CaseSettings, solver: &mut Solver, path: &Path) -> Result<()> {
        let bad = |m: String| Error::Argument {
            flag: format!("--restart {}", path.display()),
            message: m,
        };
        if (self.n, self.k, self.dt) != (cfg.n, cfg.k, cfg.dt) {
            let msg = format!(
                "written with n = {}, k = {}, dt = {}; the case has n = {}, k = {}, dt = {}",
                self.n, self.k, self.dt, cfg.n, cfg.k, cfg.dt
            );
            return Err(bad(msg));
        }
        let len = solver.particles.len();
        let lens = [
            self.pos.len(),
            self.vel.len(),
            self.pressure.len(),
            self.phi.len(),
        ];
        if lens.iter().any(|&l| l != len) {
            return Err(bad(format!(
                "holds {lens:?} values, the case has {len} particles"
            )));
        }
        if self.step > cfg.n_steps() {
            return Err(bad(format!(
                "is at step {}, past the case's {} steps",
                self.step,
                cfg.n_steps()
            )));
        }
        let volume = solver.particles.volume;
        solver.particles = Particles {
            pos: self.pos,
            vel: self.vel,
            pressure: self.pressure,
            phi: self.phi,
            volume,
        };
        solver.t = self.t;
        solver.steps = self.step;
        Ok(())
    }
}
