//! The machinery of scale must not change the solution: re-sorting the particles in memory, the
//! multigrid preconditioner and its hierarchies kept across steps. Each run solves the same
//! equations to a relative residual of 1e-13, so two runs may differ by that residual carried
//! through a few steps (well below 1e-9 of the velocity scale), and by nothing else.

use crate::common::case_path;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::vec2::Vec2;
use isph::sph::particles::Particles;
use isph::time::step::Simulation;

/// Relative residual of every linear solve in these runs.
const TOLERANCE: &str = "solver.tolerance=1e-13";
/// Largest difference allowed between two runs, relative to the largest speed.
const AGREE: f64 = 1e-9;

/// The particles at the end of `case` with `sets` (identity order), the preconditioner builds
/// and re-sorts over the run, and its steps.
fn final_state(case: &str, sets: &[&str]) -> (Particles, usize, usize, usize) {
    let path = case_path(case);
    let mut list: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    list.push(TOLERANCE.into());
    let cfg = CaseSettings::load(&path, &list).expect("valid case");
    let s = setup(&cfg);
    let mut solver = Simulation::new(s.model, s.particles);
    let (mut builds, mut resorts) = (0, 0);
    for _ in 0..cfg.n_steps() {
        let st = solver.step().expect("step");
        builds += st.preconditioner_builds;
        resorts += st.resorts;
    }
    (
        solver.particles.in_id_order(),
        builds,
        resorts,
        cfg.n_steps(),
    )
}

fn max_difference(a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

fn assert_same(a: &Particles, b: &Particles, what: &str) {
    let speed = a.vel.iter().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
    let du = max_difference(&a.vel, &b.vel);
    let dx = max_difference(&a.pos, &b.pos);
    eprintln!("{what}: max |du| {du:.2e} (speed {speed:.2e}), max |dx| {dx:.2e}");
    assert!(du <= AGREE * speed, "{what}: velocities differ by {du}");
    assert!(dx <= AGREE, "{what}: positions differ by {dx}");
}

/// Taylor–Green (moving particles, shifting, consistent operators: BiCGSTAB) re-sorted at every
/// step against never: the same particles end in the same state, and the outputs' identity
/// order is the initial one.
#[test]
fn resorting_the_memory_order_leaves_the_solution_unchanged() {
    let base = ["resolution.n=20", "time.t_end=0.1"];
    let never = [&base[..], &["particles.sort_interval=0"]].concat();
    let every = [&base[..], &["particles.sort_interval=1"]].concat();
    let (a, _, none, _) = final_state("cases/taylor_green.toml", &never);
    let (b, _, resorts, _) = final_state("cases/taylor_green.toml", &every);
    assert_eq!(none, 0);
    assert!(resorts >= 1, "the particles were never re-sorted");
    assert!(b.id.iter().enumerate().all(|(k, &i)| k as u32 == i));
    assert_same(&a, &b, "re-sorted every step");
}

/// Poiseuille (PCG) and Taylor–Green (BiCGSTAB) with AMG, hierarchies kept across steps, against
/// IC(0)/ILU(0) rebuilt every step: the same solution, with fewer preconditioner builds than
/// one per system and step.
#[test]
fn multigrid_and_kept_hierarchies_leave_the_solution_unchanged() {
    let cases = [
        (
            "cases/poiseuille.toml",
            vec!["resolution.n=40", "time.t_end=2.5e-3"],
        ),
        (
            "cases/taylor_green.toml",
            vec!["resolution.n=20", "time.t_end=0.1"],
        ),
    ];
    for (case, base) in cases {
        let ic0 = [&base[..], &["solver.preconditioner=\"ic0\""]].concat();
        let amg = [&base[..], &["solver.preconditioner=\"amg\""]].concat();
        let (a, _, _, _) = final_state(case, &ic0);
        let (b, builds, _, steps) = final_state(case, &amg);
        assert!(
            steps >= 4 && builds < 3 * steps,
            "{case}: {builds} hierarchies in {steps} steps"
        );
        assert_same(&a, &b, case);
    }
}

/// Hierarchies kept across steps are carried through re-sorts (renumbered with the particles,
/// `Amg::renumbered`) and judged per unit of residual reduction, so that the warm-started,
/// nearly converged solves of Poiseuille's `v` (0-2 iterations) do not set off rebuilds: the
/// half channel (AMG for all three systems, re-sorted every 2 steps, 40 steps) builds each
/// system's hierarchy once, and ends where runs that rebuild every hierarchy at every
/// configuration end. (Before: 3 builds for 100 steps at 1e5 particles took 34, the re-sorts
/// dropping the hierarchies and the per-solve rule rebuilding the `v` system; 1e5 particles,
/// 100 steps: set-up 17.1 -> 1.6 s, the same iterations.)
#[test]
fn kept_hierarchies_survive_resorts_and_short_solves() {
    let case = "cases/poiseuille.toml";
    let base = [
        "resolution.n=40",
        "time.t_end=5e-3",
        "solver.preconditioner=\"amg\"",
        "solver.pressure_preconditioner=\"amg\"",
        "particles.sort_interval=2",
    ];
    let rebuilt = [&base[..], &["solver.reuse_hierarchy=false"]].concat();
    let (a, builds, resorts, steps) = final_state(case, &base);
    let (b, rebuilds, _, _) = final_state(case, &rebuilt);
    eprintln!("{builds} builds kept, {rebuilds} rebuilt, {resorts} re-sorts in {steps} steps");
    assert!(resorts >= 2, "{resorts} re-sorts");
    assert!(builds <= 3, "{builds} builds in {steps} steps");
    assert_same(&a, &b, "kept through re-sorts");
}

/// The multigrid preconditioner is what scales: on the pressure matrix (5.2) of the half channel
/// its PCG iterations stay flat from 3,200 to 51,200 particles (at most 1.3x, the scaling
/// target), where IC(0)'s grow with the resolution (O(1/h) in theory, 4x here; at least 2x).
#[test]
fn multigrid_iterations_stay_flat_as_the_channel_is_refined() {
    use isph::linalg::krylov::Preconditioner;
    use isph::study::solvers::{first_systems, trial};
    let its = |n: usize, kind| {
        let path = case_path("cases/poiseuille.toml");
        let cfg = CaseSettings::load(&path, &[format!("resolution.n={n}")]).expect("case");
        let s = setup(&cfg);
        let systems = first_systems(&s.model, &s.particles);
        let pressure = systems
            .iter()
            .find(|s| s.name == "pressure")
            .expect("pressure");
        let t = trial(&pressure.matrix, kind, 1e-10).expect("solves");
        // the pinned Neumann matrix is ill-conditioned: the residual is the measure, not x - x_true
        assert!(t.residual <= 1e-10, "{t:?}");
        t.iterations
    };
    let amg = [its(80, Preconditioner::Amg), its(320, Preconditioner::Amg)];
    let ic0 = [its(80, Preconditioner::Ic0), its(320, Preconditioner::Ic0)];
    eprintln!("AMG {amg:?}, IC(0) {ic0:?}");
    assert!(amg[1] as f64 <= 1.3 * amg[0] as f64, "AMG {amg:?}");
    assert!(ic0[1] >= 2 * ic0[0], "IC(0) {ic0:?} should grow with 1/h");
}

/// Neighbour lists from Verlet candidates are the fresh search's: with and without a skin the
/// runs end bit for bit in the same state (periodic Taylor–Green, mirror images of Poiseuille,
/// marker tangents of Taylor–Couette, Couette's particles crossing the periodic side), and the
/// candidates did serve.
#[test]
fn verlet_candidates_leave_the_solution_bit_for_bit_unchanged() {
    let cases = [
        (
            "cases/taylor_green.toml",
            vec!["resolution.n=20", "time.t_end=0.1"],
        ),
        (
            "cases/poiseuille.toml",
            vec!["resolution.n=40", "time.t_end=2.5e-3"],
        ),
        (
            "cases/taylor_couette.toml",
            vec!["resolution.n=10", "time.t_end=0.1"],
        ),
        // particles crossing the periodic side: candidates follow their copies across it
        (
            "cases/couette.toml",
            vec!["resolution.n=20", "particles.sort_interval=0"],
        ),
    ];
    for (case, base) in cases {
        let run = |skin: &str| {
            let path = case_path(case);
            let mut list: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            list.push(format!("particles.neighbour_skin={skin}"));
            let cfg = CaseSettings::load(&path, &list).expect("valid case");
            let s = setup(&cfg);
            let mut solver = Simulation::new(s.model, s.particles);
            for _ in 0..cfg.n_steps() {
                solver.step().expect("step");
            }
            (solver.particles.in_id_order(), solver.neighbour_searches())
        };
        let (fresh, none) = run("0");
        let (reused, (searches, reuses)) = run("0.3");
        assert_eq!(none, (0, 0));
        assert!(
            reuses > searches,
            "{case}: {searches} searches, {reuses} reuses"
        );
        assert_eq!(fresh.pos, reused.pos, "{case}");
        assert_eq!(fresh.vel, reused.vel, "{case}");
        assert_eq!(fresh.pressure, reused.pressure, "{case}");
    }
}

/// `solver.change_tolerance` (issue 24 item 4): each solve also stops once its residual has
/// fallen by the factor from the warm start's. On the seed's half channel (N = 40, PCG with
/// AMG, 26 steps) a factor 1e-6 leaves the velocity within 1e-6 of the largest speed of the run
/// solved to 1e-10 of `|b|` (the solution changes by at most the factor times the step's own
/// change), in fewer pressure iterations: the warm start's residual is small against `|b|`.
#[test]
fn a_tolerance_on_the_steps_own_change_takes_fewer_iterations_for_the_same_solution() {
    let run = |extra: &[&str]| {
        let path = case_path("cases/poiseuille.toml");
        let base = [
            "resolution.n=40",
            "time.t_end=2.5e-3",
            "solver.preconditioner=\"amg\"",
        ];
        let sets: Vec<String> = base.iter().chain(extra).map(|s| s.to_string()).collect();
        let cfg = CaseSettings::load(&path, &sets).expect("valid case");
        let s = setup(&cfg);
        let mut solver = Simulation::new(s.model, s.particles);
        let mut iterations = 0;
        for _ in 0..cfg.n_steps() {
            iterations += solver.step().expect("step").pressure_iterations;
        }
        (solver.particles.in_id_order(), iterations)
    };
    let (a, full) = run(&[]);
    let (b, relative) = run(&["solver.change_tolerance=1e-6"]);
    let speed = a.vel.iter().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
    let du = max_difference(&a.vel, &b.vel);
    eprintln!("pressure iterations {full} -> {relative}; max |du| {du:.2e} of {speed:.2e}");
    assert!(du <= 1e-6 * speed, "velocities differ by {du}");
    assert!(relative < full, "{relative} iterations against {full}");
}
