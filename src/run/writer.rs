//! The output writer of a run: the folder's files (ParaView series, probes, wall loads, the
//! per-step tables, checkpoints) and the per-step rows.

use super::loads_now;
use super::summary::Summary;
use crate::case::settings::CaseSettings;
use crate::error::Result;
use crate::flows::exact::ExactSolution;
use crate::flows::loads::{loads_csv_rows, LOADS_HEADER};
use crate::io::checkpoint::Checkpoint;
use crate::io::history::{resume_csv, ErrorRow, StepRow, StepTable, TableRow};
use crate::io::markers_vtk::markers_vtu;
use crate::io::output::{profile_csv, write_atomic};
use crate::io::probes::{probe_rows, sample, PROBE_HEADER};
use crate::io::run_folder::RunFolder;
use crate::io::surface::{surface_rows, SURFACE_HEADER};
use crate::io::units::Scales;
use crate::io::vtk::Series;
use crate::time::model::StepStats;
use crate::time::step::Simulation;
use std::path::{Path, PathBuf};

/// `row_<i>.vtu` of the current configuration, `i` a particle identity.
pub(super) fn write_row(solver: &Simulation, id: usize, dir: &Path, length: f64) -> Result<()> {
    let p = &solver.particles;
    let m = &solver.model;
    let i = p.id.iter().position(|&k| k as usize == id).unwrap_or(id);
    let conf = crate::sph::neighbourhood::Neighbourhood::new(
        p.pos.clone(),
        &m.domain,
        &m.boundaries,
        &m.images,
        &m.kernel,
        p.volume,
    );
    let text = crate::io::markers_vtk::row_vtu(&conf, &p.id, i, length);
    write_atomic(&dir.join(format!("row_{id}.vtu")), text.as_bytes())
}

/// `sum_i V |u_i|^2 / 2` (dimensionless).
pub(super) fn kinetic_energy(solver: &Simulation) -> f64 {
    let p = &solver.particles;
    0.5 * p.volume * p.vel.iter().map(|u| u.norm_squared()).sum::<f64>()
}

/// Where a run writes, and in which units.
pub(super) struct Writer {
    pub(super) _folder: RunFolder,
    pub(super) dir: PathBuf,
    pub(super) series: Option<Series>,
    pub(super) scales: Scales,
    /// `errors.csv` so far (with an exact solution).
    pub(super) history: StepTable<ErrorRow>,
    /// `steps.csv` so far.
    pub(super) steps: StepTable<StepRow>,
    /// `walls.csv` so far (walls with markers only).
    pub(super) loads: Option<String>,
    /// Each probe's CSV so far.
    pub(super) probes: Vec<String>,
    /// `surface.csv` so far (free-surface cases only).
    pub(super) surface: Option<String>,
}

impl Writer {
    /// The writer of a run into `dir`. `resume_from`: the step of a checkpoint in `dir` itself
    /// the run continues from; every history there (per-step tables, probes, wall loads, the
    /// surface, the ParaView series) is kept up to and including that step, so the folder ends
    /// as an uninterrupted run's. Otherwise (a new run, or a restart into another folder) the
    /// folder starts afresh.
    /// `pieces`: the ParaView frames' pieces (the ranks of a run on several, 1 otherwise).
    pub(super) fn new(
        dir: &Path,
        cfg: &CaseSettings,
        resume_from: Option<usize>,
        pieces: usize,
    ) -> Result<Self> {
        let folder = RunFolder::claim(dir, &cfg.name, resume_from.is_some())?;
        let scales = Scales::of(cfg);
        if !cfg.flow.markers.markers.is_empty() {
            let text = markers_vtu(&cfg.flow.markers, scales.length, scales.velocity);
            write_atomic(&dir.join("markers.vtu"), text.as_bytes())?;
        }
        // nothing is kept from a folder without a checkpoint of ours
        let (step, keep) = (resume_from.unwrap_or(0), resume_from.is_some());
        let kept = |file: &str, header: &str| match keep {
            true => resume_csv(&dir.join(file), header, step),
            false => header.to_string(),
        };
        let series = cfg.vtk.then(|| match keep {
            true => Series::resume(dir, &cfg.name, cfg.vtk_format, step),
            false => Series::new(dir, &cfg.name, cfg.vtk_format),
        });
        let series = series.map(|s| s.with_pieces(pieces));
        fn table<R: TableRow>(dir: &Path, keep: bool, step: usize) -> StepTable<R> {
            match keep {
                true => StepTable::resume(&dir.join(R::FILE), step),
                false => StepTable::new(),
            }
        }
        Ok(Self {
            _folder: folder,
            dir: dir.to_path_buf(),
            series,
            scales,
            history: table(dir, keep, step),
            steps: table(dir, keep, step),
            loads: (!cfg.flow.markers.markers.is_empty()).then(|| kept("walls.csv", LOADS_HEADER)),
            probes: cfg
                .probes
                .iter()
                .map(|p| kept(&format!("probe_{}.csv", p.name), PROBE_HEADER))
                .collect(),
            surface: cfg
                .free_surface
                .map(|_| kept("surface.csv", SURFACE_HEADER)),
        })
    }

    /// A ParaView frame, the error history so far and the restart file.
    pub(super) fn frame(
        &mut self,
        cfg: &CaseSettings,
        solver: &Simulation,
        totals: &StepStats,
        energy: &[(f64, f64)],
    ) -> Result<()> {
        // the particles in output units, copied only when a frame or the surface needs them
        let scaled = (self.series.is_some() || self.surface.is_some())
            .then(|| self.scales.particles(&solver.particles));
        let t = solver.t * self.scales.time;
        if let (Some(ser), Some(scaled)) = (self.series.as_mut(), &scaled) {
            ser.write(solver.steps, t, scaled)?;
        }
        if let (Some(csv), Some(scaled)) = (self.surface.as_mut(), &scaled) {
            let reach = solver.model.kernel.support() * self.scales.length;
            csv.push_str(&surface_rows(solver.steps, t, scaled, reach));
            write_atomic(&self.dir.join("surface.csv"), csv.as_bytes())?;
        }
        self.write_tables()?;
        for (probe, csv) in cfg.probes.iter().zip(&mut self.probes) {
            let p = &solver.particles;
            let (m, t) = (&solver.model, solver.t);
            let values = sample(probe, &p.pos, &p.vel, &p.pressure, &m.domain, &m.kernel);
            csv.push_str(&probe_rows(solver.steps, t, probe, &values));
            let file = self.dir.join(format!("probe_{}.csv", probe.name));
            write_atomic(&file, csv.as_bytes())?;
        }
        if let Some(csv) = self.loads.as_mut() {
            csv.push_str(&loads_csv_rows(
                solver.steps,
                solver.t,
                &loads_now(cfg, solver),
            ));
            write_atomic(&self.dir.join("walls.csv"), csv.as_bytes())?;
        }
        let history = (energy, super::STEADY_WINDOW);
        Checkpoint::of(cfg, solver, totals, history).write(&self.dir.join("checkpoint.json"))
    }

    /// `errors.csv` and `steps.csv` so far.
    pub(super) fn write_tables(&self) -> Result<()> {
        if !self.history.is_empty() {
            self.history.write(&self.dir)?;
        }
        if !self.steps.is_empty() {
            self.steps.write(&self.dir)?;
        }
        Ok(())
    }

    /// `profile.csv` and `summary.json`.
    pub(super) fn finish(
        &self,
        summary: &Summary,
        solver: &Simulation,
        exact: Option<&dyn ExactSolution>,
    ) -> Result<()> {
        if let Some(e) = exact {
            let (l, v) = (self.scales.length, self.scales.velocity);
            let p = &solver.particles.in_id_order();
            let rows: Vec<_> = p
                .pos
                .iter()
                .zip(&p.vel)
                .map(|(x, u)| [x.x * l, x.y * l, u.x * v, e.velocity(*x, solver.t).x * v])
                .collect();
            write_atomic(&self.dir.join("profile.csv"), &profile_csv(&rows))?;
        }
        let json = serde_json::to_string_pretty(summary).expect("summary serialises");
        write_atomic(&self.dir.join("summary.json"), json.as_bytes())
    }
}

/// The row of `steps.csv` after step `step` of size `dt`.
pub(super) fn step_row(solver: &Simulation, step: usize, dt: f64, st: &StepStats) -> StepRow {
    let p = &solver.particles;
    let speed = p.vel.iter().map(|u| u.x.hypot(u.y)).fold(0.0, f64::max);
    let (x_min, x_max, y_max) = p.pos.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
        |(a, b, c), x| (a.min(x.x), b.max(x.x), c.max(x.y)),
    );
    StepRow {
        step,
        t: solver.t,
        dt,
        surface_particles: st.surface_particles,
        max_speed: speed,
        x_min,
        x_max,
        y_max,
        max_divergence: st.max_divergence,
        kinetic_energy: kinetic_energy(solver),
        potential_energy: potential_energy(solver),
        particles: p.len(),
    }
}

/// `-sum_i V g . x_i` (dimensionless, like the kinetic energy; zero without gravity): with the
/// kinetic energy, the energy budget of a free-surface flow.
pub(super) fn potential_energy(solver: &Simulation) -> f64 {
    let (p, g) = (&solver.particles, solver.model.gravity);
    -p.volume * p.pos.iter().map(|&x| g.dot(x)).sum::<f64>()
}
