//! Helpers shared by the integration tests (`tests/cli`, `tests/flows`, `tests/studies`).
#![allow(dead_code, reason = "each test binary uses a different subset")]

use isph::case::settings::CaseSettings;
use isph::run::{run, RunOptions, Summary};
use std::path::{Path, PathBuf};

/// The lattice root of `-sum_j V F_ij x_ij^2 = 1` near 1.55: the k where the k-only
/// discretisation error of frozen particles vanishes (see `isph::sph::operators` tests).
pub const K_ROOT: f64 = 1.5470663;

/// The absolute path of `name`, a file or folder under the crate root:
/// `case_path("cases/poiseuille.toml")`, `case_path("tests/cases/bad")`.
pub fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

/// The `*.toml` files of the folder `name` (relative to the crate), sorted.
pub fn case_files(name: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(case_path(name))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// Runs the case file `name` ([`case_path`]) with `--set` overrides, writing nothing.
pub fn run_case(name: &str, sets: &[String]) -> Summary {
    let cfg = CaseSettings::load(&case_path(name), sets).expect("valid case");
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

/// RMS errors of the case file `case` ([`case_path`]) at each N for one k and motion.
pub fn errors(case: &str, ns: &[usize], k: f64, motion: &str) -> Vec<f64> {
    ns.iter()
        .map(|&n| run_case(case, &sets(n, k, motion)).u_error_rms.unwrap())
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

/// Runs a cavity case (`case_path(case)`, with `sets`) into a scratch folder and compares its
/// last probe frame with Ghia, Ghia & Shin (1982) at Reynolds number `re`: the largest
/// deviations on the two centre-lines, and when the run was steady.
pub fn ghia_deviation(case: &str, sets: &[String], re: u32) -> ([f64; 2], Option<f64>) {
    let tag = sets.join("-").replace(['/', '=', '.'], "_");
    let dir = std::env::temp_dir().join(format!("isph-ghia-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = CaseSettings::load(&case_path(case), sets).expect("valid case");
    let opts = RunOptions {
        out: Some(dir.clone()),
        ..Default::default()
    };
    let summary = run(&cfg, &opts).expect("run succeeds");
    let c = isph::study::ghia::compare(&dir, re).expect("probes");
    let _ = std::fs::remove_dir_all(&dir);
    (c.max_deviation, summary.steady_at)
}
