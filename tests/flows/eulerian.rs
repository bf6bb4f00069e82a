//! Eulerian particles (`particles.motion = "eulerian"`, docs/eulerian.md): fixed particles with
//! the advection term. Second order in time by self-convergence, second order in space on
//! Taylor–Green against the exact solution, and equal to frozen particles where the advection
//! term vanishes. Every bound comes from the exact solution or the expected order.

use crate::common::{case_path, ghia_deviation, orders, run_case, K_ROOT};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::time::step::Simulation;

/// METHOD.md's operators at the lattice root, PMII, Eulerian particles, the direct solver.
fn eulerian(list: &[&str]) -> Vec<String> {
    let base = [
        "particles.motion=eulerian".to_string(),
        "particles.shifting=none".to_string(),
        "kernel.operators=standard".to_string(),
        format!("kernel.k={K_ROOT}"),
        "time.scheme=pmii".to_string(),
        "solver.preconditioner=direct".to_string(),
    ];
    base.into_iter()
        .chain(list.iter().map(|s| s.to_string()))
        .collect()
}

/// Velocity and pressure per particle (identity order) of `case` at its end time `t^N`: the
/// pressure, computed at the half steps, extrapolated as `(3 p^{N-1/2} - p^{N-3/2}) / 2`
/// (second order), so that runs with different steps compare at the same time.
fn final_fields(case: &str, sets: &[String]) -> (Vec<Vec2>, Vec<f64>) {
    let cfg = CaseSettings::load(&case_path(case), sets).expect("valid case");
    let s = setup(&cfg);
    let mut solver = Simulation::new(s.model, s.particles);
    let mut before = Vec::new();
    for _ in 0..cfg.n_steps() {
        before = solver.particles.in_id_order().pressure;
        solver.step().expect("step");
    }
    let p = solver.particles.in_id_order();
    let pressure = p.pressure.iter().zip(&before);
    (p.vel, pressure.map(|(a, b)| 1.5 * a - 0.5 * b).collect())
}

fn rms<T>(a: &[T], b: &[T], diff: impl Fn(&T, &T) -> f64) -> f64 {
    let s: f64 = a.iter().zip(b).map(|(x, y)| diff(x, y).powi(2)).sum();
    (s / a.len() as f64).sqrt()
}

/// Self-convergence in `dt` at N = 20 to t = 0.2, particle by particle, against a run with a
/// step 32 times smaller: with PMII velocity and pressure differences fall as `dt^2` (orders at
/// least 1.9). A first-order advection (forward Euler in place of Adams–Bashforth) fails this, and
/// so does PMIII (`q = 0`, measured orders 1.0-1.1: `u*` carries `dt grad phi`, whose discrete
/// Laplacian in (5.1) is not a gradient the projection removes), which is why the Eulerian
/// cases run PMII. Both advection schemes: Adams–Bashforth (E.3) and Heun's predictor–corrector
/// (E.5), the latter from `dt = 0.01` (from 0.02 to 0.01 its pressure measured order 1.81, then
/// 1.99: the largest step is not yet in the asymptotic range).
#[test]
fn taylor_green_is_second_order_in_time() {
    for (advection, dt0) in [("adams_bashforth", 0.02), ("heun", 0.01)] {
        let scheme = "pmii";
        // dt = t_end / ceil(t_end / (cfl dx)) with dx = 0.05, max |u_0| = 1: cfl 0.4 is
        // dt = 0.02 (10 steps)
        let run = |dt: f64| {
            let extra = [
                "resolution.n=20".to_string(),
                "time.t_end=0.2".to_string(),
                format!("time.cfl={}", dt / 0.05),
                format!("time.scheme={scheme}"),
                format!("time.advection={advection}"),
            ];
            let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
            final_fields("cases/taylor_green.toml", &eulerian(&extra))
        };
        let (u_ref, p_ref) = run(dt0 / 32.0);
        let (mut du, mut dp) = (Vec::new(), Vec::new());
        for dt in [dt0, dt0 / 2.0, dt0 / 4.0] {
            let (u, p) = run(dt);
            du.push(rms(&u, &u_ref, |a, b| (a[0] - b[0]).hypot(a[1] - b[1])));
            dp.push(rms(&p, &p_ref, |a, b| a - b));
        }
        let (ou, op) = (orders(&du), orders(&dp));
        eprintln!("{advection}: velocity {du:?} orders {ou:?}; pressure {dp:?} orders {op:?}");
        assert!(ou.iter().all(|&o| o >= 1.9), "{advection} velocity {ou:?}");
        assert!(op.iter().all(|&o| o >= 1.9), "{advection} pressure {op:?}");
    }
}

/// Relative velocity and pressure errors of Taylor–Green at t = 2 for each N.
fn taylor_green_errors(ns: &[usize]) -> (Vec<f64>, Vec<f64>) {
    ns.iter()
        .map(|n| {
            let n = format!("resolution.n={n}");
            let s = run_case("cases/taylor_green.toml", &eulerian(&[&n]));
            let v = s.velocity_error_rms_relative;
            let p = s.pressure_error_rms_relative;
            (v.expect("moving fluid"), p.expect("non-zero pressure"))
        })
        .unzip()
}

/// Second order in space at t = 2 (the exact field has decayed to 0.2 of its start): from
/// N = 25 to 50 both errors fall by at least `2^1.95`, and the pressure's relative RMS is at
/// most twice the velocity's. Without the advection term the pressure error is O(1).
#[test]
fn taylor_green_is_second_order_in_space() {
    let (v, p) = taylor_green_errors(&[25, 50]);
    let (ov, op) = (orders(&v), orders(&p));
    eprintln!("velocity {v:?} orders {ov:?}; pressure {p:?} orders {op:?}");
    assert!(ov[0] >= 1.95 && op[0] >= 1.95, "orders {ov:?} {op:?}");
    for (pv, pp) in v.iter().zip(&p) {
        assert!(*pp <= 2.0 * pv, "pressure {pp} against velocity {pv}");
    }
}

/// The same to N = 100 (about a minute).
#[test]
#[ignore]
fn taylor_green_is_second_order_in_space_to_n_100() {
    let (v, p) = taylor_green_errors(&[25, 50, 100]);
    let (ov, op) = (orders(&v), orders(&p));
    eprintln!("velocity {v:?} orders {ov:?}; pressure {p:?} orders {op:?}");
    assert!(ov.iter().chain(&op).all(|&o| o >= 1.95), "{ov:?} {op:?}");
    for (pv, pp) in v.iter().zip(&p) {
        assert!(*pp <= 2.0 * pv, "pressure {pp} against velocity {pv}");
    }
}

/// Where the advection term vanishes (parallel flows: `u = (u(y), 0)`), Eulerian particles give
/// the frozen particles' results: Poiseuille and Couette errors agree to round-off.
#[test]
fn parallel_flows_equal_the_frozen_ones() {
    for case in ["cases/poiseuille.toml", "cases/couette.toml"] {
        let with = |motion: &str| {
            let sets = [
                format!("particles.motion={motion}"),
                "resolution.n=20".to_string(),
            ];
            run_case(case, &sets).velocity_error_rms.expect("exact")
        };
        let (frozen, eulerian) = (with("frozen"), with("eulerian"));
        eprintln!("{case}: frozen {frozen:e}, eulerian {eulerian:e}");
        assert!((frozen - eulerian).abs() <= 1e-9 * frozen, "{case}");
    }
}

/// Ghia's max deviations of the Eulerian cavity at N (`cases/cavity_eulerian.toml`, Re = 100 or
/// with `extra` settings), and when it reached its steady state.
fn cavity_deviation(n: usize, extra: &[&str], re: u32) -> ([f64; 2], Option<f64>) {
    let mut sets = vec![format!("resolution.n={n}"), "output.vtk=false".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    ghia_deviation("cases/cavity_eulerian.toml", &sets, re)
}

/// The shipped Eulerian cavity (fourth-order operators) at Re = 100 and N = 64 reaches its
/// steady state and is within 0.01 of the lid speed from Ghia, Ghia & Shin (1982) on both
/// centre-lines (issue 18's target; measured 0.0055 and 0.0041, steady at t = 18.3, 7 s).
/// METHOD.md's operators give 0.0175 / 0.0109 here.
#[test]
fn the_cavity_at_64_is_within_a_hundredth_of_ghia() {
    let (d, steady) = cavity_deviation(64, &[], 100);
    eprintln!("cavity N = 64: deviations {d:?}, steady at {steady:?}");
    assert!(steady.is_some(), "no steady state");
    assert!(d.iter().all(|d| *d <= 0.01), "{d:?}");
}

/// From 32 to 64 to 128 the deviations fall to Ghia's own accuracy and stay there: measured
/// 0.0103 / 0.0073, 0.0055 / 0.0041, 0.0050 / 0.0064 (Ghia's table is a 129 x 129 second-order
/// solution: below about 0.005 the deviation is its error, not ours, so no order is asserted
/// past 64), every run steady. About 2 minutes: `cargo test --release --test flows -- --ignored
/// eulerian::`.
#[test]
#[ignore]
fn the_cavity_converges_to_ghia_within_a_hundredth() {
    let runs: Vec<([f64; 2], Option<f64>)> = [32, 64, 128]
        .map(|n| cavity_deviation(n, &[], 100))
        .to_vec();
    eprintln!("cavity deviations at N = 32, 64, 128: {runs:?}");
    assert!(runs.iter().all(|r| r.1.is_some()), "{runs:?}");
    for k in 0..2 {
        let line: Vec<f64> = runs.iter().map(|r| r.0[k]).collect();
        assert!(line[1] < line[0], "line {k}: {line:?}");
        assert!(line[1] <= 0.01 && line[2] <= 0.01, "line {k}: {line:?}");
    }
}

/// The cavity at Re = 1000, N = 128, to its steady state: within 0.02 of Ghia on both
/// centre-lines (issue 18's target; measured 0.0167 / 0.0116, steady at t = 80.3, 308 s on both
/// cores). METHOD.md's operators give 0.0364 / 0.0392. About 5-7 minutes:
/// `cargo test --release --test flows -- --ignored eulerian::the_cavity_at_re_1000_is`.
#[test]
#[ignore]
fn the_cavity_at_re_1000_is_within_two_hundredths_of_ghia() {
    let (d, steady) = cavity_deviation(128, &["physics.eta=1e-4", "time.t_end=100"], 1000);
    eprintln!("cavity Re = 1000, N = 128: deviations {d:?}, steady at {steady:?}");
    assert!(steady.is_some(), "no steady state by t = 100");
    assert!(d.iter().all(|d| *d <= 0.02), "{d:?}");
}

/// The cavity at Re = 1000 (N = 64, to t = 5) runs with the upwind gradient at the lid corners
/// (E.4), and no particle outruns the lid by more than a tenth (the exact flow stays below the
/// lid speed); with the central gradient there the run diverges from a lid corner before t = 1
/// (docs/eulerian.md). At N = 32 (cell Reynolds number 31) it diverges even with (E.4).
#[test]
fn the_cavity_at_re_1000_survives_its_lid_corners() {
    assert!(cavity_at_re_1000(&["time.t_end=5"]).is_ok());
}

/// Heun's predictor–corrector (E.5) holds the Re = 1000 cavity (N = 64) at cfl 2, where
/// Adams–Bashforth diverges next to the downstream lid corner (measured at step 21; its limit
/// is cfl 1.25-1.5, docs/eulerian.md): the stability that the second projection buys.
#[test]
fn heun_holds_the_re_1000_cavity_at_twice_the_adams_bashforth_step() {
    let heun = ["time.t_end=5", "time.cfl=2", "time.advection=heun"];
    assert!(cavity_at_re_1000(&heun).is_ok());
    let ab2 = [
        "time.t_end=5",
        "time.cfl=2",
        "time.advection=adams_bashforth",
    ];
    let err = cavity_at_re_1000(&ab2).expect_err("Adams-Bashforth at cfl 2");
    assert!(err.contains("speed"), "{err}");
}

/// The shipped Eulerian cavity at N = 64 with `physics.eta = 1e-4` (Re = 1000) and `extra`,
/// stopped at a speed beyond 1.1 lid speeds: the run's error, if any.
fn cavity_at_re_1000(extra: &[&str]) -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!(
        "isph-eulerian-re1000-{}-{}",
        std::process::id(),
        extra.join("-").replace(['=', '.'], "_")
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let sets = [
        "resolution.n=64".to_string(),
        "physics.eta=1e-4".to_string(),
        "output.vtk=false".to_string(),
        "solver.max_speed=1.1".to_string(),
    ];
    let sets: Vec<String> = sets
        .into_iter()
        .chain(extra.iter().map(|s| s.to_string()))
        .collect();
    let cfg = CaseSettings::load(&case_path("cases/cavity_eulerian.toml"), &sets).unwrap();
    assert!((cfg.re() - 1000.0).abs() < 1e-9);
    let opts = isph::run::RunOptions {
        out: Some(dir.clone()),
        ..Default::default()
    };
    let result = isph::run::run(&cfg, &opts);
    let _ = std::fs::remove_dir_all(&dir);
    result.map(|_| ()).map_err(|e| e.to_string())
}

/// Fourth-order operators (`kernel.operators = "quartic"`, `sph::quartic`) on the shipped
/// Eulerian Taylor–Green at cfl 0.5 (the time error below the spatial one): relative velocity
/// errors at t = 2 measured 1.66e-3, 3.11e-4, 9.21e-5 at N = 20, 30, 40 (orders 4.14, 4.22) and
/// pressure errors 3.31e-3, 5.43e-4, 1.36e-4 (orders 4.46, 4.81): fourth order, and the issue's
/// 1e-4 reached at N = 40 (1,600 particles, 160 steps, under a second on one thread). With the
/// second-order Bonet–Lok gradient in the advection term instead the velocity stays fourth
/// order (that error is a gradient, which the pressure takes up) but the pressure falls to
/// second order (3.38e-2, 1.56e-2, 9.14e-3: orders 1.91, 1.85).
#[test]
fn quartic_operators_are_fourth_order_in_space_on_taylor_green() {
    let ns: [f64; 3] = [20.0, 30.0, 40.0];
    let (velocity, pressure): (Vec<f64>, Vec<f64>) = ns
        .iter()
        .map(|n| {
            let sets = [
                format!("resolution.n={n}"),
                "kernel.operators=quartic".to_string(),
                "time.cfl=0.5".to_string(),
                "output.vtk=false".to_string(),
            ];
            let s = run_case("cases/taylor_green_eulerian.toml", &sets);
            (
                s.velocity_error_rms_relative.expect("exact"),
                s.pressure_error_rms_relative.expect("exact"),
            )
        })
        .unzip();
    let order = |e: &[f64], k: usize| (e[k] / e[k + 1]).ln() / (ns[k + 1] / ns[k]).ln();
    let (ov, op) = (
        [0, 1].map(|k| order(&velocity, k)),
        [0, 1].map(|k| order(&pressure, k)),
    );
    eprintln!(
        "quartic TG: velocity {velocity:?} orders {ov:?}; pressure {pressure:?} orders {op:?}"
    );
    assert!(
        ov.iter().chain(&op).all(|o| *o >= 3.8),
        "orders {ov:?} {op:?}"
    );
    assert!(velocity[2] <= 1e-4, "N = 40: {}", velocity[2]);
}
