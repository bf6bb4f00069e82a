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
