//! Poiseuille flow (METHOD.md §9) against its exact series solution.

mod common;
use common::{errors, orders, run_case, sets, K_ROOT};

/// Frozen particles at the lattice root of k: the spatial scheme is second order.
#[test]
fn frozen_particles_at_lattice_root_converge_at_second_order() {
    let errors = errors("poiseuille.toml", &[20, 40, 80], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("frozen k = {K_ROOT}: errors {errors:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p > 1.95), "orders {o:?}");
    assert!(errors[1] < 1.5e-3);
}

/// Moving particles at k = 1.544 (the smallest N = 40 error on a 0.002 grid around 1.55).
#[test]
fn lagrangian_best_k_error_and_order() {
    let k = 1.544;
    let s20 = run_case("poiseuille.toml", &sets(20, k, "lagrangian"));
    let s40 = run_case("poiseuille.toml", &sets(40, k, "lagrangian"));
    let o = orders(&[s20.rms_error_ux, s40.rms_error_ux]);
    eprintln!(
        "lagrangian k = {k}: N=20 {:.3e}, N=40 {:.3e}, order {o:?}",
        s20.rms_error_ux, s40.rms_error_ux
    );
    assert!(s40.rms_error_ux <= 1.5e-3, "{}", s40.rms_error_ux);
    assert!(o[0] >= 1.8);
    // no spurious cross-stream flow to speak of, and the outer iterations converge quickly
    assert!(s40.max_abs_uy < 1e-4, "max |v| = {}", s40.max_abs_uy);
    assert!(s40.mean_position_iterations <= 3.0);
}

/// The same claim up to N = 80 (about 10 s in release).
#[test]
fn lagrangian_best_k_order_up_to_n80() {
    let k = 1.544;
    let errors = errors("poiseuille.toml", &[20, 40, 80], k, "lagrangian");
    let o = orders(&errors);
    eprintln!("lagrangian k = {k}: errors {errors:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p >= 1.8), "orders {o:?}");
}

/// At a k far from the lattice root the k-only error dominates and convergence stalls.
#[test]
fn away_from_the_root_convergence_stalls() {
    let e = errors("poiseuille.toml", &[20, 40], 1.6, "frozen");
    assert!(orders(&e)[0] < 1.0, "errors {e:?}");
}

/// PMII and PMIII agree on Poiseuille, whose pressure is uniform.
#[test]
fn pmii_matches_pmiii_and_pressure_is_uniform() {
    let mut s = sets(40, 1.544, "lagrangian");
    let p3 = run_case("poiseuille.toml", &s);
    s.push("time.scheme=pmii".into());
    let p2 = run_case("poiseuille.toml", &s);
    eprintln!(
        "PMIII {:.4e} (p range {:.2e}), PMII {:.4e} (p range {:.2e})",
        p3.rms_error_ux, p3.pressure_range, p2.rms_error_ux, p2.pressure_range
    );
    assert!((p3.rms_error_ux - p2.rms_error_ux).abs() < 0.05 * p3.rms_error_ux);
    // The forcing is equivalent to a pressure drop of 8 per unit length. PMIII is uniform to
    // 2.5e-4 of it; PMII accumulates -(1/2) div u* in p^{n+1/2} over the steps: 2.5e-3 of it.
    assert!(
        p3.pressure_range < 2e-3,
        "PMIII p range {}",
        p3.pressure_range
    );
    assert!(
        p2.pressure_range < 2e-2,
        "PMII p range {}",
        p2.pressure_range
    );
}

/// A NaN in a field stops the step, naming the step, the quantity and the particle.
#[test]
fn nan_in_a_field_is_reported_with_step_and_particle() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/poiseuille.toml");
    let cfg = isph::case::settings::CaseSettings::load(&path, &["resolution.n=10".into()]).unwrap();
    let s = isph::case::setup::setup(&cfg);
    let mut solver = isph::time::step::Solver::new(s.model, s.particles);
    solver.step().unwrap();
    solver.particles.vel[3][0] = f64::NAN;
    match solver.step() {
        Err(isph::Error::NonFinite {
            step,
            particle,
            quantity,
        }) => {
            assert_eq!((step, particle), (2, 3));
            assert!(quantity.contains("u^n"));
        }
        other => panic!("expected a NonFinite error, got {other:?}"),
    }
}

/// The MIC(0) preconditioner changes iteration counts, not the answer.
#[test]
fn mic0_preconditioner_gives_the_same_solution_in_fewer_iterations() {
    let mut s = sets(80, 1.544, "frozen");
    let ic = run_case("poiseuille.toml", &s);
    s.push("solver.preconditioner=mic0".into());
    let mic = run_case("poiseuille.toml", &s);
    eprintln!(
        "pressure iterations: IC(0) {:.1}, MIC(0) {:.1}",
        ic.mean_cg_iterations_pressure, mic.mean_cg_iterations_pressure
    );
    assert!((ic.rms_error_ux - mic.rms_error_ux).abs() < 1e-8);
    assert!(mic.mean_cg_iterations_pressure < ic.mean_cg_iterations_pressure);
}

/// The slow part of the error study: frozen particles at the lattice root stay second order up
/// to N = 160 (12 800 particles, about 20 s):
/// `cargo test --release --test poiseuille -- --ignored`.
#[test]
#[ignore = "slow: N = 160"]
fn frozen_root_second_order_up_to_n160() {
    let errors = errors("poiseuille.toml", &[40, 80, 160], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("frozen k = {K_ROOT}: errors {errors:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p > 1.95), "orders {o:?}");
}
