//! Helpers shared by the integration tests.
#![allow(dead_code, reason = "each test binary uses a different subset")]

use isph::case::settings::CaseSettings;
use isph::run::{run, RunOptions, Summary};
use std::path::Path;

/// The lattice root of `-sum_j V F_ij x_ij^2 = 1` near 1.55: the k where the k-only
/// discretisation error of frozen particles vanishes (see `isph::sph::operators` tests).
pub const K_ROOT: f64 = 1.5470663;

/// Runs a shipped case with `--set` overrides, writing nothing.
pub fn run_case(file: &str, sets: &[String]) -> Summary {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(file);
    let cfg = CaseSettings::load(&path, sets).expect("valid case");
    run(&cfg, &RunOptions::default()).expect("run succeeds")
}

/// `--set` list for resolution, kernel ratio and particle motion.
pub fn sets(n: usize, k: f64, motion: &str) -> Vec<String> {
    vec![
        format!("resolution.n={n}"),
        format!("kernel.k={k}"),
        format!("particles.motion=\"{motion}\""),
    ]
}

/// Observed orders between successive resolutions (each doubling N).
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// RMS errors of `case` at each N for one k and motion.
pub fn errors(case: &str, ns: &[usize], k: f64, motion: &str) -> Vec<f64> {
    ns.iter()
        .map(|&n| run_case(case, &sets(n, k, motion)).rms_error_ux)
        .collect()
}

/// The lattice moment `M(k) = -sum_j V F_ij x_ij^2` of the square lattice (1 in the continuum),
/// summed directly over the lattice with the library's kernel (`dx = 1`).
pub fn lattice_moment(k: f64) -> f64 {
    let kernel = isph::sph::kernel::CubicSpline::new(k);
    let reach = (2.0 * k).ceil() as i32 + 1;
    let mut m = 0.0;
    for a in -reach..=reach {
        for b in -reach..=reach {
            if (a, b) != (0, 0) {
                let r = ((a * a + b * b) as f64).sqrt();
                m -= kernel.f(r) * (a * a) as f64;
            }
        }
    }
    m
}
