//! The error study (METHOD.md §10): where the error minimum in k lies, and the study's CLI.

use crate::common::{case_path, lattice_moment};
use isph::study::jobs::{minima, parse_k, prepare, run_all, Job, Metric};
use std::process::Command;

fn jobs(n: usize, ks: &[f64], motion: &str) -> Vec<Job> {
    ks.iter()
        .map(|&k| Job {
            scheme: "pmiii".into(),
            motion: motion.into(),
            n,
            k,
        })
        .collect()
}

/// Where the k-scan has its minima: the frozen-particle error at N = 40 on k = 1.0 .. 2.1
/// (step 0.02) is dominated by the k-only term `|1 - 1/M(k)|`, so every local minimum of the
/// scan lies within one grid step of a local minimum of `|M(k) - 1|` computed from the lattice
/// sum (its roots 1.087, 1.245, 1.547 and its near-touches 1.78, 2.02), and the other way round.
/// Beyond k ~ 2.1 the smoothing error `(k dx)^2` at N = 40 is as large as the k-only term and the
/// minima move away (2.32 and 2.46 against 2.20 and 2.54): the window says where the claim holds.
#[test]
fn kscan_minima_sit_at_the_minima_of_the_lattice_moment() {
    let ks = parse_k("1.0:2.1:0.02").unwrap();
    let prepared = prepare(
        &case_path("cases/poiseuille.toml"),
        &[],
        &jobs(40, &ks, "frozen"),
    )
    .unwrap();
    let points = run_all(prepared, Metric::Velocity, || {}).unwrap();
    let e: Vec<Option<f64>> = points.iter().map(|p| p.error_rms).collect();
    let scan: Vec<f64> = minima(&e).1.iter().map(|&i| points[i].job.k).collect();
    let gap: Vec<Option<f64>> = ks
        .iter()
        .map(|&k| Some((lattice_moment(k) - 1.0).abs()))
        .collect();
    let moment: Vec<f64> = minima(&gap).1.iter().map(|&i| ks[i]).collect();
    eprintln!("scan minima {scan:?}; minima of |M - 1| {moment:?}");
    let near = |a: &[f64], b: &[f64]| a.iter().all(|x| b.iter().any(|y| (x - y).abs() <= 0.0201));
    assert!(
        near(&scan, &moment) && near(&moment, &scan),
        "{scan:?} vs {moment:?}"
    );
    // the global minimum is at the root 1.547 of the shipped cases
    let g = minima(&e).0.unwrap();
    assert!(
        (points[g].job.k - 1.5470663).abs() <= 0.0201,
        "global minimum at {}",
        points[g].job.k
    );
}

fn isph(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn study_commands_write_csv_and_plots() {
    let dir = std::env::temp_dir().join(format!("isph-study-{}", std::process::id()));
    let d = dir.display().to_string();
    let c = case_path("cases/poiseuille.toml").display().to_string();
    let out = isph(&[
        "study",
        "k-scan",
        &c,
        "--k",
        "1.4:1.6:0.1",
        "--n",
        "10",
        "--out",
        &d,
        "--set",
        "time.t_end=1.25e-3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("kscan.csv")).unwrap();
    assert!(csv
        .starts_with("scheme,n,dx,k,h,velocity_error_rms,velocity_error_max,n_steps,wall_seconds"));
    assert_eq!(csv.lines().count(), 4);
    assert!(String::from_utf8_lossy(&out.stdout).contains("global minimum at k ="));
    let out = isph(&[
        "study",
        "convergence",
        &c,
        "--k",
        "1.5",
        "--n",
        "10,20",
        "--out",
        &d,
        "--set",
        "time.t_end=1.25e-3",
        "--motion",
        "lagrangian,frozen",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    for png in ["kscan.png", "convergence.png", "order.png"] {
        assert_eq!(
            &std::fs::read(dir.join(png)).unwrap()[1..4],
            b"PNG",
            "{png}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_study_arguments_exit_with_code_2() {
    let c = case_path("cases/poiseuille.toml").display().to_string();
    for (args, needle) in [
        (vec!["--k", "2.0:1.0:0.1"], "empty range"),
        (vec!["--k", "0:1:0.5"], "positive"),
        (vec!["--k", "1.5", "--n", "11"], "--n"),
        (vec!["--k", "1.5", "--n", "ten"], "--n"),
        (
            vec!["--k", "3.0", "--n", "4"],
            "exceeds the periodic length",
        ),
        (vec!["--k", "1.5", "--scheme", "pm4"], "--scheme"),
        (vec!["--k", "1.5,1.5"], "`--k 1.5,1.5`: 1.5 is given twice"),
        (
            vec!["--k", "1.5", "--motion", "frozen,frozen"],
            "`--motion frozen,frozen`: frozen is given twice",
        ),
        (
            vec!["--k", "1.0:2.999:0.001", "--n", "10,20,40"],
            "6.000e3 runs; a study runs at most 5000",
        ),
    ] {
        let mut all = vec!["study", "k-scan", c.as_str()];
        all.extend(args.iter());
        let out = isph(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `solver.threads` sizes one pool for the whole study: a pool built and entered inside each
/// job of the study's parallel loop nested once per run and overflowed the stack from about
/// 16 to 24 runs on (exit 134). 31 runs at N = 10 with one thread.
#[test]
fn a_study_with_a_fixed_thread_count_runs_every_job() {
    let dir = std::env::temp_dir().join(format!("isph-study-threads-{}", std::process::id()));
    let c = case_path("cases/couette.toml").display().to_string();
    let d = dir.display().to_string();
    let out = isph(&[
        "study",
        "k-scan",
        &c,
        "--k",
        "1.2:1.8:0.02",
        "--n",
        "10",
        "--out",
        &d,
        "--set",
        "time.t_end=1e-3",
        "--set",
        "solver.threads=1",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let csv = std::fs::read_to_string(dir.join("kscan.csv")).unwrap();
    assert_eq!(csv.lines().count(), 32);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A run that fails is an empty field in kscan.csv and convergence.csv and `n/a` on the
/// console, never `NaN` (the convention of every output a run writes). With
/// `solver.max_iterations = 2` the N = 40 runs of the Poiseuille case fail at step 1 (the
/// fallbacks too) and the N = 10 runs finish.
#[test]
fn failed_study_runs_are_empty_fields_and_n_a() {
    let dir = std::env::temp_dir().join(format!("isph-study-failed-{}", std::process::id()));
    let c = case_path("cases/poiseuille.toml").display().to_string();
    let d = dir.display().to_string();
    let common = [
        "--n",
        "10,40",
        "--out",
        &d,
        "--set",
        "time.t_end=1.25e-3",
        "--set",
        "solver.max_iterations=2",
    ];
    for (study, k, file) in [
        ("k-scan", "1.5,2.0", "kscan.csv"),
        ("convergence", "1.5", "convergence.csv"),
    ] {
        let mut args = vec!["study", study, c.as_str(), "--k", k];
        args.extend(common);
        let out = isph(&args);
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        assert_eq!(out.status.code(), Some(0), "{study}: {stderr}");
        assert!(stderr.contains("N=40 k=1.5 failed"), "{study}: {stderr}");
        let csv = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(!csv.to_lowercase().contains("nan"), "{file}:\n{csv}");
        assert!(!stdout.to_lowercase().contains("nan"), "{study}:\n{stdout}");
        assert!(stdout.contains("n/a"), "{study}:\n{stdout}");
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        for line in csv.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), header.len(), "{line}");
            let failed = f[col("n")] == "40";
            assert_eq!(f[col("velocity_error_rms")].is_empty(), failed, "{line}");
            assert_eq!(f[col("velocity_error_max")].is_empty(), failed, "{line}");
            if study == "k-scan" {
                assert_eq!(f[col("n_steps")].is_empty(), failed, "{line}");
                assert_eq!(f[col("wall_seconds")].is_empty(), failed, "{line}");
            } else {
                // no order at the first N, none beside a failed run
                assert!(f[col("order")].is_empty(), "{line}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
