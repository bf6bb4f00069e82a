//! The pinned Neumann pressure problem of a non-symmetric matrix (time::compatibility): the
//! right side loses its component along the left null vector, so that the pinned system meets
//! every row, the pinned one included. Its exact consequence: `phi` at the pinned particle
//! (row 0) is 0, where pinning alone leaves `phi_0 = l . b`, the strength of a point source.

use crate::common::case_path;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::time::step::Simulation;

/// `max |phi| / |phi_0|` after `steps` steps of `case` with `sets`.
fn pinned_phi_ratio(case: &str, sets: &[&str], steps: usize) -> f64 {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let cfg = CaseSettings::load(&case_path(case), &sets).expect("valid case");
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..steps {
        sim.step().expect("step");
    }
    let phi = &sim.particles.phi;
    let largest = phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!(
        "{case} {sets:?}: phi_0 = {:.3e}, max |phi| = {largest:.3e}",
        phi[0]
    );
    largest / phi[0].abs()
}

/// Corrected operators on periodic Taylor–Green (fixed, ALE and Lagrangian particles) and
/// tangent images in the cavity: `phi_0` is 0 to the solver tolerance (1e-10 relative), so at
/// least 1e6 times below `max |phi|`. Pinning alone gives ratios of order 1-100.
#[test]
fn the_pinned_row_holds_no_point_source() {
    let tg = "cases/taylor_green.toml";
    let runs: [(&str, &[&str], usize); 4] = [
        (
            tg,
            &[
                "resolution.n=16",
                "particles.motion=eulerian",
                "particles.shifting=none",
            ],
            3,
        ),
        (tg, &["resolution.n=16", "particles.motion=ale"], 3),
        (
            tg,
            &[
                "resolution.n=16",
                "particles.motion=lagrangian",
                "particles.shifting=none",
            ],
            3,
        ),
        ("cases/cavity.toml", &["resolution.n=16"], 3),
    ];
    for (case, sets, steps) in runs {
        let ratio = pinned_phi_ratio(case, sets, steps);
        assert!(
            ratio > 1e6,
            "{case} {sets:?}: max |phi| / |phi_0| = {ratio:.3e}"
        );
    }
}

/// A symmetric pinned matrix (mirror images, the plain operators: the half channel) needs no
/// left null vector: its columns sum to the pin alone, so no transposed solve is done (one
/// pressure solve per outer iteration, against its two viscous ones). Reading the pin's
/// amount anywhere but `pin_value` would see an asymmetry and add a solve per configuration.
#[test]
fn a_symmetric_pinned_matrix_needs_no_left_null_vector() {
    let sets = [
        "resolution.n=20".to_string(),
        "boundary.images=\"mirror\"".to_string(),
    ];
    let cfg = CaseSettings::load(&case_path("cases/poiseuille.toml"), &sets).expect("valid case");
    let s = setup(&cfg);
    let mut sim = Simulation::new(s.model, s.particles);
    for _ in 0..3 {
        let stats = sim.step().expect("step");
        assert!(stats.pressure_solves > 0);
        assert_eq!(2 * stats.pressure_solves, stats.viscous_solves, "{stats:?}");
    }
}
