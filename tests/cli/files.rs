//! What the commands do to files and streams around them: a closed standard output, the lock
//! of an output folder, the validation commands on damaged run folders.

use crate::common::case_path;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("isph-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn isph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// `args` run with standard output a pipe whose reader is gone before the command writes.
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// `isph run ... | head -c 0` and `isph study ... | head`: the reader going away ends the
/// printing, not the command; it finishes its files and exits 0 without a panic.
#[test]
fn a_closed_standard_output_is_a_quiet_exit() {
    let couette = case_path("cases/couette.toml").display().to_string();
    let dir = scratch("pipe");
    let (run, study) = (dir.join("run"), dir.join("study"));
    let (run, study) = (run.display().to_string(), study.display().to_string());
    let t = "time.t_end=1e-2";
    let commands: [Vec<&str>; 2] = [
        vec!["run", &couette, "--set", t, "--out", &run],
        vec![
            "study", "k-scan", &couette, "--k", "1.5,1.6", "--n", "10", "--set", t, "--out", &study,
        ],
    ];
    for args in commands {
        let (code, err) = with_closed_stdout(&args);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(Path::new(&run).join("summary.json").exists());
    assert!(Path::new(&study).join("kscan.csv").exists());
}

/// A folder a live run holds is refused to a second run and to `isph matrices` (exit 2, naming
/// the pid and how to clear a wrongly held lock); the lock goes with the run.
#[test]
fn a_live_run_holds_its_folder_against_run_and_matrices() {
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let dir = scratch("lock");
    let d = dir.display().to_string();
    let mut live = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["run", &case, "--out", &d, "--set", "resolution.n=40"])
        .args(["--set", "time.t_end=1e3"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let lock = dir.join(".isph.lock");
    let start = std::time::Instant::now();
    while !lock.exists() && start.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pid = live.id().to_string();
    let attempts = [
        isph(&["run", &case, "--out", &d]),
        isph(&["matrices", &case, "--out", &d]),
    ];
    live.kill().unwrap();
    live.wait().unwrap();
    for out in attempts {
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("in use by the run with pid {pid}")),
            "{err}"
        );
        assert!(
            err.contains("remove") && err.contains(".isph.lock"),
            "{err}"
        );
    }
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".mtx")));
}

/// Ghia's points of Re = 100 (`y` of u on x = 0.5, `x` of v on y = 0.5), enough for a
/// synthetic run folder.
const GHIA_Y: [f64; 17] = [
    1.0, 0.9766, 0.9688, 0.9609, 0.9531, 0.8516, 0.7344, 0.6172, 0.5, 0.4531, 0.2813, 0.1719,
    0.1016, 0.0703, 0.0625, 0.0547, 0.0,
];

/// A cavity run folder whose last frame has `u` (on x = 0.5) given per point.
fn cavity_folder(name: &str, u: impl Fn(usize) -> String) -> PathBuf {
    let dir = scratch(name);
    let header = "step,t,point,x,y,u,v,p\n";
    let mut pu = header.to_string();
    let mut pv = header.to_string();
    for (k, y) in GHIA_Y.iter().enumerate() {
        pu.push_str(&format!("10,1.0,{k},0.5,{y},{},0.0,0.0\n", u(k)));
        pv.push_str(&format!("10,1.0,{k},{},0.5,0.0,0.1,0.0\n", 1.0 - y));
    }
    std::fs::write(dir.join("probe_u_vertical_centreline.csv"), pu).unwrap();
    std::fs::write(dir.join("probe_v_horizontal_centreline.csv"), pv).unwrap();
    dir
}

fn assert_fails(out: &Output, code: i32, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// `validate-cavity` on probes with NaN (or an empty field) fails with exit 1 naming the point
/// (it printed a deviation of 0.0000 and exit 0); a probe file cut mid-row is refused (exit 2).
#[test]
fn validate_cavity_fails_on_a_missing_value_and_refuses_a_cut_file() {
    let plots = scratch("cavity-plots").display().to_string();
    let good = cavity_folder("cavity-good", |_| "0.1".into());
    let out = isph(&[
        "validate-cavity",
        &good.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_eq!(out.status.code(), Some(0));
    for (tag, value) in [("nan", "NaN"), ("empty", "")] {
        let dir = cavity_folder(&format!("cavity-{tag}"), |k| {
            if k >= 3 { value } else { "0.1" }.into()
        });
        let out = isph(&[
            "validate-cavity",
            &dir.display().to_string(),
            "--out",
            &plots,
        ]);
        assert_fails(
            &out,
            1,
            &["probe_u_vertical_centreline.csv", "point 3 (y = 0.9609)"],
        );
    }
    let cut = cavity_folder("cavity-cut", |_| "0.1".into());
    let file = cut.join("probe_u_vertical_centreline.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, &text[..text.len() - 9]).unwrap();
    let out = isph(&[
        "validate-cavity",
        &cut.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_fails(&out, 2, &["probe_u_vertical_centreline.csv", "truncated"]);
}

/// A dam-break run folder: `summary.json` (dx, Fr = 1) and `steps.csv` with the front at
/// `1 + t`, row `bad` (if any) given `x_max` as written.
fn dam_break_folder(name: &str, bad: Option<(usize, &str)>) -> PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("summary.json"), r#"{"dx": 0.05, "froude": 1.0}"#).unwrap();
    use isph::io::history::{StepRow, TableRow};
    let mut csv = StepRow::header() + "\n";
    for s in 0..=25 {
        let t = 0.1 * s as f64;
        let x = match bad {
            Some((b, text)) if b == s => text.to_string(),
            _ => format!("{}", 1.0 + t),
        };
        csv.push_str(&format!("{s},{t},0.1,10,1.0,0.0,{x},1.0,0.0,1.0,1.0,800\n"));
    }
    std::fs::write(dir.join("steps.csv"), csv).unwrap();
    dir
}

/// `validate-dam-break` with NaN in the front fails (exit 1, naming the step; it printed NaN%
/// and exit 0), and a `steps.csv` cut mid-row is refused (exit 2; it was read silently).
#[test]
fn validate_dam_break_fails_on_nan_and_refuses_a_cut_file() {
    let plots = scratch("dam-plots").display().to_string();
    let good = dam_break_folder("dam-good", None);
    let out = isph(&[
        "validate-dam-break",
        &good.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    let nan = dam_break_folder("dam-nan", Some((9, "NaN")));
    let out = isph(&[
        "validate-dam-break",
        &nan.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_fails(&out, 1, &["steps.csv", "step 9", "x_max"]);
    // a run that stopped before the first measurement has nothing to compare (it printed the
    // header alone, exit 0)
    let early = dam_break_folder("dam-early", None);
    let steps = early.join("steps.csv");
    let text = std::fs::read_to_string(&steps).unwrap();
    let first: String = text.lines().take(4).map(|l| format!("{l}\n")).collect();
    std::fs::write(&steps, first).unwrap();
    let out = isph(&[
        "validate-dam-break",
        &early.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_fails(&out, 1, &["before the first measurement"]);
    let cut = dam_break_folder("dam-cut", None);
    let file = cut.join("steps.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, &text[..text.len() - 12]).unwrap();
    let out = isph(&[
        "validate-dam-break",
        &cut.display().to_string(),
        "--out",
        &plots,
    ]);
    assert_fails(&out, 2, &["steps.csv", "truncated"]);
}

/// A folder in the way of `summary.json`: the run fails naming the file and leaves no
/// temporary file behind (its `.tmp` stayed).
#[test]
fn a_folder_in_the_way_of_an_output_leaves_no_temporary() {
    let couette = case_path("cases/couette.toml").display().to_string();
    let dir = scratch("in-the-way");
    let d = dir.display().to_string();
    std::fs::create_dir_all(dir.join("summary.json")).unwrap();
    let out = isph(&["run", &couette, "--out", &d, "--set", "time.t_end=1e-2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("summary.json") && !err.contains("panicked"),
        "{err}"
    );
    let tmp: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|f| f.ends_with(".tmp"))
        .collect();
    assert!(tmp.is_empty(), "{tmp:?}");
}

/// One convention for a missing value: `n/a` on the console (it printed `NaN`), `null` in
/// summary.json, an empty field in CSV files (the cavity has no exact solution).
#[test]
fn a_missing_value_is_n_a_on_the_console_and_null_in_json() {
    let cavity = case_path("cases/cavity.toml").display().to_string();
    let dir = scratch("missing");
    let d = dir.display().to_string();
    let sets = ["--set", "resolution.n=10", "--set", "time.t_end=0.1"];
    let out = isph(&[&["run", &cavity, "--out", &d][..], &sets[..]].concat());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("velocity_error_rms=n/a (relative n/a) pressure_error_rms=n/a"),
        "{text}"
    );
    assert!(!text.contains("NaN"), "{text}");
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"velocity_error_rms\": null") && !summary.contains("NaN"));
}
