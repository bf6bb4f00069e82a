//! Poiseuille flow (METHOD.md §9) against its exact series solution.

use crate::common::{case_path, errors, lattice_moment, orders, run_case, sets, K_ROOT};

/// Frozen particles at the lattice root of k: the spatial scheme is second order.
#[test]
fn frozen_particles_at_lattice_root_converge_at_second_order() {
    let errors = errors("cases/poiseuille.toml", &[20, 40, 80], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("frozen k = {K_ROOT}: errors {errors:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p > 1.95), "orders {o:?}");
    assert!(errors[1] < 1.5e-3);
}

/// `K_ROOT` is the root of `M(k) = 1` near 1.55: the library's lattice sum vanishes there, and
/// it is the root found by the independent `scripts/lattice_sums.py` (1.5470663182).
#[test]
fn k_root_is_the_root_of_the_lattice_moment() {
    let slope = (lattice_moment(1.56) - lattice_moment(1.54)) / 0.02;
    assert!(
        (lattice_moment(K_ROOT) - 1.0).abs() < 1e-7 * slope.abs(),
        "{slope}"
    );
    assert!((K_ROOT - 1.5470663182).abs() < 1e-7);
}

/// Moving particles at the lattice root, fixed in advance: second order from N = 20 to 40
/// (expected 2), and still at least 1.75 to N = 80, where the sheared lattice's drift of the
/// moment (issue 11) starts to show; no cross-stream flow beyond 1e-4 of U.
#[test]
fn lagrangian_at_the_root_is_second_order_up_to_n80() {
    let s: Vec<_> = [20, 40, 80]
        .iter()
        .map(|&n| run_case("cases/poiseuille.toml", &sets(n, K_ROOT, "lagrangian")))
        .collect();
    let e: Vec<f64> = s.iter().map(|s| s.u_error_rms.unwrap()).collect();
    let o = orders(&e);
    eprintln!("lagrangian k = {K_ROOT}: errors {e:?}, orders {o:?}");
    assert!(o[0] >= 1.9 && o[1] >= 1.75, "orders {o:?}");
    assert!(
        s[1].max_abs_v.unwrap() < 1e-4,
        "max |v| = {}",
        s[1].max_abs_v.unwrap()
    );
    assert!(s[1].mean_position_iterations <= 3.0);
}

/// Away from the root the k-only error stops convergence at the plateau it predicts: frozen
/// particles see the viscosity scaled by `M(k)`, so the nearly steady profile at T is the
/// exact one divided by `M`: RMS error `|1 - 1/M(k)| rms(u_exact)` (4.9e-3 at k = 1.5). At
/// N = 80 the error is within 10% of it (the smoothing error, 2.8e-4 at the root, is the
/// rest), and it has grown from N = 40.
#[test]
fn away_from_the_root_the_error_is_the_predicted_plateau() {
    let k = 1.5;
    let m = lattice_moment(k);
    // RMS of the exact steady profile 1 - 4 y^2 over the N = 80 lattice rows (t / Re = 1)
    let rows = 40;
    let u2: f64 = (0..rows)
        .map(|j| {
            let y = (j as f64 + 0.5) / 80.0;
            (1.0 - 4.0 * y * y).powi(2)
        })
        .sum::<f64>()
        / rows as f64;
    let predicted = (1.0 - 1.0 / m).abs() * u2.sqrt();
    let e = errors("cases/poiseuille.toml", &[40, 80], k, "frozen");
    eprintln!("k = {k}: M = {m}, predicted plateau {predicted:.3e}, errors {e:?}");
    assert!(
        (e[1] - predicted).abs() < 0.1 * predicted && e[1] > e[0],
        "{e:?}"
    );
}

/// PMII and PMIII agree on Poiseuille, whose pressure is uniform.
#[test]
fn pmii_matches_pmiii_and_pressure_is_uniform() {
    let mut s = sets(40, K_ROOT, "lagrangian");
    let p3 = run_case("cases/poiseuille.toml", &s);
    s.push("time.scheme=pmii".into());
    let p2 = run_case("cases/poiseuille.toml", &s);
    eprintln!(
        "PMIII {:.4e} (p range {:.2e}), PMII {:.4e} (p range {:.2e})",
        p3.u_error_rms.unwrap(),
        p3.pressure_range,
        p2.u_error_rms.unwrap(),
        p2.pressure_range
    );
    assert!(
        (p3.u_error_rms.unwrap() - p2.u_error_rms.unwrap()).abs() < 0.05 * p3.u_error_rms.unwrap()
    );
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
    let path = case_path("cases/poiseuille.toml");
    let cfg = isph::case::settings::CaseSettings::load(&path, &["resolution.n=10".into()]).unwrap();
    let s = isph::case::setup::setup(&cfg);
    let mut solver = isph::time::step::Simulation::new(s.model, s.particles);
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
    let mut s = sets(80, K_ROOT, "frozen");
    let ic = run_case("cases/poiseuille.toml", &s);
    s.push("solver.preconditioner=mic0".into());
    let mic = run_case("cases/poiseuille.toml", &s);
    eprintln!(
        "pressure iterations: IC(0) {:.1}, MIC(0) {:.1}",
        ic.mean_pressure_iterations, mic.mean_pressure_iterations
    );
    assert!((ic.u_error_rms.unwrap() - mic.u_error_rms.unwrap()).abs() < 1e-8);
    assert!(mic.mean_pressure_iterations < ic.mean_pressure_iterations);
}

/// The slow part of the error study: frozen particles at the lattice root stay second order up
/// to N = 160 (12 800 particles, about 20 s):
/// `cargo test --release --test flows -- --ignored poiseuille::`.
#[test]
#[ignore = "slow: N = 160"]
fn frozen_root_second_order_up_to_n160() {
    let errors = errors("cases/poiseuille.toml", &[40, 80, 160], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("frozen k = {K_ROOT}: errors {errors:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p > 1.95), "orders {o:?}");
}
