//! Start-up Couette flow with a moving wall against its exact series solution.

use crate::common::{errors, orders, run_case, sets, K_ROOT};

/// Frozen particles at the lattice root: second order (expected 2).
#[test]
fn frozen_particles_converge_at_second_order() {
    let errors = errors("cases/couette.toml", &[20, 40], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("couette frozen: errors {errors:?}, order {o:?}");
    assert!(o[0] > 1.95, "errors {errors:?}");
}

/// Moving particles at the root: the sheared lattice adds a k-only error (issue 11) on top of
/// the frozen, second-order one, about as large again at N = 40 (measured 4.8e-4 against
/// 2.45e-4); this guards it from growing past 2.5 times the frozen error, and the spurious
/// cross-stream velocity below 1% of the wall speed.
#[test]
fn lagrangian_error_stays_near_the_frozen_error() {
    let frozen = run_case("cases/couette.toml", &sets(40, K_ROOT, "frozen"));
    let moving = run_case("cases/couette.toml", &sets(40, K_ROOT, "lagrangian"));
    eprintln!(
        "couette N=40: frozen {:.3e}, lagrangian {:.3e}, max |v| {:.2e}",
        frozen.u_error_rms.unwrap(),
        moving.u_error_rms.unwrap(),
        moving.max_abs_v.unwrap()
    );
    assert!(moving.u_error_rms.unwrap() < 2.5 * frozen.u_error_rms.unwrap());
    assert!(moving.max_abs_v.unwrap() < 1e-2);
}
