//! Open boundaries (`condition = "inflow"` and `"outflow"` on a wall piece, docs/cases.md):
//! plane Poiseuille flow entering a channel with its parabolic profile and leaving it at
//! `p = 0` (cases/poiseuille_open.toml, Eulerian particles). The steady state is exact,
//! `u = 6 y (1 - y)`, `v = 0`, `p = 12 (2 - x)` (viscous units): the velocity and the pressure
//! drop `dp/dx = -12 eta Ubar / H^2` are checked at the expected second order in space.

use crate::common::{case_path, orders};
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::study::cylinder;
use isph::time::step::Simulation;

/// Relative RMS velocity error against `6 y (1 - y)` and the error of the pressure gradient
/// `dp/dx` (least-squares line through the particles of `0.5 <= x <= 1.5`) against `-12`, at
/// `t_end` (ten viscous times) with `n` particles across the channel.
fn channel(n: usize, images: &str) -> (f64, f64) {
    let (sim, _) = channel_run(n, images, &[]);
    channel_errors(&sim)
}

/// The channel at `n` run to its end with images `images` and the settings `more`; the
/// simulation and its number of particles at the start.
fn channel_run(n: usize, images: &str, more: &[&str]) -> (Simulation, usize) {
    let path = case_path("cases/poiseuille_open.toml");
    let mut sets = vec![
        format!("resolution.n={n}"),
        format!("boundary.images=\"{images}\""),
    ];
    sets.extend(more.iter().map(|s| s.to_string()));
    let cfg = CaseSettings::load(&path, &sets).expect("valid case");
    let s = setup(&cfg);
    let start = s.particles.len();
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..cfg.n_steps() {
        sim.step().expect("step");
    }
    (sim, start)
}

/// [`channel`]'s errors of a finished run.
fn channel_errors(sim: &Simulation) -> (f64, f64) {
    let p = sim.particles.in_id_order();
    let exact = |x: Vec2| 6.0 * x[1] * (1.0 - x[1]);
    let (mut err, mut norm) = (0.0, 0.0);
    for (x, u) in p.pos.iter().zip(&p.vel) {
        err += (u[0] - exact(*x)).powi(2) + u[1].powi(2);
        norm += exact(*x).powi(2);
    }
    let middle: Vec<(f64, f64)> = p
        .pos
        .iter()
        .zip(&p.pressure)
        .filter(|(x, _)| (0.5..=1.5).contains(&x[0]))
        .map(|(x, p)| (x[0], *p))
        .collect();
    ((err / norm).sqrt(), (slope(&middle) + 12.0).abs())
}

/// The slope of the least-squares line through `(x, y)` points.
fn slope(points: &[(f64, f64)]) -> f64 {
    let m = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// N = 10, 20, 40 (1.9 s): measured velocity errors 1.81e-2, 4.01e-3, 9.23e-4 (orders 2.17,
/// 2.12) and pressure-gradient errors 0.397, 0.103, 0.026 (orders 1.95, 2.00). With
/// `dphi/dn = 0` at the outflow instead of `phi = 0` (a pinned Neumann problem) the orders fall
/// to 1.35 and 1.44 (velocity) and 1.39 and 1.49 (dp/dx); with the inflow profile clamped at
/// the segment's ends (instead of continued) the corner images are wrong and the velocity
/// orders fall to 1.77 and 1.71.
#[test]
fn poiseuille_through_an_inflow_and_an_outflow_is_second_order() {
    let (velocity, gradient): (Vec<f64>, Vec<f64>) = [10, 20, 40]
        .map(|n| channel(n, "mirror"))
        .into_iter()
        .unzip();
    let (ov, og) = (orders(&velocity), orders(&gradient));
    eprintln!(
        "open channel: velocity {velocity:?} orders {ov:?}; dp/dx {gradient:?} orders {og:?}"
    );
    assert!(
        ov.iter().all(|o| *o >= 1.9),
        "velocity {velocity:?}: orders {ov:?}"
    );
    assert!(
        og.iter().all(|o| *o >= 1.9),
        "dp/dx {gradient:?}: orders {og:?}"
    );
}

/// The same channel with marker tangents (the images that also serve curved walls): velocity
/// errors 1.65e-2, 3.82e-3, 9.08e-4 (orders 2.11, 2.07), dp/dx errors 0.357, 0.0976, 0.0251
/// (orders 1.87, 1.96). The corners of the outflow and the walls take the composition of the two
/// sides' maps (`WallCondition::OutflowCorner`): with each half's own map there the velocity
/// error at N = 20 was 6.3e-3 and the pressure next to the corner off by 8 (exact 0.3).
#[test]
fn poiseuille_through_open_boundaries_with_marker_tangents_is_second_order() {
    let (velocity, gradient): (Vec<f64>, Vec<f64>) = [10, 20, 40]
        .map(|n| channel(n, "tangents"))
        .into_iter()
        .unzip();
    let (ov, og) = (orders(&velocity), orders(&gradient));
    eprintln!("tangents: velocity {velocity:?} orders {ov:?}; dp/dx {gradient:?} orders {og:?}");
    assert!(
        ov.iter().all(|o| *o >= 1.9),
        "velocity {velocity:?}: orders {ov:?}"
    );
    assert!(
        og[0] >= 1.8 && og[1] >= 1.9,
        "dp/dx {gradient:?}: orders {og:?}"
    );
}

/// The open channel at N = 10, 20, 40 on moving particles (PMIII, `motion` and `images` with
/// the settings `more`): the inflow creates them column by column as its flux brings them in,
/// the open ends remove those about to cross them outwards (`time::open_flux`). Checked
/// against the exact solution: the velocity at second order (orders >= 1.7: the moving lattice
/// costs a little of the fixed particles' 2.1), `dp/dx` within 10% of `-12` at N = 10 and 2% from
/// N = 20, and the particles of volume `dx^2` filling the middle of the channel (`0.5 <= x <
/// 1.5`, area 1) at the density the fill had, `n^2` particles, to 3%.
fn moving_through_the_open_channel(motion: &str, images: &str, more: &[&str]) {
    let mut sets = vec![
        format!("particles.motion=\"{motion}\""),
        "time.scheme=\"pmiii\"".into(),
    ];
    sets.extend(more.iter().map(|s| s.to_string()));
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let (mut velocity, mut gradient) = (Vec::new(), Vec::new());
    for n in [10, 20, 40] {
        let (sim, start) = channel_run(n, images, &sets);
        let (v, g) = channel_errors(&sim);
        let middle = (sim.particles.pos.iter())
            .filter(|x| (0.5..1.5).contains(&x[0]))
            .count();
        let count = sim.particles.len();
        eprintln!("{motion} {images} n = {n}: {count} particles (fill {start}), {middle} in the middle; velocity {v:.3e}, dp/dx {g:.3e}");
        let density = middle as f64 / (n * n) as f64;
        assert!(
            (density - 1.0).abs() <= 0.03,
            "n = {n}: {middle} particles in the middle"
        );
        let limit = if n == 10 { 1.2 } else { 0.24 };
        assert!(g <= limit, "n = {n}: dp/dx off by {g}");
        velocity.push(v);
        gradient.push(g);
    }
    let ov = orders(&velocity);
    eprintln!("{motion} {images}: velocity {velocity:?} orders {ov:?}; dp/dx {gradient:?}");
    assert!(
        ov.iter().all(|o| *o >= 1.7),
        "velocity {velocity:?}: orders {ov:?}"
    );
}

/// ALE particles (Fickian shifting, mirror images; 8 s): measured velocity 4.21e-2, 9.99e-3,
/// 2.25e-3 (orders 2.08, 2.15), dp/dx off by 0.81, 0.137, 0.061, the middle holding 100, 396,
/// 1,602 particles. With marker tangents the run at N = 40 stops at step 9 at cfl 0.5 (`u_max dt
/// = dx / 2`: a pressure or viscous solve fails after the inlet's pressure swings), and runs at
/// cfl 0.3, 0.4, 0.45 (velocity 3.1e-3).
#[test]
fn ale_particles_enter_and_leave_the_open_channel() {
    moving_through_the_open_channel("ale", "mirror", &["particles.shifting=\"fickian\""]);
}

/// Lagrangian particles with mirror images and with marker tangents (55 s): measured velocity
/// 3.99e-2, 8.87e-3, 2.45e-3 (orders 2.17, 1.86) and 3.65e-2, 8.91e-3, 2.65e-3 (2.04, 1.75),
/// dp/dx off by 0.77, 0.021, 0.096 and 0.67, 0.025, 0.113.
/// `cargo test --release --test flows -- --ignored open_boundaries::lagrangian_`.
#[test]
#[ignore]
fn lagrangian_particles_enter_and_leave_the_open_channel() {
    moving_through_the_open_channel("lagrangian", "mirror", &[]);
    moving_through_the_open_channel("lagrangian", "tangents", &[]);
}

/// `[loads]` turns each wall's force into `c = 2 F / (Re U^2 D)`: with the channel's width and
/// mean speed the exact wall shear `6 eta Ubar / H` over the length 2 gives the bottom wall
/// `c_D = 24 / Re` and the pressure `12 (2 - x)` on it `c_L = -48 / Re`. From the marker stresses
/// (tangent images, which place markers) at N = 10, 20, 40, 80: c_D 25.44, 25.06, 24.71, 24.47
/// (errors 6.0%, 4.4%, 2.9%, 2.0%: order about 0.5, the one-sided marker stress next to the
/// corners), c_L -46.2, -47.5, -47.9, -48.06 (3.8%, 1.0%, 0.2%, 0.1%).
#[test]
fn drag_and_lift_coefficients_follow_the_wall_stress() {
    let coefficients = |n: usize| {
        let sets = [
            format!("resolution.n={n}"),
            "boundary.images=\"tangents\"".to_string(),
        ];
        let s = crate::common::run_case("cases/poiseuille_open.toml", &sets);
        let bottom = s
            .wall_loads
            .iter()
            .find(|l| l.wall == "bottom")
            .expect("wall");
        let (cd, cl) = (
            bottom.drag_coefficient.unwrap(),
            bottom.lift_coefficient.unwrap(),
        );
        // Re = 1, U = 1, D = 1: c = 2 F
        assert!((cd - 2.0 * bottom.force[0]).abs() < 1e-12);
        assert!((cl - 2.0 * bottom.force[1]).abs() < 1e-12);
        (cd, cl)
    };
    let (coarse, fine) = (coefficients(20), coefficients(40));
    eprintln!("c_D, c_L at N = 20: {coarse:?}, N = 40: {fine:?}");
    assert!(
        (fine.0 - 24.0).abs() < (coarse.0 - 24.0).abs(),
        "c_D {coarse:?} {fine:?}"
    );
    assert!((fine.0 - 24.0).abs() < 0.05 * 24.0, "c_D = {}", fine.0);
    assert!((fine.1 + 48.0).abs() < 0.01 * 48.0, "c_L = {}", fine.1);
}

/// `[cD, cL, dp (Pa), La (m)]` of a DFG 2D-1 run folder as `isph validate-cylinder` reads them
/// (`isph::study::cylinder`): the momentum balance's coefficients, the probes' dp and La.
fn dfg_quantities(dir: &std::path::Path) -> [f64; 4] {
    let names = [
        "cD (momentum balance)",
        "cL (momentum balance)",
        "dp (Pa)",
        "La (m)",
    ];
    cylinder_rows(dir, cylinder::Benchmark::Steady, names)
}

/// The values of the rows `names` of `isph validate-cylinder`'s table of the run in `dir`.
fn cylinder_rows(dir: &std::path::Path, b: cylinder::Benchmark, names: [&str; 4]) -> [f64; 4] {
    let c = cylinder::compare(dir, Some(b)).expect("comparison");
    names.map(|q| {
        c.rows
            .iter()
            .find(|r| r.quantity == q)
            .unwrap_or_else(|| panic!("no {q}"))
            .value
    })
}

/// DFG 2D-1 (cases/dfg_2d1.toml with `sets`, no frames) run to its steady state in a scratch
/// folder named by `tag`: its `[cD, cL, dp (Pa), La (m)]` ([`dfg_quantities`]).
fn dfg_2d1_steady(tag: &str, sets: &[String]) -> [f64; 4] {
    let dir = std::env::temp_dir().join(format!("isph-dfg-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut sets = sets.to_vec();
    sets.push("output.vtk=false".into());
    let cfg = CaseSettings::load(&case_path("cases/dfg_2d1.toml"), &sets).expect("case");
    let opts = isph::run::RunOptions {
        out: Some(dir.clone()),
        ..Default::default()
    };
    let s = isph::run::run(&cfg, &opts).expect("run");
    assert!(s.steady_at.is_some(), "{sets:?}: not steady");
    let q = dfg_quantities(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    q
}

/// DFG 2D-1 (cases/dfg_2d1.toml) at 10 and 20 particles per diameter to the steady state,
/// against the midpoints of the benchmark's intervals (validation/cylinder/, Schafer & Turek
/// 1996): c_D, dp and La converge. Measured [c_D, c_L, dp (Pa), La (m)]: N = 10: 5.771,
/// 0.01314, 0.1209, 0.0936; N = 20: 5.610, 0.01163, 0.1182, 0.0860 (436 s, one thread) against
/// 5.57-5.59, 0.0104-0.0110, 0.1172-0.1176, 0.0842-0.0852: errors falling at orders 2.7, 2.1 and
/// 2.8 for c_D, dp and La; the marker-stress drag (walls.csv) is 5.105, 5.297. About 8 minutes:
/// `cargo test --release --test flows -- --ignored open_boundaries::dfg`.
#[test]
#[ignore]
fn dfg_2d1_converges_towards_the_benchmark() {
    let mid = |q: &str| {
        let (lo, hi) = cylinder::interval(cylinder::Benchmark::Steady, q);
        0.5 * (lo + hi)
    };
    let target = [mid("cD"), mid("cL"), mid("dp"), mid("La")];
    let q: Vec<[f64; 4]> = [10, 20]
        .iter()
        .map(|n| dfg_2d1_steady(&format!("{n}"), &[format!("resolution.n={n}")]))
        .collect();
    eprintln!("DFG 2D-1 [cD, cL, dp, La] at 10 and 20 per diameter: {q:?}");
    for k in [0, 2, 3] {
        let (coarse, fine) = ((q[0][k] - target[k]).abs(), (q[1][k] - target[k]).abs());
        assert!(fine < 0.5 * coarse, "quantity {k}: {q:?}");
    }
}

/// PMII with (A.5) carrying the leftover divergence (`tau = 1e9`: the approximate projection's
/// "pressure form", which does not drift) at DFG 2D-1, n = 10, reaches the steady state within
/// 5% of the benchmark in `cD` and `dp` and 15% in `La` (measured 5.780, 0.1207 Pa, 0.0932 m;
/// PMIII gives 5.771, 0.1209, 0.0936). With (5.4)'s rotational term `-(1/2) [div u*]` in place of
/// the step's own change `-(1/2)([div u*] - kept)`, `q` carried the kept leftover into every
/// step's pressure: 6.218, 0.1074 Pa, 0.1074 m; with the first step keeping the parabolic
/// start's divergence (flow through the cylinder) the run diverged at step 10. About 40 s:
/// `cargo test --release --test flows -- --ignored open_boundaries::pmii_`.
#[test]
#[ignore]
fn pmii_with_the_leftover_carried_reaches_the_dfg_2d1_steady_state() {
    let sets = ["time.scheme=\"pmii\"", "time.divergence_relaxation=1e9"].map(String::from);
    let [cd, _, dp, la] = dfg_2d1_steady("carried", &sets);
    eprintln!("DFG 2D-1, PMII with the leftover carried, n = 10: cD {cd}, dp {dp}, La {la}");
    let off = |q: &str, v: f64| {
        let (lo, hi) = cylinder::interval(cylinder::Benchmark::Steady, q);
        (v - 0.5 * (lo + hi)).abs() / (0.5 * (lo + hi))
    };
    assert!(off("cD", cd) < 0.05, "cD {cd}");
    assert!(off("dp", dp) < 0.05, "dp {dp}");
    assert!(off("La", la) < 0.15, "La {la}");
}

/// DFG 2D-2's flow (Re = 100 from rest, n = 10) in its channel cut to `[0, 6]`
/// (tests/cases/dfg_2d2_short.toml, 2,380 particles) runs to t = 22 without diverging: with the
/// Bonet-Lok gradient in the advection term of the rows next to the walls (docs/eulerian.md,
/// (E.2)) the particle next to the front stagnation point, half a spacing from the cylinder,
/// took a velocity into the wall that the advection term fed, and the run stopped at t = 19.4
/// (the whole channel, cases/dfg_2d2.toml: t = 13.3). About 20 s on one thread.
#[test]
fn re_100_past_the_cylinder_outlasts_the_front_stagnation_point() {
    let cfg = CaseSettings::load(&case_path("tests/cases/dfg_2d2_short.toml"), &[]).expect("case");
    let s = isph::run::run(&cfg, &isph::run::RunOptions::default()).expect("no divergence");
    assert_eq!(s.n_steps, cfg.n_steps());
}

/// The repeated-projection case (tests/cases/repeated_projection.toml: the short DFG channel,
/// frozen particles at Re = 1e8, so that each step is the projection of the last one's
/// velocity) with the settings `sets`, after `steps` steps.
fn repeated_projections(sets: &[&str], steps: usize) -> Simulation {
    let path = case_path("tests/cases/repeated_projection.toml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let cfg = CaseSettings::load(&path, &sets).expect("valid case");
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..steps {
        sim.step().expect("step");
    }
    sim
}

/// The largest `|u - v|` over the particles, over the largest `|v|`.
fn largest_change(u: &[Vec2], v: &[Vec2]) -> f64 {
    let largest = v.iter().map(|w| w.norm()).fold(0.0, f64::max);
    let change = (u.iter().zip(v))
        .map(|(a, b)| (*a - *b).norm())
        .fold(0.0, f64::max);
    change / largest
}

/// A projection is idempotent: projected again, a field it made stays. The approximate
/// projection of (5.2)-(5.3) on the DFG configuration is not: METHOD.md's step re-projects the
/// divergence `(L - D G) phi` it leaves, the same correction in every step, and the field drifts
/// by a fixed amount per step next to the cylinder (measured with `time.divergence_relaxation`
/// unset: 0.50 of the largest speed from step 10 to 300, at dt = 0.02 or 0.01 alike: per step,
/// not per unit time; docs/eulerian.md, the limit of DFG 2D-2). With (A.5) carrying the
/// leftover (`tau = 1e9`) the field stays to 2e-4 (the rounding of 290 solves at the case's
/// tolerance, and the wall values of `u*`, which follow `phi^n`). The first ten steps are left
/// out: the first projects the initial field, whose `phi` then enters the next steps' wall
/// values of `u*` (`dt grad phi^n`, METHOD.md §8) until it has settled. 300 steps of 2,380
/// particles.
#[test]
fn the_leftover_divergence_carried_makes_the_projection_idempotent() {
    let carried = ["time.divergence_relaxation=1e9"];
    let mut sim = repeated_projections(&carried, 10);
    let settled = sim.particles.vel.clone();
    for _ in 10..300 {
        sim.step().expect("step");
    }
    let drift = largest_change(&sim.particles.vel, &settled);
    assert!(drift < 1e-3, "{drift:.3e}");
}

/// (A.5) keeps the leftover of the last projection, not a divergence the initial state was
/// given: its first step projects the initial field whole, as METHOD.md's step does (the
/// repeated-projection case starts from a field with divergence; with the first step's kept
/// divergence the field kept it, and DFG 2D-1's parabolic start through the cylinder diverged
/// at step 10).
#[test]
fn the_first_step_with_a_relaxed_divergence_projects_the_initial_field_whole() {
    let relaxed = repeated_projections(&["time.divergence_relaxation=1e9"], 1);
    let whole = repeated_projections(&[], 1);
    let change = largest_change(&relaxed.particles.vel, &whole.particles.vel);
    assert!(change <= 1e-12, "{change:.3e}");
}

/// cases/channel_pulsating.toml with `n` particles across, time step `dt` and `sets`, run to
/// its `t_end`: velocities and pressures in particle order.
fn pulsating(n: usize, dt: f64, sets: &[&str]) -> (Vec<Vec2>, Vec<f64>) {
    let path = case_path("cases/channel_pulsating.toml");
    let mut all = vec![format!("resolution.n={n}"), format!("time.dt={dt}")];
    all.extend(sets.iter().map(|s| s.to_string()));
    let cfg = CaseSettings::load(&path, &all).expect("valid case");
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..cfg.n_steps() {
        sim.step().expect("step");
    }
    let p = sim.particles.in_id_order();
    (p.vel, p.pressure)
}

/// The pulsating channel's relative RMS velocity error against the exact solution at
/// `t_end` with `n` particles across and `dt = 0.5 / n` (the time step following `dx`).
fn pulsating_error(n: usize) -> f64 {
    let (vel, _) = pulsating(n, 0.5 / n as f64, &[]);
    let cfg = CaseSettings::load(
        &case_path("cases/channel_pulsating.toml"),
        &[format!("resolution.n={n}")],
    )
    .expect("valid case");
    let s = setup(&cfg);
    let pos = s.particles.in_id_order().pos;
    let g = 1.0 + (2.0 * std::f64::consts::PI * cfg.t_end).sin() / 2.0;
    let (mut err, mut norm) = (0.0, 0.0);
    for (x, u) in pos.iter().zip(&vel) {
        let exact = 6.0 * x[1] * (1.0 - x[1]) * g;
        err += (u[0] - exact).powi(2) + u[1].powi(2);
        norm += exact.powi(2);
    }
    (err / norm).sqrt()
}

/// An inflow given as an expression of position and time (cases/channel_pulsating.toml:
/// u = 6 y (1 - y) (1 + sin(2 pi t) / 2), the flow exact with its body force) over one period,
/// n = 10, 20, 40 with dt following dx: measured velocity errors 1.998e-2, 4.09e-3, 9.15e-4
/// (orders 2.29, 2.16). The inflow's velocity enters `u*` and `u^{n+1}` at `t^{n+1}`, `u^n`
/// at `t^n`. The pressure errors 0.356, 0.118, 0.048 (orders 1.6, 1.3) are not asserted: at
/// fixed n the pressure drifts with the number of steps (an odd-even mode of phi next to the
/// inflow, docs/eulerian.md).
#[test]
fn a_pulsating_inflow_converges_at_second_order() {
    let errors = [10, 20, 40].map(pulsating_error);
    let o = orders(&errors);
    eprintln!("pulsating inflow: velocity errors {errors:?}, orders {o:?}");
    assert!(
        o.iter().all(|o| *o >= 1.9),
        "errors {errors:?}: orders {o:?}"
    );
}

/// DFG 2D-1 at n = 10 with PMII and the pressure-stabilised projection
/// (`time.pressure_stabilization = 0.2`, docs/eulerian.md (S.1)-(S.3)): the steady loads at cfl
/// 0.5 and 0.25 (measured: the same cD 5.85094, cL 0.01109, dp 0.11729 Pa, La 0.09595 m to every
/// printed digit, 55 s and 140 s on both cores; PMIII's change by 0.3%, 6%, 1.7% and 1.4% over
/// the same halving). Asserted: equal to 1e-6 relative. About 3 minutes:
/// `cargo test --release --test flows -- --ignored open_boundaries::the_stabilised`.
#[test]
#[ignore]
fn the_stabilised_dfg_2d1_steady_state_does_not_depend_on_dt() {
    let loads = |cfl: f64| {
        let sets = [
            "time.scheme=\"pmii\"".to_string(),
            "time.pressure_stabilization=0.2".to_string(),
            format!("time.cfl={cfl}"),
        ];
        dfg_2d1_steady(&format!("stabilised-{cfl}"), &sets)
    };
    let (coarse, fine) = (loads(0.5), loads(0.25));
    eprintln!("stabilised DFG 2D-1: cfl 0.5 {coarse:?}, cfl 0.25 {fine:?}");
    for (a, b) in coarse.iter().zip(&fine) {
        assert!(
            (a - b).abs() <= 1e-6 * b.abs(),
            "{coarse:?} against {fine:?}"
        );
    }
}

/// DFG 2D-2 (Re = 100) at n = 10 with PMII and the pressure-stabilised projection
/// (`alpha = 0.02`; 0.05 and above diverge from the front stagnation point, docs/eulerian.md),
/// from the kick `initial.v = 0.5 exp(-((x-3)^2 + (y-2)^2)/0.5)` to t = 40, at cfl 0.2 and 0.1:
/// `[cD_max, cL_max, St, dp]` from the lift's last period. Measured: 2.99511 / 2.99506,
/// 1.09059 / 1.08925, 0.29271 / 0.29256, 2.51864 / 2.51950 Pa (103 s / 246 s on both cores);
/// PMIII's change by 5.5%, 14%, 1.7% and 2.4% over the same halving. Asserted: the two within
/// 0.5% of each other, a quarter of the 2% the benchmark's maxima are asked to meet. About 8
/// minutes: `cargo test --release --test flows -- --ignored open_boundaries::the_stabilised_dfg_2d2`.
#[test]
#[ignore]
fn the_stabilised_dfg_2d2_converges_in_dt() {
    let maxima = |cfl: f64| {
        let dir = std::env::temp_dir().join(format!("isph-dfg2-{cfl}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let sets = [
            "time.scheme=\"pmii\"".to_string(),
            "time.pressure_stabilization=0.02".to_string(),
            format!("time.cfl={cfl}"),
            "time.t_end=40".to_string(),
            "initial.v=\"0.5*exp(-((x-3)^2+(y-2)^2)/0.5)\"".to_string(),
        ];
        let cfg = CaseSettings::load(&case_path("cases/dfg_2d2.toml"), &sets).expect("case");
        let opts = isph::run::RunOptions {
            out: Some(dir.clone()),
            ..Default::default()
        };
        isph::run::run(&cfg, &opts).expect("run");
        let names = [
            "cD_max (momentum balance)",
            "cL_max (momentum balance)",
            "St (wall-stress lift)",
            "dp (Pa)",
        ];
        let q = cylinder_rows(&dir, cylinder::Benchmark::Periodic, names);
        let _ = std::fs::remove_dir_all(&dir);
        q
    };
    let (coarse, fine) = (maxima(0.2), maxima(0.1));
    eprintln!("stabilised DFG 2D-2: cfl 0.2 {coarse:?}, cfl 0.1 {fine:?}");
    for (a, b) in coarse.iter().zip(&fine) {
        assert!(
            (a - b).abs() <= 0.005 * b.abs(),
            "{coarse:?} against {fine:?}"
        );
    }
}
