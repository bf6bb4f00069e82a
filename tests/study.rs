//! The error study (METHOD.md §10): where the error minimum in k lies, and the study's CLI.

use isph::study::jobs::{minima, parse_k, prepare, run_all, Job, Metric};
use std::path::{Path, PathBuf};
use std::process::Command;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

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

/// On 1.3 <= k <= 1.8 (step 0.02) at N = 40 the error is smallest at k = 1.54: the bracket
/// [1.52, 1.56] holds the root k = 1.547 of the lattice moment `-sum_j V F_ij x_ij^2 = 1`, where
/// the k-only discretisation error changes sign (moving particles shift it slightly lower).
#[test]
fn kscan_minimum_near_one_and_a_half_at_n40() {
    let ks = parse_k("1.3:1.8:0.02").unwrap();
    let prepared = prepare(&case("poiseuille.toml"), &[], &jobs(40, &ks, "lagrangian")).unwrap();
    let points = run_all(prepared, Metric::Velocity, || {}).unwrap();
    let e: Vec<f64> = points.iter().map(|p| p.rms_error).collect();
    let (g, local) = minima(&e);
    let k_min = points[g].job.k;
    eprintln!(
        "N=40 minimum at k = {k_min} (rms {:.3e}); local minima {:?}",
        e[g],
        local.iter().map(|&i| points[i].job.k).collect::<Vec<_>>()
    );
    assert!((1.52..=1.56).contains(&k_min), "minimum at k = {k_min}");
    assert!(e[g] < 1e-3);
    // and the error is not monotone: it is at least 5 times larger at both ends
    assert!(e[0] > 5.0 * e[g] && e[e.len() - 1] > 5.0 * e[g]);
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
    let c = case("poiseuille.toml").display().to_string();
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
    assert!(csv.starts_with("scheme,n,dx,k,h,rms_error,max_error,n_steps,wall_seconds"));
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
    let c = case("poiseuille.toml").display().to_string();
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
    ] {
        let mut all = vec!["study", "k-scan", c.as_str()];
        all.extend(args.iter());
        let out = isph(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
