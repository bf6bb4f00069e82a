//! The pressure-stabilised projection on Taylor–Green (docs/eulerian.md (S.1)-(S.6)): a
//! periodic domain, so the singular stabilised operator is solved bordered (S.4), the
//! initial velocity is made to meet (S.1) before the first step (S.6), and (5.4)'s rotational
//! term is `dt [lap phi]` (S.5). Self-convergence at fixed N = 24, Re = 100, to t = 0.25:
//! 16, 32 and 64 steps against 512, particle by particle. On fixed particles with the
//! fourth-order operators, on ALE particles (the corrected operators, Fickian shifting) and on
//! Lagrangian ones (anchored positions) the velocity is second order in time; before (S.5)-(S.6) both were first order (0.9-1.1) and
//! `alpha = 1.5` diverged.

use crate::common::{case_path, orders};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::time::step::Simulation;
use std::f64::consts::PI;

const RE: f64 = 100.0;
const T_END: f64 = 0.25;
const N: usize = 24;

/// The end state: positions, velocities, pressures in id order, and `dt`.
struct State {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    pressure: Vec<f64>,
    dt: f64,
}

/// cases/taylor_green.toml at N with `steps` steps to `T_END` and `sets`.
fn end_state(steps: usize, sets: &[&str]) -> State {
    let cfl = T_END * N as f64 / steps as f64 * (1.0 + 1e-9);
    let mut all = vec![
        format!("resolution.n={N}"),
        format!("time.t_end={T_END}"),
        format!("time.cfl={cfl}"),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let cfg = CaseSettings::load(&case_path("cases/taylor_green.toml"), &all).expect("case");
    assert_eq!(cfg.n_steps(), steps);
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..steps {
        sim.step().expect("step");
    }
    let p = sim.particles.in_id_order();
    State {
        pos: p.pos,
        vel: p.vel,
        pressure: p.pressure,
        dt: sim.dt,
    }
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0), |(s, c), v| (s + v * v, c + 1));
    (sum / count as f64).sqrt()
}

/// The exact velocity and pressure at `x` at `T_END`.
fn exact(x: Vec2) -> (Vec2, f64) {
    let decay = (-8.0 * PI * PI * T_END / RE).exp();
    let (sx, cx) = (2.0 * PI * x.x).sin_cos();
    let (sy, cy) = (2.0 * PI * x.y).sin_cos();
    let u = Vec2::new(-decay * cx * sy, decay * sx * cy);
    let p = -(RE / 4.0) * decay * decay * ((4.0 * PI * x.x).cos() + (4.0 * PI * x.y).cos());
    (u, p)
}

/// `p^{n+1/2}` moved to `T_END` by the exact rate `dp/dt = -16 pi^2 p / Re` over `dt / 2`,
/// its mean removed.
fn pressure_at_end(s: &State) -> Vec<f64> {
    let shift = 1.0 - 0.5 * s.dt * 16.0 * PI * PI / RE;
    let p: Vec<f64> = s.pressure.iter().map(|p| p * shift).collect();
    let mean = p.iter().sum::<f64>() / p.len() as f64;
    p.iter().map(|v| v - mean).collect()
}

/// The relative RMS velocity error against the exact solution.
fn velocity_error(s: &State) -> f64 {
    let du = s
        .pos
        .iter()
        .zip(&s.vel)
        .map(|(x, u)| (*u - exact(*x).0).norm());
    rms(du) / rms(s.pos.iter().map(|x| exact(*x).0.norm()))
}

/// RMS differences to `r`: positions (periodic), velocities, pressures.
fn differences(s: &State, r: &State) -> [f64; 3] {
    let wrap = |d: f64| d - d.round();
    let dx = s.pos.iter().zip(&r.pos);
    let dx = dx.map(|(a, b)| wrap(a.x - b.x).hypot(wrap(a.y - b.y)));
    let du = s.vel.iter().zip(&r.vel).map(|(a, b)| (*a - *b).norm());
    let (p, q) = (pressure_at_end(s), pressure_at_end(r));
    [rms(dx), rms(du), rms(p.iter().zip(&q).map(|(a, b)| a - b))]
}

/// The differences of 16, 32 and 64 steps to 512, per quantity, and the 512-step run's
/// velocity error.
fn self_convergence(sets: &[&str]) -> ([Vec<f64>; 3], f64) {
    let reference = end_state(512, sets);
    let mut diffs: [Vec<f64>; 3] = Default::default();
    for steps in [16, 32, 64] {
        let d = differences(&end_state(steps, sets), &reference);
        (0..3).for_each(|k| diffs[k].push(d[k]));
    }
    (diffs, velocity_error(&reference))
}

/// Fixed particles, the fourth-order operators, `alpha = 0.2` (`kappa` 3.3 to 108): velocity
/// and pressure second order in time (measured velocity differences 2.26e-6, 5.62e-7,
/// 1.39e-7: orders 2.01, 2.02; pressure 2.14, 2.28); without (S.6) the velocity was first
/// order (1.11e-5, 5.91e-6, 2.89e-6: 0.91, 1.03), the start-up layer's error.
#[test]
fn the_stabilised_projection_is_second_order_in_time_on_fixed_particles() {
    let sets = [
        "particles.motion=eulerian",
        "particles.shifting=none",
        "kernel.operators=quartic",
        "kernel.k=1.5470663",
        "time.pressure_stabilization=0.2",
    ];
    let ([_, du, dp], error) = self_convergence(&sets);
    let (ou, op) = (orders(&du), orders(&dp));
    eprintln!(
        "fixed: velocity {du:?} orders {ou:?}; pressure {dp:?} orders {op:?}; error {error:.3e}"
    );
    assert!(ou.iter().chain(&op).all(|o| *o >= 1.9), "{ou:?} {op:?}");
    // below h^2 = 1.7e-3, the size of a second-order spatial error at N = 24 (measured 8.1e-4)
    assert!(error < 2e-3, "{error}");
}

/// ALE particles (corrected operators, k = 2, Fickian shifting, `alpha = 0.2`): positions and
/// velocities second order in time (measured velocity differences 1.40e-3, 3.51e-4, 8.75e-5:
/// orders 1.99, 2.00; positions 2.05, 2.03), where the incremental and the recomputed
/// pressures of (A.5)-(A.6) were first order (docs/eulerian.md: 0.86-1.09). The pressure
/// differences fall at first order (0.59, 0.29, 0.13: orders 1.04, 1.10).
#[test]
fn ale_particles_are_second_order_in_time_with_the_stabilised_projection() {
    let sets = [
        "particles.motion=ale",
        "particles.shifting=fickian",
        "time.pressure_stabilization=0.2",
    ];
    let ([dx, du, dp], error) = self_convergence(&sets);
    let (ox, ou) = (orders(&dx), orders(&du));
    eprintln!(
        "ale: positions {dx:?} orders {ox:?}; velocity {du:?} orders {ou:?}; pressure {dp:?} \
         orders {:?}; error {error:.3e}",
        orders(&dp)
    );
    assert!(ox.iter().chain(&ou).all(|o| *o >= 1.9), "{ox:?} {ou:?}");
    // a run that holds the flow: an order below its size (measured 4.3e-2; 1.3e-2 at
    // alpha = 0.05), where a diverged one is O(1) or more
    assert!(error < 0.1, "{error}");
}

/// A large `alpha` stays stable: with (5.4)'s rotational term `[div u*]` minus the
/// stabilisation, an odd-even pressure mode is multiplied each step by about
/// `1/3 - C lambda / 2` (`-lambda` its eigenvalue of `[lap]`), and `alpha = 1.5` and `3`
/// diverged (fixed particles, quartic operators, N = 24, 64 steps); with `dt [lap phi]` (S.5)
/// they run, their velocity errors 6.3e-3 and 1.3e-2 against 8.1e-4 at `alpha = 0.2`.
#[test]
fn a_large_stabilisation_stays_stable() {
    let sets = [
        "particles.motion=eulerian",
        "particles.shifting=none",
        "kernel.operators=quartic",
        "kernel.k=1.5470663",
        "time.pressure_stabilization=1.5",
    ];
    let error = velocity_error(&end_state(64, &sets));
    assert!(error < 2e-2, "{error}");
}

/// Lagrangian particles (METHOD.md §6's implicit trapezoidal positions by outer iterations,
/// the interpolant `anchored` at each particle's own `u^{n+1}`, no shifting, `alpha = 0.2`):
/// positions and velocities second order in time (issue 19's target, >= 1.8; measured
/// positions 7.87e-5, 2.00e-5, 5.05e-6: orders 1.97, 1.99; velocity 6.63e-4, 1.74e-4, 4.40e-5:
/// 1.93, 1.98; pressure 1.07, 1.11). With the `interpolated` positions 1.18, 1.17 and 1.40,
/// 1.30; without the stabilisation (the recomputed pressure of (A.6), docs/eulerian.md)
/// about 1.0.
#[test]
fn lagrangian_particles_are_second_order_in_time_with_the_stabilised_projection() {
    let sets = [
        "particles.motion=lagrangian",
        "particles.shifting=none",
        "particles.position_update=anchored",
        "time.pressure_stabilization=0.2",
    ];
    let ([dx, du, dp], error) = self_convergence(&sets);
    let (ox, ou) = (orders(&dx), orders(&du));
    eprintln!(
        "lagrangian: positions {dx:?} orders {ox:?}; velocity {du:?} orders {ou:?}; pressure \
         {dp:?} orders {:?}; error {error:.3e}",
        orders(&dp)
    );
    assert!(ox.iter().chain(&ou).all(|o| *o >= 1.8), "{ox:?} {ou:?}");
    // a run that holds the flow: an order below its size (measured 4.0e-2; 1.8e-2 at
    // alpha = 0.05), where a diverged one is O(1) or more
    assert!(error < 0.1, "{error}");
}

/// Issue 19 item 1 with the stabilised projection: at fixed N the Lagrangian error converges as
/// the step shrinks instead of growing (before: 3.6e-2 at 8 steps, 1.2e-1 at 128, a blow-up at
/// 256). Anchored positions, no shifting, `alpha = 0.2`: relative velocity errors 4.019e-2,
/// 4.045e-2 and 4.045e-2 at 16, 512 and 1,024 steps (dt, dt/32, dt/64; the dt -> 0 limit, 0.6%
/// above dt's, where the time error of dt, 1.6%, has the other sign), pressure 0.198, 0.183,
/// 0.183. Asserted: dt/32 within 5% of dt, dt/64 within 1% of dt/32.
#[test]
fn the_stabilised_lagrangian_error_converges_as_the_step_shrinks() {
    let sets = [
        "particles.motion=lagrangian",
        "particles.shifting=none",
        "particles.position_update=anchored",
        "time.pressure_stabilization=0.2",
    ];
    let e: Vec<f64> = [16, 512, 1024]
        .iter()
        .map(|&steps| velocity_error(&end_state(steps, &sets)))
        .collect();
    eprintln!("lagrangian errors at dt, dt/32, dt/64: {e:?}");
    assert!(e[1] <= 1.05 * e[0], "{e:?}");
    assert!((e[2] - e[1]).abs() <= 0.01 * e[1], "{e:?}");
}
