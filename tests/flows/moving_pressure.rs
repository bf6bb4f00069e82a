//! PMII's pressure on moving particles as the step shrinks at fixed N (docs/eulerian.md (A.6),
//! issue 19 item 1). Taylor–Green, Re = 100, N = 24, to t = 0.25 with ALE particles and no
//! shifting: by t = 0.25 the flow has stretched the lattice about 4.8 : 1 at its stagnation
//! points, where the approximate projection (`L` against `D G`) is poorest. There the incremental
//! pressure of METHOD.md §2 (one Richardson step per time step towards `D G p = ...`) grows by a
//! fixed factor per step: relative pressure error 0.20, 1.4 and 249 at 16, 64 and 512 steps.

use crate::common::case_path;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::time::step::Simulation;
use std::f64::consts::PI;

const RE: f64 = 100.0;
const T_END: f64 = 0.25;
const N: usize = 24;

/// The state at `T_END` after `steps` steps, in particle order: positions, velocities, pressures.
struct State {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    pressure: Vec<f64>,
}

fn final_state(steps: usize) -> State {
    // dt = T_END / ceil(T_END max|u_0| / (cfl dx)) with max|u_0| = 1, dx = 1/N
    let cfl = T_END * N as f64 / steps as f64 * (1.0 + 1e-9);
    let sets: Vec<String> = [
        format!("resolution.n={N}"),
        format!("time.t_end={T_END}"),
        format!("time.cfl={cfl}"),
        "particles.motion=ale".into(),
        "particles.shifting=none".into(),
        "time.divergence_relaxation=0.1".into(),
        "time.pressure_update=recomputed".into(),
        "solver.threads=1".into(),
    ]
    .into();
    let cfg = CaseSettings::load(&case_path("cases/taylor_green.toml"), &sets).unwrap();
    assert_eq!(cfg.n_steps(), steps);
    let s = setup(&cfg);
    let mut solver = Simulation::new(s.model, s.particles);
    for _ in 0..steps {
        solver.step().unwrap();
    }
    let p = solver.particles.in_id_order();
    State {
        pos: p.pos,
        vel: p.vel,
        pressure: p.pressure,
    }
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0), |(s, c), v| (s + v * v, c + 1));
    (sum / count as f64).sqrt()
}

fn demeaned(p: &[f64]) -> Vec<f64> {
    let mean = p.iter().sum::<f64>() / p.len() as f64;
    p.iter().map(|v| v - mean).collect()
}

/// Relative RMS errors of velocity and pressure against the exact solution at `T_END`.
fn exact_errors(s: &State) -> [f64; 2] {
    let decay = (-8.0 * PI * PI * T_END / RE).exp();
    let (mut du, mut u, mut dp, mut p) = (vec![], vec![], vec![], vec![]);
    for (x, v) in s.pos.iter().zip(&s.vel) {
        let (sx, cx) = (2.0 * PI * x[0]).sin_cos();
        let (sy, cy) = (2.0 * PI * x[1]).sin_cos();
        let exact = [-decay * cx * sy, decay * sx * cy];
        du.push(((v[0] - exact[0]).powi(2) + (v[1] - exact[1]).powi(2)).sqrt());
        u.push((exact[0].powi(2) + exact[1].powi(2)).sqrt());
        let pe = -(RE / 4.0) * decay * decay * ((4.0 * PI * x[0]).cos() + (4.0 * PI * x[1]).cos());
        p.push(pe);
    }
    // both means removed: the pressure is defined up to a constant, and the exact one's mean
    // over the stretched particles is not zero
    let (computed, p) = (demeaned(&s.pressure), demeaned(&p));
    dp.extend(computed.iter().zip(&p).map(|(a, b)| a - b));
    let vel = rms(du.into_iter()) / rms(u.into_iter());
    [vel, rms(dp.into_iter()) / rms(p.into_iter())]
}

/// Differences to `reference`, particle by particle: positions (periodic), velocities, pressures.
fn differences(s: &State, reference: &State) -> [f64; 3] {
    let wrap = |d: f64| d - d.round();
    let dx = s
        .pos
        .iter()
        .zip(&reference.pos)
        .map(|(a, b)| (wrap(a[0] - b[0]).powi(2) + wrap(a[1] - b[1]).powi(2)).sqrt());
    let du = s
        .vel
        .iter()
        .zip(&reference.vel)
        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt());
    let (p, q) = (demeaned(&s.pressure), demeaned(&reference.pressure));
    let dp = p.iter().zip(&q).map(|(a, b)| a - b);
    [rms(dx), rms(du), rms(dp)]
}

/// With the pressure recomputed (A.6) the run converges as dt shrinks: its differences to the
/// dt/64 run fall at first order for positions, velocities and pressures (measured orders
/// 1.09 / 1.01 / 0.87 and 1.08 / 1.04 / 1.01 from 16, 32, 64 steps against 1,024), and its
/// velocity error against the exact solution does not grow from dt to dt/64 (measured 1.79e-2
/// to 1.42e-2; the pressure's, relative to the exact RMS with both means removed, goes from
/// 4.00e-2 to 4.64e-2, its dt -> 0 limit). The incremental update (METHOD.md §2) fails these
/// checks.
#[test]
fn the_recomputed_pressure_converges_as_the_step_shrinks() {
    let reference = final_state(1024);
    let runs: Vec<State> = [16, 32, 64].into_iter().map(final_state).collect();
    let diffs: Vec<[f64; 3]> = runs.iter().map(|r| differences(r, &reference)).collect();
    let coarse = exact_errors(&runs[0]);
    let finest = exact_errors(&reference);
    eprintln!("differences {diffs:?}, errors at dt {coarse:?}, at dt/64 {finest:?}");
    for k in 0..3 {
        for pair in diffs.windows(2) {
            let order = (pair[0][k] / pair[1][k]).log2();
            assert!(order > 0.8, "quantity {k}: order {order} ({diffs:?})");
        }
    }
    // does not grow: the velocity error at dt/64 at most dt's. The pressure converges to its
    // dt -> 0 limit (the differences above), whose error is a little above dt's, where time and
    // space errors partly cancel; no bound is drawn from that (the incremental update's pressure
    // fails the orders above with differences of 359)
    assert!(
        finest[0] <= coarse[0],
        "velocity {finest:?} against {coarse:?}"
    );
    assert!(finest[1].is_finite(), "pressure {finest:?}");
}

/// With (A.5) the strained patch at N = 20 converges as the step shrinks: the velocity error
/// against the exact solution at cfl/32 and cfl/64 (31 and 61 times the steps: the coarse run's
/// step is mostly capped by `time.dt = 0.01`) stays that of dt (measured 2.993e-2 at cfl
/// 0.25, 3.058e-2 at 0.25/32, 3.053e-2 at 0.25/64: the dt -> 0 limit, 2% above the coarse
/// run's, whose first-order time error happens to cancel part of the spatial one), with 5% for
/// that time error. Without `time.divergence_relaxation` the error grew with the number of
/// steps, threefold per halving (N = 40: 4.2e-2 at cfl 0.25, 0.128 at 0.125; without shifting
/// the run diverged). About 4 minutes: `cargo test --release --test flows -- --ignored
/// moving_pressure::the_strained_patch`.
#[test]
#[ignore]
fn the_strained_patch_converges_as_the_step_shrinks() {
    let (_, _, coarse) = crate::free_surface::strained_patch(20, &[]);
    for cfl in ["0.0078125", "0.00390625"] {
        let set = format!("time.cfl={cfl}");
        let (_, _, fine) = crate::free_surface::strained_patch(20, &[&set]);
        assert!(
            fine <= 1.05 * coarse,
            "velocity error {coarse:.3e} at cfl 0.25, {fine:.3e} at {cfl}"
        );
    }
}
