//! Second order in time: self-convergence in dt at fixed N, particle by particle (the same
//! particle in every run), against a run with a much smaller step.

use crate::common::case_path;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::time::step::Simulation;

/// Final velocities and positions of the case file `case` ([`case_path`]) at `dt` with `sets`.
fn final_state(case: &str, dt: f64, sets: &[&str]) -> (Vec<Vec2>, Vec<Vec2>) {
    let path = case_path(case);
    let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    all.push(format!("time.dt={dt}"));
    let cfg = CaseSettings::load(&path, &all).unwrap();
    let s = setup(&cfg);
    let mut solver = Simulation::new(s.model, s.particles);
    for _ in 0..cfg.n_steps() {
        solver.step().unwrap();
    }
    let p = solver.particles.in_id_order();
    (p.vel, p.pos)
}

fn rms_diff(a: &[Vec2], b: &[Vec2], period: f64) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            let mut dx = p[0] - q[0];
            if period.is_finite() {
                dx -= period * (dx / period).round();
            }
            dx * dx + (p[1] - q[1]).powi(2)
        })
        .sum();
    (s / a.len() as f64).sqrt()
}

/// Observed orders of the differences to the reference for dt, dt/2, dt/4.
fn orders(case: &str, dts: [f64; 3], reference: f64, sets: &[&str]) -> ([f64; 2], [f64; 2]) {
    let (u_ref, x_ref) = final_state(case, reference, sets);
    let runs: Vec<_> = dts.iter().map(|&dt| final_state(case, dt, sets)).collect();
    let eu: Vec<f64> = runs
        .iter()
        .map(|r| rms_diff(&r.0, &u_ref, f64::INFINITY))
        .collect();
    let ex: Vec<f64> = runs.iter().map(|r| rms_diff(&r.1, &x_ref, 1.0)).collect();
    eprintln!("{case} {sets:?}: velocity differences {eu:?}, position differences {ex:?}");
    let o = |e: &[f64]| [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    (o(&eu), o(&ex))
}

#[test]
fn couette_frozen_is_second_order_in_time_for_both_schemes() {
    for scheme in ["time.scheme=pmiii", "time.scheme=pmii"] {
        let sets = ["resolution.n=20", "particles.motion=frozen", scheme];
        let (ou, _) = orders("cases/couette.toml", [4e-3, 2e-3, 1e-3], 1.25e-4, &sets);
        eprintln!("{scheme}: orders {ou:?}");
        assert!(ou.iter().all(|&o| o > 1.9), "{scheme}: {ou:?}");
    }
}

/// ALE particles (docs/eulerian.md (A.1)-(A.5)) on the lattice Poiseuille flow shears (rows
/// moving at different speeds), PMIII as the case runs: explicit Adams–Bashforth positions and
/// one projection on `x^{n+1}`. The approximate projection leaves a divergence which, removed in
/// full in every step, becomes an error per step: the differences stall (measured 8.8e-6,
/// 7.9e-6, 6.8e-6, orders 0.14, 0.23). Relaxed over `tau = 1` ((A.5)) they converge (measured
/// orders 1.69, 1.43 velocity, 1.16, 1.12 position), at least at first order.
#[test]
fn poiseuille_ale_converges_in_time_with_the_divergence_relaxed() {
    let base = [
        "resolution.n=20",
        "kernel.k=1.5470663",
        "particles.motion=ale",
        "solver.tolerance=1e-14",
    ];
    let sets: Vec<&str> = base
        .iter()
        .copied()
        .chain(["time.divergence_relaxation=1"])
        .collect();
    let dts = [2.5e-4, 1.25e-4, 6.25e-5];
    let (ou, ox) = orders("cases/poiseuille.toml", dts, 7.8125e-6, &sets);
    eprintln!("relaxed: velocity orders {ou:?}, position orders {ox:?}");
    assert!(ou.iter().chain(&ox).all(|&o| o >= 1.0), "{ou:?} {ox:?}");
}

/// METHOD.md §6 as written: the interpolant's bias at the particle (`eps`, kernel sum and
/// smoothing) enters the trapezoidal rule on one side only and leaves a position error `O(eps dt)`:
/// first order in dt at fixed dx, and small (7e-7 at dt = 5e-4, N = 20).
#[test]
fn poiseuille_interpolated_positions_are_first_order_in_time() {
    let sets = ["resolution.n=20", "kernel.k=1.5470663"];
    let (_, ox) = orders(
        "cases/poiseuille.toml",
        [5e-4, 2.5e-4, 1.25e-4],
        1.5625e-5,
        &sets,
    );
    assert!(
        ox.iter().all(|&o| (0.8..1.3).contains(&o)),
        "positions {ox:?}"
    );
}

/// The anchored rule removes that bias: the remaining position differences (3e-8, from the
/// approximate projection on the moving lattice, which depends on the number of steps) are an
/// order of magnitude smaller.
#[test]
fn anchored_position_rule_removes_the_first_order_position_error() {
    let base = ["resolution.n=20", "kernel.k=1.5470663"];
    let with = |rule: &str| {
        let r = format!("particles.position_update={rule}");
        let sets = [base[0], base[1], r.as_str()];
        let (_, x_ref) = final_state("cases/poiseuille.toml", 1.5625e-5, &sets);
        [5e-4, 2.5e-4].map(|dt| {
            rms_diff(
                &final_state("cases/poiseuille.toml", dt, &sets).1,
                &x_ref,
                1.0,
            )
        })
    };
    let (interp, anchored) = (with("interpolated"), with("anchored"));
    eprintln!("position differences: interpolated {interp:?}, anchored {anchored:?}");
    assert!(anchored[0] < interp[0] / 5.0 && anchored[1] < interp[1] / 5.0);
}
