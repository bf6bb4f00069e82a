//! A simulation stepped on several ranks against the serial run (feature `mpi`, issue 21
//! item 5): `parallel::simulation::RankSimulation` on P ranks and `time::step::Simulation` on
//! one, both from the same case at a solver tolerance of 1e-12.
//!
//! ```text
//! cargo build --release --features mpi --example mpi_step
//! mpirun -np 3 target/release/examples/mpi_step
//! ```
//!
//! For the fixed-particle cases shipped (Taylor–Green on Eulerian particles: periodic, quartic
//! operators; the cavity and Taylor–Couette on Eulerian particles: mirror and curved-wall
//! images), 20 steps; every rank runs the serial simulation too (the cases are small) and
//! compares its own particles by id: the velocity, the pressure and `phi` (whose constant
//! depends on the pinned row, serial index 0 against global row 0: compared with the mean
//! removed) relative to each field's largest value over all particles. The serial and the
//! distributed solves stop at a relative residual of 1e-12 with different preconditioners
//! (IC(0) or a direct factor against BoomerAMG), so the runs differ by the tolerance times
//! the systems' condition numbers, accumulated over the steps: the bound 1e-8 of the issue.
//! Refusals: moving particles and a free surface stop with the key named. Rank 0 prints one
//! line per check; the exit code is 1 on a failure.

use checks::{exit_code, Checks};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::parallel::comm::{self, Mpi};
use isph::parallel::simulation::RankSimulation;
use isph::parallel::systems::Ranks;
use isph::run::distributed::run_distributed;
use isph::run::RunOptions;
use isph::time::step::Simulation;
use std::collections::HashMap;
use std::path::Path;
use std::process::ExitCode;

#[path = "../mpi_common/checks.rs"]
mod checks;
mod pieces;

/// The cases, their resolutions and a setting.
const CASES: [(&str, usize, Option<&str>); 6] = [
    ("taylor_green_eulerian", 16, None),
    ("cavity_eulerian", 16, None),
    ("taylor_couette_eulerian", 8, None),
    ("taylor_green_ale", 16, None),
    ("cavity", 16, Some("particles.motion=\"ale\"")),
    ("taylor_couette", 8, Some("particles.motion=\"ale\"")),
];

/// Steps per case.
const STEPS: usize = 20;

/// The largest relative difference allowed (issue 21).
const BOUND: f64 = 1e-8;

fn main() -> ExitCode {
    exit_code("mpi_step", run())
}

fn run() -> isph::Result<usize> {
    let mpi = Mpi::init()?;
    let hypre = mpi.hypre()?;
    let ranks = Ranks {
        hypre: &hypre,
        comm: mpi.world(),
    };
    let mut checks = Checks::new(mpi.world());
    for (name, n, setting) in CASES {
        one_case(&mut checks, ranks, (name, setting), n)?;
    }
    refusals(&mut checks, ranks)?;
    // fixed and moving particles: the outputs and checkpoints hold the positions
    for name in ["taylor_green_eulerian", "taylor_green_ale"] {
        whole_run(&mut checks, ranks, name, &[])?;
        restarts(&mut checks, ranks, name)?;
    }
    // adaptive steps, the advective condition binding (the largest step 0.05, four times
    // cfl 0.2's): rank 0's step from its gathered view, on every rank
    let adaptive = ["time.adaptive=true", "time.dt=0.05"];
    whole_run(&mut checks, ranks, "taylor_green_ale", &adaptive)?;
    Ok(checks.finish("mpi step"))
}

fn settings(name: &str, extra: &[String]) -> isph::Result<CaseSettings> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("cases/{name}.toml"));
    CaseSettings::load(&path, extra)
}

fn one_case(
    checks: &mut Checks,
    ranks: Ranks,
    (name, setting): (&str, Option<&str>),
    n: usize,
) -> isph::Result<()> {
    let mut extra = vec![
        format!("resolution.n={n}"),
        "solver.tolerance=1e-12".to_string(),
    ];
    extra.extend(setting.map(String::from));
    let s = setup(&settings(name, &extra)?);
    let mut serial = Simulation::new(s.model.clone(), s.particles.clone());
    let mut mine = RankSimulation::new(ranks, s.model, &s.particles, name)?;
    // moving particles: the cuts balanced again at every step (the default 1.1 is not reached
    // in 20 steps), which must not change the results
    let moving = !mine.model.params.motion.is_fixed();
    if moving {
        mine.rebalance_above = 0.0;
    }
    for _ in 0..STEPS {
        serial.step()?;
        mine.step()?;
    }
    let at: HashMap<u32, usize> = (serial.particles.id.iter().enumerate())
        .map(|(k, &id)| (id, k))
        .collect();
    let theirs: Vec<usize> = mine.owned.id.iter().map(|id| at[id]).collect();
    let p = &serial.particles;
    let velocity = difference(
        (&mine.owned.vel, &p.vel),
        &theirs,
        |v: &Vec2| v.x.abs().max(v.y.abs()),
        |a, b| (a.x - b.x).abs().max((a.y - b.y).abs()),
    );
    let pressure = difference(
        (&mine.owned.pressure, &p.pressure),
        &theirs,
        |v: &f64| v.abs(),
        |a, b| (a - b).abs(),
    );
    let serial_mean = p.phi.iter().sum::<f64>() / p.phi.len() as f64;
    let total = comm::sum(checks.comm, mine.owned.phi.iter().sum());
    let mean = total / mine.numbering().n() as f64;
    let phi_mine: Vec<f64> = mine.owned.phi.iter().map(|v| v - mean).collect();
    let phi_serial: Vec<f64> = p.phi.iter().map(|v| v - serial_mean).collect();
    let phi = difference(
        (&phi_mine, &phi_serial),
        &theirs,
        |v: &f64| v.abs(),
        |a, b| (a - b).abs(),
    );
    // positions (moving particles) in spacings
    let d = &serial.model.domain;
    let moved = (mine.owned.pos.iter().zip(&theirs))
        .fold(0.0f64, |m, (x, &k)| m.max(d.min_image(*x, p.pos[k]).norm()));
    let position = (moved, serial.model.dx);
    let worst = [velocity, pressure, phi, position].map(|(d, s)| {
        let (d, s) = (comm::max(checks.comm, d), s);
        d / s
    });
    let label = setting.map_or(String::new(), |s| format!(", {s}"));
    let detail = format!(
        "{name} (n = {n}{label}, {} particles, {STEPS} steps): velocity {:.1e}, pressure \
         {:.1e}, phi {:.1e} relative, positions {:.1e} dx; {} rebalances",
        p.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        mine.rebalances
    );
    // moving particles were rebalanced at every step but the first
    let rebalanced = !moving || mine.rebalances == STEPS - 1;
    let ok = worst.iter().all(|w| *w <= BOUND) && rebalanced;
    checks.check("fields = serial to 1e-8 relative", ok, &detail);
    Ok(())
}

/// The largest difference of this rank's values `mine` from the serial ones at `theirs`,
/// and the largest serial value over all particles, by `size` and `apart`.
fn difference<T>(
    (mine, serial): (&[T], &[T]),
    theirs: &[usize],
    size: impl Fn(&T) -> f64,
    apart: impl Fn(&T, &T) -> f64,
) -> (f64, f64) {
    let d = (mine.iter().zip(theirs)).fold(0.0f64, |m, (a, &k)| m.max(apart(a, &serial[k])));
    let s = serial.iter().fold(0.0f64, |m, v| m.max(size(v)));
    (d, s)
}

/// Moving particles and a free surface are refused with their key named (exit 2 in a run).
fn refusals(checks: &mut Checks, ranks: Ranks) -> isph::Result<()> {
    for (name, key) in [
        ("taylor_green", "particles.motion"),
        ("hydrostatic", "particles.motion"),
    ] {
        let s = setup(&settings(name, &["resolution.n=10".to_string()])?);
        let refused = match RankSimulation::new(ranks, s.model, &s.particles, name) {
            Err(isph::Error::Config { key: k, .. }) => k == key,
            _ => false,
        };
        checks.check(&format!("{name} refused naming `{key}`"), refused, name);
    }
    Ok(())
}

/// `isph run` of the case `name` on P ranks (`run::distributed`): rank 0 writes the run's
/// outputs, and its summary's errors (at the gathered positions) are the serial run's to
/// 1e-8 relative (n = 16, 20 steps).
fn whole_run(checks: &mut Checks, ranks: Ranks, name: &str, setting: &[&str]) -> isph::Result<()> {
    let extra = [
        "resolution.n=16",
        "time.t_end=0.25",
        "time.cfl=0.2",
        "solver.tolerance=1e-12",
        "output.interval=10",
        "output.vtk_format=\"ascii\"",
    ];
    let extra: Vec<String> = extra
        .iter()
        .chain(setting)
        .map(ToString::to_string)
        .collect();
    let cfg = settings(name, &extra)?;
    let dir = std::env::temp_dir().join(format!("isph_mpi_step_{}", std::process::id()));
    let serial_dir = dir.join("serial");
    let root = checks.rank() == 0;
    if root {
        std::fs::create_dir_all(&serial_dir).map_err(|e| isph::Error::Distributed {
            message: format!("{}: {e}", dir.display()),
        })?;
    }
    let opts = RunOptions {
        out: root.then(|| dir.clone()),
        ..RunOptions::default()
    };
    let summary = run_distributed(&cfg, &opts, ranks)?;
    let serial_opts = RunOptions {
        out: root.then(|| serial_dir.clone()),
        ..RunOptions::default()
    };
    let serial = isph::run::run_here(&cfg, &serial_opts)?;
    let (ok, detail) = match summary {
        None => (true, String::new()),
        Some(s) => {
            let files = [
                "summary.json",
                "errors.csv",
                "steps.csv",
                &format!("{name}.pvd"),
            ]
            .map(String::from);
            let missing: Vec<String> = (files.into_iter())
                .filter(|f| !dir.join(f).exists())
                .collect();
            let (a, b) = (s.velocity_error_rms, serial.velocity_error_rms);
            let relative = match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() / b,
                _ => f64::INFINITY,
            };
            let same_steps = s.n_steps == serial.n_steps;
            let pieces = pieces::check(name, &dir, &serial_dir, checks.size(), BOUND);
            let _ = std::fs::remove_dir_all(&dir);
            let ok = missing.is_empty() && relative <= BOUND && same_steps && pieces.is_none();
            let detail = format!(
                "{name} {}: {} steps (serial {}), velocity error {a:?} against {b:?} \
                 ({relative:.1e} relative), missing outputs {missing:?}, pieces {}",
                setting.join(" "),
                s.n_steps,
                serial.n_steps,
                pieces.as_deref().unwrap_or("= the serial frame")
            );
            (ok, detail)
        }
    };
    checks.check(
        "isph run on the ranks = the serial run, outputs on rank 0, a .pvtu piece per rank",
        ok,
        &detail,
    );
    Ok(())
}

/// The restart check's case `name` at `t_end` (n = 16, 10 steps to `t = 0.125`).
fn restart_case(name: &str, t_end: f64) -> isph::Result<CaseSettings> {
    let extra = [
        "resolution.n=16".to_string(),
        format!("time.t_end={t_end}"),
        "time.cfl=0.2".to_string(),
        "solver.tolerance=1e-12".to_string(),
    ];
    settings(name, &extra)
}

/// A run on P ranks restarted from its own checkpoint ends where the straight run on P ranks
/// ends, bit for bit; restarted from a serial run's checkpoint, within 1e-8 relative.
fn restarts(checks: &mut Checks, ranks: Ranks, name: &str) -> isph::Result<()> {
    let (whole, half) = (restart_case(name, 0.25)?, restart_case(name, 0.125)?);
    let straight = run_distributed(&whole, &RunOptions::default(), ranks)?;
    let root = checks.rank() == 0;
    let base = std::env::temp_dir().join(format!("isph_mpi_step_restart_{}", checks.size()));
    let folder = |name: &str| -> isph::Result<std::path::PathBuf> {
        let dir = base.join(name);
        if root {
            std::fs::create_dir_all(&dir).map_err(|e| isph::Error::Distributed {
                message: format!("{}: {e}", dir.display()),
            })?;
        }
        Ok(dir)
    };
    let (own, serial) = (folder("ranks")?, folder("serial")?);
    let to = |dir: &std::path::Path| RunOptions {
        out: root.then(|| dir.to_path_buf()),
        ..RunOptions::default()
    };
    run_distributed(&half, &to(&own), ranks)?;
    if root {
        isph::run::run_here(&half, &to(&serial))?;
    }
    // every rank waits for rank 0's checkpoints
    comm::agree(checks.comm, None)?;
    let from = |dir: &std::path::Path| RunOptions {
        restart: Some(dir.join("checkpoint.json")),
        ..RunOptions::default()
    };
    let again = run_distributed(&whole, &from(&own), ranks)?;
    let from_serial = run_distributed(&whole, &from(&serial), ranks)?;
    if root {
        let _ = std::fs::remove_dir_all(&base);
    }
    let error = |s: &Option<isph::run::Summary>| s.as_ref().and_then(|s| s.velocity_error_rms);
    let (a, b, c) = (error(&straight), error(&again), error(&from_serial));
    let same = a.map(f64::to_bits) == b.map(f64::to_bits);
    let near = match (a, c) {
        (Some(a), Some(c)) => (a - c).abs() <= BOUND * a,
        _ => !root,
    };
    let detail = format!("{name}: velocity error {a:?} straight, {b:?} restarted");
    checks.check(
        "restarted from its own checkpoint = straight, bit for bit",
        same,
        &detail,
    );
    let detail = format!("{name}: velocity error {a:?} straight, {c:?} from the serial checkpoint");
    checks.check(
        "restarted from a serial checkpoint = straight to 1e-8",
        near,
        &detail,
    );
    Ok(())
}
