//! The pressure-stabilised projection (`time.pressure_stabilization`, docs/eulerian.md
//! (S.1)-(S.3)) on the open channels: without it PMII's steady state and its periodic flows
//! depend on `dt` (an odd-even mode of the pressure next to the inflow grows by a fixed amount
//! per step); with it the steady state is the same at every step, second order in space, and
//! the pulsating channel is second order in time at fixed n.

use crate::common::{case_path, orders};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::sph::particles::Particles;
use isph::time::step::Simulation;
use std::f64::consts::PI;

/// The case `case` with `sets`, run to its `t_end`: the particles in id order and the last
/// step's `dt`.
fn run(case: &str, sets: &[String]) -> (Particles, f64) {
    let cfg = CaseSettings::load(&case_path(case), sets).expect("valid case");
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..cfg.n_steps() {
        sim.step().expect("step");
    }
    (sim.particles.in_id_order(), sim.dt)
}

/// `sqrt(sum d^2 / sum s^2)` over the pairs, `(d, s) = f(a, b)`: a difference and the size it
/// is relative to.
fn relative_rms<A, B>(pairs: impl Iterator<Item = (A, B)>, f: impl Fn(A, B) -> (f64, f64)) -> f64 {
    let (diff, size) = pairs.fold((0.0, 0.0), |(d, s), (a, b)| {
        let (x, y) = f(a, b);
        (d + x * x, s + y * y)
    });
    (diff / size).sqrt()
}

/// cases/poiseuille_open.toml (the exact steady state `u = 6 y (1 - y)`, `p = 12 (2 - x)`) at
/// `n`, run to t = 4 with `time.cfl = cfl` and `sets`: the relative RMS velocity error and the
/// relative RMS pressure error, and the particles.
fn steady_channel(n: usize, cfl: f64, sets: &[&str]) -> (f64, f64, Particles) {
    let mut all = vec![
        format!("resolution.n={n}"),
        format!("time.cfl={cfl}"),
        "time.t_end=4".to_string(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let (p, _) = run("cases/poiseuille_open.toml", &all);
    let exact_u = |x: Vec2| Vec2::new(6.0 * x.y * (1.0 - x.y), 0.0);
    let exact_p = |x: Vec2| 12.0 * (2.0 - x.x);
    let u = relative_rms(p.pos.iter().zip(&p.vel), |x, u| {
        ((*u - exact_u(*x)).norm(), exact_u(*x).norm())
    });
    let pressure = relative_rms(p.pos.iter().zip(&p.pressure), |x, q| {
        (q - exact_p(*x), exact_p(*x))
    });
    (u, pressure, p)
}

const STABILISED: &str = "time.pressure_stabilization=0.2";

/// The steady open channel at n = 10 from its exact state to t = 4 with cfl 0.5 and 1/64 (119
/// and 3,802 steps): with the stabilisation the two end states agree particle by particle to
/// 1.3e-9 of the velocity (measured; the steady state does not depend on dt: velocity error
/// 1.979e-2, pressure 3.74e-2 relative at both; asserted below 1e-7, the steps' solver
/// tolerance 1e-10 summed over the run). Without it (measured with `isph run`): velocity errors
/// 1.96e-2 and 0.130, the pressure's RMS error 0.82 and 155 (PMII's odd-even mode next to the
/// inflow, grown over 119 and 3,802 steps).
#[test]
fn the_stabilised_steady_state_does_not_depend_on_dt() {
    let (e_coarse, p_coarse, coarse) = steady_channel(10, 0.5, &[STABILISED]);
    let (e_fine, p_fine, fine) = steady_channel(10, 0.5 / 32.0, &[STABILISED]);
    let apart = relative_rms(fine.vel.iter().zip(&coarse.vel), |a, b| {
        ((*a - *b).norm(), b.norm())
    });
    eprintln!(
        "stabilised steady channel: velocity errors {e_coarse:.4e} / {e_fine:.4e}, pressure \
         {p_coarse:.4e} / {p_fine:.4e}, the two apart by {apart:.2e}"
    );
    assert!(apart < 1e-7, "the end states differ by {apart:e}");
}

/// The same at n = 10, 20, 40 (cfl 0.5): velocity and pressure errors against the exact state
/// falling at second order (measured velocity 1.979e-2, 4.26e-3, 9.58e-4: orders 2.22, 2.15;
/// pressure 3.74e-2, 9.31e-3, 2.42e-3: orders 2.01, 1.94): the stabilisation `C = 0.2 dx^2`
/// vanishes with the resolution.
#[test]
fn the_stabilised_open_channel_is_second_order_in_space() {
    let (velocity, pressure): (Vec<f64>, Vec<f64>) = [10, 20, 40]
        .map(|n| {
            let (u, p, _) = steady_channel(n, 0.5, &[STABILISED]);
            (u, p)
        })
        .into_iter()
        .unzip();
    let (ov, op) = (orders(&velocity), orders(&pressure));
    eprintln!("stabilised channel: velocity {velocity:?} orders {ov:?}; pressure {pressure:?} orders {op:?}");
    assert!(
        ov.iter().all(|o| *o >= 1.9),
        "velocity {velocity:?}: orders {ov:?}"
    );
    assert!(
        op.iter().all(|o| *o >= 1.9),
        "pressure {pressure:?}: orders {op:?}"
    );
}

/// cases/channel_pulsating.toml at Re = 100 (`physics.eta = 1e-5`; the flow is exact for every
/// Re), n = 10, fourth-order operators, with `sets`, over one period at `dt`: the velocities and
/// the pressures `p^{n+1/2}` moved to `t_end` by the exact `dp/dt` times `dt / 2`.
fn pulsating(dt: f64, sets: &[&str]) -> (Vec<Vec2>, Vec<f64>) {
    let mut all = vec![
        "resolution.n=10".to_string(),
        format!("time.dt={dt}"),
        "physics.eta=1e-5".to_string(),
        "kernel.operators=\"quartic\"".to_string(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let (p, dt) = run("cases/channel_pulsating.toml", &all);
    // t_end = 1: dp/dt = 12 g'(t) (2 - x), g' = pi cos(2 pi t)
    let dpdt = |x: Vec2| 12.0 * PI * (2.0 * PI).cos() * (2.0 - x.x);
    let at_t = p
        .pressure
        .iter()
        .zip(&p.pos)
        .map(|(q, x)| q + 0.5 * dt * dpdt(*x));
    (p.vel.clone(), at_t.collect())
}

/// Self-convergence in dt at fixed n of the pulsating channel at Re = 100 (dt = 0.05, 0.025,
/// 0.0125, 0.00625; `kappa` of (S.3) from 6 to 48): successive differences particle by particle.
/// Measured, velocity differences 2.03e-4, 5.21e-5, 1.32e-5 (orders 1.96, 1.98), pressure
/// 8.01e-2, 2.04e-2, 5.21e-3 (orders 1.97, 1.97). Without the stabilisation the differences grow
/// as dt falls (velocity 1.46e-2, 2.65e-2, 4.87e-2 with the corrected operators: orders -0.86,
/// -0.87).
#[test]
fn a_pulsating_inflow_is_second_order_in_time_with_the_stabilised_pressure() {
    let runs: Vec<_> = (0..4)
        .map(|k| pulsating(0.05 / f64::from(1 << k), &[STABILISED]))
        .collect();
    let (mut du, mut dp) = (Vec::new(), Vec::new());
    for w in runs.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        du.push(relative_rms(a.0.iter().zip(&b.0), |x, y| {
            ((*x - *y).norm(), y.norm())
        }));
        dp.push(relative_rms(a.1.iter().zip(&b.1), |x, y| (x - y, *y)));
    }
    let (ou, op) = (orders(&du), orders(&dp));
    eprintln!("pulsating Re = 100: velocity {du:?} orders {ou:?}; pressure {dp:?} orders {op:?}");
    assert!(
        ou.iter().all(|o| *o >= 1.9),
        "velocity {du:?}: orders {ou:?}"
    );
    assert!(
        op.iter().all(|o| *o >= 1.9),
        "pressure {dp:?}: orders {op:?}"
    );
}

/// tests/cases/channel_pulsating_periodic.toml at Re = 100 (`eta = 1e-5`): walls and periodic
/// ends only, so (S.2) is singular and solved bordered (S.4) (`kappa` 12, 6, 3 at n = 10, 20,
/// 40 with dt = 0.25 / n). The exact `u = 6 y (1 - y) (1 + sin(2 pi t) / 2)` over one period:
/// measured relative velocity errors 1.11e-2, 2.76e-3, 6.79e-4 (orders 2.01, 2.02). Asserted:
/// second order, >= 1.9.
#[test]
fn the_bordered_stabilised_channel_is_second_order() {
    let errors: Vec<f64> = [10, 20, 40]
        .iter()
        .map(|&n| {
            let sets = [
                format!("resolution.n={n}"),
                format!("time.dt={}", 0.25 / n as f64),
                "physics.eta=1e-5".to_string(),
            ];
            let (p, _) = run("tests/cases/channel_pulsating_periodic.toml", &sets);
            let g = 1.0 + (2.0 * PI).sin() / 2.0;
            let exact = |x: Vec2| Vec2::new(6.0 * x.y * (1.0 - x.y) * g, 0.0);
            relative_rms(p.pos.iter().zip(&p.vel), |x, u| {
                ((*u - exact(*x)).norm(), exact(*x).norm())
            })
        })
        .collect();
    let o = orders(&errors);
    eprintln!("bordered channel: {errors:?} orders {o:?}");
    assert!(o.iter().all(|o| *o >= 1.9), "{errors:?} {o:?}");
}
