//! Start-up Couette flow with a moving wall against its exact series solution.

mod common;
use common::{errors, orders, run_case, sets, K_ROOT};

#[test]
fn frozen_particles_converge_at_second_order() {
    let errors = errors("couette.toml", &[20, 40], K_ROOT, "frozen");
    let o = orders(&errors);
    eprintln!("couette frozen: errors {errors:?}, order {o:?}");
    assert!(o[0] > 1.95 && errors[1] < 3e-4, "errors {errors:?}");
}

/// Moving particles: the sheared lattice adds a k-only error, reported here.
#[test]
fn lagrangian_error_is_small() {
    let s = run_case("couette.toml", &sets(40, 1.544, "lagrangian"));
    eprintln!(
        "couette lagrangian N=40: rms {:.3e}, max |v| {:.2e}",
        s.rms_error_ux, s.max_abs_uy
    );
    assert!(s.rms_error_ux < 6e-4 && s.max_abs_uy < 3e-3);
}
