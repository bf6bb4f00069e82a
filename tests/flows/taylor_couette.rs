//! Taylor–Couette on fixed particles (cases/taylor_couette_eulerian.toml, issue 18: the
//! fourth-order operators, Dirichlet images extrapolated to the circles) against the exact steady state
//! `u_theta = -r/3 + 4/(3r)` and the exact torque on the inner cylinder `-4 pi B = -16 pi / 3`.
//! Targets (issue 18): relative RMS velocity error at most 5e-4 at N = 40, order 1.9, the
//! wall-stress torque within 1% at N = 40. At N = 20 the same targets with the expected orders
//! give `5e-4 * 2^1.9 = 1.87e-3` for the velocity and `1% * 2^2 = 4%` for the torque.

use crate::common::{orders, run_case};
use isph::run::Summary;

fn tc(n: usize) -> Summary {
    run_case(
        "cases/taylor_couette_eulerian.toml",
        &[format!("resolution.n={n}")],
    )
}

const EXACT_TORQUE: f64 = -16.0 * std::f64::consts::PI / 3.0;

/// The relative errors of the wall-stress and volume-form torques on the inner cylinder.
fn torque_errors(s: &Summary) -> (f64, f64) {
    let l = s
        .wall_loads
        .iter()
        .find(|l| l.wall == "inner cylinder")
        .expect("inner cylinder load");
    let rel = |t: f64| ((t - EXACT_TORQUE) / EXACT_TORQUE).abs();
    (rel(l.torque), rel(l.volume_torque))
}

/// N = 20 (about 8 s): the velocity below the N = 20 share of the targets, 1.87e-3 (measured
/// 6.7e-4; the tangent-reflected images give 1.0e-2, fifteen times more), and both torques
/// within 4% (measured 0.03% and 0.50%).
#[test]
fn the_eulerian_taylor_couette_meets_the_targets_scaled_to_n20() {
    let s = tc(20);
    let e = s.velocity_error_rms_relative.unwrap();
    let (stress, volume) = torque_errors(&s);
    eprintln!("Taylor-Couette N = 20: velocity {e:.3e}, torques {stress:.3e} {volume:.3e}");
    assert!(e < 5e-4 * 2f64.powf(1.9), "velocity {e:.3e}");
    assert!(stress < 0.04 && volume < 0.04, "torques {stress} {volume}");
}

/// N = 20, 40, 80 (about 5 minutes on the 2-core machine):
/// `cargo test --release --test flows -- --ignored taylor_couette::`. The targets: at N = 40
/// the velocity at most 5e-4 and the wall-stress torque within 1%, the velocity's order at
/// least 1.9 on both refinements. Measured: 6.72e-4, 1.30e-4, 2.71e-5 (orders 2.37, 2.26),
/// torques (wall stress) 0.03%, 0.14%, 0.11%, (volume form) 0.50%, 0.0006%, 0.02%.
#[test]
#[ignore]
fn the_eulerian_taylor_couette_converges_to_the_targets() {
    let s: Vec<Summary> = [20, 40, 80].iter().map(|&n| tc(n)).collect();
    let e: Vec<f64> = s
        .iter()
        .map(|s| s.velocity_error_rms_relative.unwrap())
        .collect();
    let t: Vec<(f64, f64)> = s.iter().map(torque_errors).collect();
    let o = orders(&e);
    eprintln!("Taylor-Couette: velocity {e:?} orders {o:?}, torques {t:?}");
    assert!(e[1] <= 5e-4, "velocity at N = 40: {e:?}");
    assert!(o.iter().all(|&o| o >= 1.9), "orders {o:?}");
    assert!(t[1].0 <= 0.01 && t[1].1 <= 0.01, "torques at N = 40: {t:?}");
}
