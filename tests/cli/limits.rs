//! Bounded work for every input: what a case file or flag asks for is estimated and refused
//! (exit code 2, naming the key or flag and the number) before it is allocated or looped over.

use crate::common::case_path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// `isph ARGS...` with the time it took.
fn isph(args: &[&str]) -> (Output, Duration) {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .output()
        .expect("binary runs");
    (out, start.elapsed())
}

/// Refused with exit code 2 within `seconds`, the message holding every `needle`.
fn refused(args: &[&str], needles: &[&str], seconds: f64) {
    let (out, took) = isph(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(took.as_secs_f64() < seconds, "{args:?}: {took:?}");
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("isph-limits-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `/dev/zero` was read until the memory ran out; a 100 MB file took 27 s to abort. At most
/// 4 MiB and one byte are read.
#[test]
fn endless_and_huge_case_files_are_refused_unread() {
    refused(
        &["run", "/dev/zero"],
        &["/dev/zero", "larger than 4 MiB"],
        5.0,
    );
    let dir = scratch("huge");
    let big = dir.join("big.toml");
    let text = std::fs::read_to_string(case_path("cases/couette.toml")).unwrap();
    let padding = format!("# {}\n", "x".repeat(1 << 20));
    std::fs::write(&big, text + &padding.repeat(5)).unwrap();
    let b = big.display().to_string();
    refused(&["run", &b], &["big.toml", "larger than 4 MiB"], 5.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The markers of a wall are counted from its length before one is placed: a zigzag of 4e4
/// edges across the box at N = 100 would take 4e6 of them.
#[test]
fn too_many_markers_are_refused_before_placing() {
    let dir = scratch("markers");
    let text = std::fs::read_to_string(case_path("cases/couette.toml")).unwrap();
    let zigzag: Vec<String> = (0..40_001)
        .map(|i| format!("[{}, {}]", i % 2, 0.25 + 0.5 * (i % 2) as f64))
        .collect();
    let wall = format!(
        "[[wall]]\nname = \"zigzag\"\nshape = \"polyline\"\npoints = [{}]\ncondition = \"no_slip\"\n\n[exact]",
        zigzag.join(", ")
    );
    let case = dir.join("zigzag.toml");
    std::fs::write(&case, text.replace("[exact]", &wall)).unwrap();
    let c = case.display().to_string();
    let needles = [
        "key `boundary.marker_spacing`",
        "4.520202e6 markers on the walls; at most 4e6",
    ];
    refused(&["run", &c, "--set", "resolution.n=100"], &needles, 10.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Adaptive steps are counted from the step conditions at set-up: the tank with
/// `physics.velocity = 1e-4` (1/Fr^2 = 9.8e8) hung, `time.cfl = 1e-300` ended in a NaN solver
/// failure at step 2.
#[test]
fn adaptive_runs_of_too_many_steps_are_refused() {
    let c = case_path("cases/hydrostatic.toml").display().to_string();
    let needles = [
        "key `time.gravity_wave`",
        "max|f| = 9.81e8",
        "at least 1.274e7 steps to t_end = 2e1; at most 1e7",
    ];
    refused(
        &["run", &c, "--set", "physics.velocity=1e-4"],
        &needles,
        10.0,
    );
    let needles = ["key `time.cfl`", "at least 8e302 steps"];
    refused(&["run", &c, "--set", "time.cfl=1e-300"], &needles, 10.0);
}

/// Filling the lattice tests every node against every part, a polygon costing one test per
/// vertex: 2e4 vertices on 1e6 nodes would be 2e10 tests.
#[test]
fn fluid_polygons_of_too_many_vertices_for_the_lattice_are_refused() {
    let dir = scratch("polygon");
    let text = std::fs::read_to_string(case_path("cases/couette.toml")).unwrap();
    let m = 20_000;
    let ring: Vec<String> = (0..=m)
        .map(|i| {
            let a = std::f64::consts::TAU * (i % m) as f64 / m as f64;
            format!("[{:.9}, {:.9}]", 0.5 + 0.2 * a.cos(), 0.5 + 0.2 * a.sin())
        })
        .collect();
    let hole = format!(
        "[[fluid]]\nshape = \"polygon\"\noperation = \"subtract\"\nvertices = [{}]\n\n[[wall]]",
        ring.join(", ")
    );
    let case = dir.join("hole.toml");
    std::fs::write(&case, text.replacen("[[wall]]", &hole, 1)).unwrap();
    let c = case.display().to_string();
    let needles = ["key `fluid`", "2.0001e10 point tests; at most 1e10"];
    refused(&["run", &c, "--set", "resolution.n=1000"], &needles, 10.0);
    std::fs::remove_dir_all(&dir).unwrap();
}
