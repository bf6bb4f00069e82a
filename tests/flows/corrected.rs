//! `kernel.operators = "corrected"` (issue 11): consistent operators keep moving particles at
//! second order where the standard ones stall on the sheared lattice.

use crate::common::{orders, run_case, sets, K_ROOT};

fn corrected(n: usize, motion: &str) -> Vec<String> {
    let mut s = sets(n, K_ROOT, motion);
    s.push("kernel.operators=corrected".into());
    s
}

/// Start-up Couette flow with moving particles: second order from N = 20 to 40 (expected 2;
/// the standard operators give 1.32 from N = 20 to 40 and stall beyond), the same error as
/// frozen particles to 1%, solved by BiCGSTAB on a non-symmetric pressure matrix.
#[test]
fn couette_moving_particles_converge_at_second_order() {
    let s: Vec<_> = [20, 40]
        .iter()
        .map(|&n| run_case("cases/couette.toml", &corrected(n, "lagrangian")))
        .collect();
    let e: Vec<f64> = s.iter().map(|s| s.velocity_error_rms.unwrap()).collect();
    let o = orders(&e);
    let frozen = run_case("cases/couette.toml", &corrected(40, "frozen"));
    let ef = frozen.velocity_error_rms.unwrap();
    eprintln!(
        "corrected Couette: lagrangian {e:?}, order {o:?}, frozen N=40 {ef:.4e}, asymmetry {:.2e}",
        s[1].pressure_matrix_asymmetry
    );
    assert!(o[0] >= 1.9, "order {o:?}");
    assert!((e[1] - ef).abs() < 0.01 * ef, "{} vs {ef}", e[1]);
    assert_eq!(s[1].linear_solver, "bicgstab");
    assert!(
        s[1].pressure_matrix_asymmetry > 1e-6,
        "a symmetric matrix would need no BiCGSTAB"
    );
}

/// The same to N = 80 (about 15 s):
/// `cargo test --release --test flows -- --ignored corrected::`.
#[test]
#[ignore = "slow: N = 80 with corrected operators"]
fn couette_moving_particles_second_order_up_to_n80() {
    let e: Vec<f64> = [20, 40, 80]
        .iter()
        .map(|&n| run_case("cases/couette.toml", &corrected(n, "lagrangian")))
        .map(|s| s.velocity_error_rms.unwrap())
        .collect();
    let o = orders(&e);
    eprintln!("corrected Couette lagrangian: {e:?}, orders {o:?}");
    assert!(o.iter().all(|&p| p >= 1.9), "orders {o:?}");
}

/// Taylor–Green at t = 0.1: with corrected operators the pressure converges (orders above 2
/// from N = 20 to 40; the standard operators stall near 1 of the exact RMS 21), within 5% of
/// the exact pressure's RMS at N = 40.
#[test]
fn taylor_green_pressure_converges() {
    let run = |n: usize| {
        let sets = [
            format!("resolution.n={n}"),
            "time.t_end=0.1".to_string(),
            "kernel.operators=corrected".to_string(),
            "time.scheme=pmiii".to_string(),
            "particles.shifting=none".to_string(),
        ];
        run_case("cases/taylor_green.toml", &sets)
            .pressure_error_rms
            .unwrap()
    };
    let (p20, p40) = (run(20), run(40));
    let o = (p20 / p40).log2();
    // RMS of the exact pressure at t = 0.1: (Re / 4) exp(2 b t), b = -8 pi^2 / Re
    let exact = 25.0 * (-16.0 * std::f64::consts::PI.powi(2) * 0.1 / 100.0).exp();
    eprintln!("corrected TG pressure: {p20:.3e} {p40:.3e}, order {o:.2}, exact rms {exact:.2}");
    assert!(o >= 1.8 && p40 < 0.05 * exact, "{p20} {p40}");
}

/// Poiseuille with moving particles at two k fixed in advance: second order from N = 10 to 40
/// with `corrected` (the standard operators' orders fall to 1.70 and 1.14 at k = 2 here).
#[test]
fn poiseuille_moving_particles_second_order_at_two_k() {
    for k in [K_ROOT, 2.0] {
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|&n| {
                let mut s = sets(n, k, "lagrangian");
                s.push("kernel.operators=corrected".into());
                run_case("cases/poiseuille.toml", &s)
                    .velocity_error_rms
                    .unwrap()
            })
            .collect();
        let o = orders(&e);
        eprintln!("corrected Poiseuille k = {k}: {e:?}, orders {o:?}");
        assert!(o.iter().all(|&p| p >= 1.9), "k = {k}: orders {o:?}");
    }
}

/// The k-only error is gone: at N = 20 the corrected Poiseuille error grows monotonically with
/// `h = k dx` over k = 1.0 .. 2.5, where the standard operators' error has local minima at the
/// roots of the lattice moment (1.087, 1.245, 1.547, ...).
#[test]
fn error_grows_monotonically_with_k() {
    let e: Vec<f64> = (0..11)
        .map(|i| 1.0 + 0.15 * i as f64)
        .map(|k| {
            let mut s = sets(20, k, "lagrangian");
            s.push("kernel.operators=corrected".into());
            run_case("cases/poiseuille.toml", &s)
                .velocity_error_rms
                .unwrap()
        })
        .collect();
    eprintln!("corrected Poiseuille N = 20 against k: {e:?}");
    assert!(e.windows(2).all(|w| w[1] > w[0]), "{e:?}");
}

/// Taylor–Green at t = 0.1 with PMII and corrected operators: the velocity order
/// (>= 1.8) holds from N = 20 to 40 and the relative error at N = 40 is below 5e-3.
#[test]
fn taylor_green_pmii_velocity_order() {
    let run = |n: usize| {
        let sets = [
            format!("resolution.n={n}"),
            "time.t_end=0.1".to_string(),
            "time.scheme=pmii".to_string(),
            "kernel.operators=corrected".to_string(),
            "particles.shifting=none".to_string(),
        ];
        let s = run_case("cases/taylor_green.toml", &sets);
        s.velocity_error_rms_relative.unwrap()
    };
    let (e20, e40) = (run(20), run(40));
    let o = (e20 / e40).log2();
    eprintln!("corrected PMII TG velocity: {e20:.3e} {e40:.3e}, order {o:.2}");
    assert!(o >= 1.8 && e40 < 5e-3, "{e20} {e40}");
}
