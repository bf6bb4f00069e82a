//! Taylor–Green vortex and a fluid at rest under a conservative force: flows whose pressure is
//! not trivial, so that a broken projection fails. Every bound comes from the exact solution.

use crate::common::{case_path, run_case};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::time::step::Simulation;
use std::f64::consts::PI;

const RE: f64 = 100.0;

/// RMS over the unit square of the exact TG pressure `(Re/4) e^{2bt} (cos 4 pi x + cos 4 pi y)`.
fn rms_exact_pressure(t: f64) -> f64 {
    let b = -8.0 * PI * PI / RE;
    (RE / 4.0) * (2.0 * b * t).exp()
}

fn solver(case: &str, sets: &[String]) -> (Simulation, usize) {
    let path = case_path(case);
    let cfg = CaseSettings::load(&path, sets).expect("valid case");
    let s = setup(&cfg);
    (Simulation::new(s.model, s.particles), cfg.n_steps())
}

/// `list` after the settings of METHOD.md (the shipped case picks consistent operators, PMII and
/// shifting): standard operators, no shifting, PMIII unless `list` says otherwise.
fn sets(list: &[&str]) -> Vec<String> {
    let method = [
        "kernel.operators=standard",
        "particles.shifting=none",
        "time.scheme=pmiii",
    ];
    method.iter().chain(list).map(|s| s.to_string()).collect()
}

/// With moving particles the pressure comes from their acceleration: at N = 40, t = 0.1 it is
/// within a quarter of the exact pressure's RMS, and the velocity error is below a tenth of
/// the velocity the exact pressure gradient adds over the run (`|grad p / Re|` has RMS
/// `pi e^{2bt}`, so about `0.1 pi t / 0.707` relative to the RMS speed). Skipping the phi solve,
/// or setting `p = 0`, fails this.
#[test]
fn moving_particles_recover_the_pressure_and_the_velocity() {
    let t = 0.1;
    for scheme in ["pmiii", "pmii"] {
        let s = run_case(
            "cases/taylor_green.toml",
            &sets(&[
                "resolution.n=40",
                "time.t_end=0.1",
                &format!("time.scheme={scheme}"),
            ]),
        );
        let p = s.pressure_error_rms.expect("exact pressure");
        let rel = s
            .velocity_error_rms_relative
            .expect("non-zero exact velocity");
        eprintln!("{scheme}: pressure rms {p:.3e}, velocity relative {rel:.3e}");
        assert!(p < 0.25 * rms_exact_pressure(t), "{scheme}: pressure {p}");
        let pressure_driven = PI * t / 0.5f64.sqrt();
        assert!(rel < 0.1 * pressure_driven, "{scheme}: velocity {rel}");
    }
}

/// PMII solves for the pressure increment: `Re phi ~ p^{n+1/2} - p^{n-1/2} = O(dt dp/dt)`, far
/// below `p` itself (PMIII has `Re phi ~ p`). PMII with `q = 0` fails this.
/// ALE particles with the shipped settings (consistent operators, k = 2, PMII, Fickian shifting
/// as the transport velocity, docs/eulerian.md (A.1)-(A.4)): the relative velocity error at
/// t = 0.1 falls at second order in space from N = 50 to 100 (measured 1.27e-3, 3.12e-4: order
/// 2.03; N = 25 gives 9.69e-3). Later the error does not converge: at t = 0.5 it is 2.50e-2,
/// 7.68e-3, 1.15e-2 at N = 25, 50, 100 (at N = 100 it grows from 9.7e-4 at t = 0.2 to 8.3e-3 at
/// t = 0.3, on the particles' disorder near the stagnation points: issue 18). The ALE correction
/// `((u - v) . grad) u` of (A.2) matters only later: without it N = 50 gives 1.01e-3 at t = 0.1
/// but 2.80e-2 at t = 0.5 (7.68e-3 with it), which this test does not see (the next one does).
#[test]
fn ale_particles_are_second_order_in_space() {
    let errors: Vec<f64> = [50, 100]
        .iter()
        .map(|n| {
            let sets = [
                format!("resolution.n={n}"),
                "particles.motion=ale".into(),
                "time.t_end=0.1".into(),
            ];
            let s = run_case("cases/taylor_green.toml", &sets);
            s.velocity_error_rms_relative.expect("moving fluid")
        })
        .collect();
    let order = (errors[0] / errors[1]).log2();
    eprintln!("ale: relative velocity errors {errors:?}, order {order:.2}");
    assert!(order >= 1.9, "{errors:?}: order {order}");
}

/// The ALE correction `((u - v) . grad) u` of (A.2) at t = 0.5, where the shifting velocity has
/// moved the particles away from the fluid's paths: the relative velocity error falls from
/// N = 25 to 50 at order 1.5 at least (expected 2; measured 2.50e-2, 7.68e-3: order 1.70; the
/// disorder near the stagnation points costs the rest, issue 18). Without the correction the
/// momentum equation is that of particles carried by `u` while they move along `v`, an O(1)
/// error in `du . grad u` that refinement does not remove (mutation measured: 5.22e-2, 2.80e-2,
/// order 0.90).
#[test]
fn the_ale_correction_keeps_the_order_in_space() {
    let errors: Vec<f64> = [25, 50]
        .iter()
        .map(|n| {
            let sets = [
                format!("resolution.n={n}"),
                "particles.motion=ale".into(),
                "time.t_end=0.5".into(),
            ];
            let s = run_case("cases/taylor_green.toml", &sets);
            s.velocity_error_rms_relative.expect("moving fluid")
        })
        .collect();
    let order = (errors[0] / errors[1]).log2();
    eprintln!("ale to t = 0.5: relative velocity errors {errors:?}, order {order:.2}");
    assert!(order >= 1.5, "{errors:?}: order {order}");
}

#[test]
fn pmii_potential_is_the_pressure_increment() {
    let list = sets(&["resolution.n=20", "time.t_end=0.05", "time.scheme=pmii"]);
    let (mut solver, steps) = solver("cases/taylor_green.toml", &list);
    for _ in 0..steps {
        solver.step().unwrap();
    }
    let phi = &solver.particles.phi;
    let rms_phi = (phi.iter().map(|f| f * f).sum::<f64>() / phi.len() as f64).sqrt();
    // dt |dp/dt| = dt 2|b| p: at most 0.2 of p for dt <= 0.02; allow the bound itself
    let bound = 0.25 * rms_exact_pressure(0.05);
    eprintln!(
        "PMII: Re rms(phi) = {:.3e}, bound {bound:.3e}",
        RE * rms_phi
    );
    assert!(RE * rms_phi < bound);
}

/// At rest under `f = grad sin(2 pi x)` between no-slip walls the exact pressure
/// `Re sin(2 pi x)` varies along the walls. With the tangential wall term of §8 the pressure
/// error is below 1% of its amplitude at N = 40 and the velocity error converges at order at
/// least 1.4 (2 expected; the time error of dt = 0.01 is a floor near N = 40). Dropping the term
/// leaves a wall slip that does not converge.
#[test]
fn tangential_wall_term_keeps_the_fluid_at_rest() {
    let case = "tests/cases/rest_under_conservative_force.toml";
    let run = |n: usize| run_case(case, &sets(&[&format!("resolution.n={n}")]));
    let (s20, s40) = (run(20), run(40));
    let v = |s: &isph::run::Summary| s.velocity_error_rms.unwrap();
    let order = (v(&s20) / v(&s40)).log2();
    let p40 = s40.pressure_error_rms.unwrap();
    eprintln!(
        "velocity {:.3e} {:.3e} order {order:.2}, pressure {p40:.3e}",
        v(&s20),
        v(&s40)
    );
    assert!(p40 < 0.01, "pressure error {p40}");
    assert!(order >= 1.4, "velocity order {order}");
}

/// Velocities and positions after `t = 0.08` on TG at N = 20 with `time.cfl = cfl`.
fn final_state(cfl: f64, extra: &[&str]) -> (Vec<Vec2>, Vec<Vec2>) {
    let mut list = sets(&["resolution.n=20", "time.t_end=0.08"]);
    list.push(format!("time.cfl={cfl}"));
    list.extend(sets(extra));
    let (mut solver, steps) = solver("cases/taylor_green.toml", &list);
    for _ in 0..steps {
        solver.step().unwrap();
    }
    // identity order: the memory order is re-sorted during the run
    let p = solver.particles.in_id_order();
    (p.vel, p.pos)
}

fn rms_diff(a: &[Vec2], b: &[Vec2]) -> f64 {
    let wrap = |d: f64| d - d.round();
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| wrap(p[0] - q[0]).powi(2) + wrap(p[1] - q[1]).powi(2))
        .sum();
    (s / a.len() as f64).sqrt()
}

/// Observed orders in dt of velocity and position differences: dt = 0.02, 0.01, 0.005 against
/// dt = 0.00125 (cfl 0.4, 0.2, 0.1, 0.025 at dx = 0.05).
fn time_orders(extra: &[&str]) -> ([f64; 2], [f64; 2]) {
    let (u_ref, x_ref) = final_state(0.025, extra);
    let runs: Vec<_> = [0.4, 0.2, 0.1]
        .iter()
        .map(|&c| final_state(c, extra))
        .collect();
    let eu: Vec<f64> = runs.iter().map(|r| rms_diff(&r.0, &u_ref)).collect();
    let ex: Vec<f64> = runs.iter().map(|r| rms_diff(&r.1, &x_ref)).collect();
    let order = |e: &[f64]| [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!("{extra:?}: velocity {eu:?}, positions {ex:?}");
    (order(&eu), order(&ex))
}

/// Frozen particles: the Crank–Nicolson projection is second order in time on TG (the
/// velocity; the pressure is not the flow's, METHOD.md §11). Moving particles: first order
/// (measured 0.89, 1.05 in velocity with PMIII), because the projection of §5 runs on the end
/// configuration `x^{n+1}` while the pressure gradient turns along the particle paths; the
/// test holds that order so that a regression shows.
#[test]
fn time_order_on_taylor_green() {
    for scheme in ["time.scheme=pmiii", "time.scheme=pmii"] {
        // frozen particles see no advection, so their exact pressure is uniform: p^{-1/2} = 0
        let (ou, _) = time_orders(&["particles.motion=frozen", "initial.p=0", scheme]);
        eprintln!("frozen {scheme}: {ou:?}");
        assert!(ou.iter().all(|&o| o > 1.9), "frozen {scheme}: {ou:?}");
    }
    let (ou, ox) = time_orders(&["particles.position_update=anchored"]);
    eprintln!("lagrangian: velocity {ou:?}, positions {ox:?}");
    assert!(ou.iter().chain(&ox).all(|&o| o > 0.8), "{ou:?} {ox:?}");
}

/// Uniform acceleration from rest: `u = f t` and `x = x_0 + f t^2 / 2` exactly; the trapezoidal
/// rule of §6 reproduces the positions to round-off, where explicit Euler positions are off by
/// `|f| T dt / 2`.
#[test]
fn trapezoidal_positions_are_exact_for_uniform_acceleration() {
    let case = "tests/cases/uniform_acceleration.toml";
    let (mut solver, steps) = solver(case, &[]);
    let start = solver.particles.pos.clone();
    for _ in 0..steps {
        solver.step().unwrap();
    }
    solver.particles = solver.particles.in_id_order();
    let (t, f) = (solver.t, [1.0f64, 0.5]);
    let euler_error = 0.5 * t * 0.01 * f[0].hypot(f[1]);
    let wrap = |d: f64| d - d.round();
    let worst = start
        .iter()
        .zip(&solver.particles.pos)
        .map(|(a, b)| {
            let e = [0, 1].map(|c| wrap(b[c] - a[c] - 0.5 * f[c] * t * t));
            e[0].hypot(e[1])
        })
        .fold(0.0, f64::max);
    let speed = solver
        .particles
        .vel
        .iter()
        .map(|u| (u[0] - t).hypot(u[1] - 0.5 * t));
    let worst_u = speed.fold(0.0, f64::max);
    eprintln!("position error {worst:.3e} (Euler {euler_error:.3e}), velocity error {worst_u:.3e}");
    assert!(
        worst < 1e-6 * euler_error && worst_u < 1e-9,
        "{worst} {worst_u}"
    );
}
