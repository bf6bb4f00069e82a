//! The `isph` binary: bad input is rejected with exit code 2 and a message naming the file or
//! flag and the key; a failing run names the step and quantity and leaves readable files.

use crate::common::case_path;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub(crate) fn isph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// `isph run CASE --out OUT --set S ... EXTRA...`.
pub(crate) fn isph_run(case: &str, out: &Path, sets: &[&str], extra: &[&str]) -> Output {
    let out = out.display().to_string();
    let mut args = vec!["run", case, "--out", out.as_str()];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(extra);
    isph(&args)
}

/// The `summary.json` a run wrote in `dir`.
fn summary_of(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

pub(crate) fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("isph-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes the Poiseuille case with `edit` applied to its text.
fn edited_case(name: &str, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(case_path("cases/poiseuille.toml")).unwrap();
    let p = scratch(name).join("case.toml");
    std::fs::write(&p, edit(text)).unwrap();
    p.display().to_string()
}

pub(crate) fn assert_rejected(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_case_files_are_rejected_with_exit_code_2() {
    // (name, text to replace, replacement, what the message must contain)
    let cases = [
        (
            "missing",
            "eta = 1.0e-3",
            "",
            vec!["physics.eta", "missing"],
        ),
        (
            "unknown",
            "[kernel]",
            "[kernel]\nkk = 2",
            vec!["kernel.kk", "unknown key"],
        ),
        (
            "type",
            "n = 40",
            "n = \"forty\"",
            vec!["resolution.n", "expected an integer"],
        ),
        (
            "eta",
            "eta = 1.0e-3",
            "eta = -1.0",
            vec!["physics.eta", "positive"],
        ),
        ("k", "k = 1.5470663", "k = 0", vec!["kernel.k", "positive"]),
        (
            "dt",
            "dt = 1.25e-4",
            "dt = 0.0",
            vec!["time.dt", "positive"],
        ),
        (
            "odd",
            "n = 40",
            "n = 41",
            vec!["resolution.n", "box length 0.5", "20.5 spacings"],
        ),
        (
            "scheme",
            "\"pmiii\"",
            "\"pm3\"",
            vec!["time.scheme", "pmiii, pmii"],
        ),
        ("toml", "[kernel]", "[kernel", vec!["not valid TOML"]),
    ];
    for (name, from, to, needles) in cases {
        let path = edited_case(name, |t| t.replacen(from, to, 1));
        let out = isph(&[
            "run",
            &path,
            "--out",
            &scratch(&format!("{name}-out")).display().to_string(),
        ]);
        let mut all = needles.clone();
        all.push(&path);
        assert_rejected(&out, &all);
    }
}

#[test]
fn bad_set_flags_are_rejected_with_exit_code_2() {
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let out_dir = scratch("set").display().to_string();
    for (set, needles) in [
        ("resolution.n", vec!["--set resolution.n", "KEY=VALUE"]),
        (
            "resolution.n=abc",
            vec!["--set", "resolution.n", "expected an integer"],
        ),
        ("kernel.q=2", vec!["--set", "kernel.q", "unknown key"]),
        ("n=2", vec!["--set n=2", "dotted key"]),
        ("physics.eta=0", vec!["--set", "physics.eta", "positive"]),
    ] {
        let out = isph(&["run", &case, "--out", &out_dir, "--set", set]);
        assert_rejected(&out, &needles);
    }
    let out = isph(&["run", "no/such/case.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = isph(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
    // an output folder that cannot be created (a file is in the way)
    let blocker = scratch("blocker").join("file");
    std::fs::write(&blocker, "x").unwrap();
    let b = blocker.display().to_string();
    assert_rejected(
        &isph(&["run", &case, "--out", &b]),
        &["--out", "cannot create the output folder"],
    );
}

#[test]
fn a_run_writes_summary_profile_and_paraview_series() {
    let dir = scratch("ok");
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let sets = ["resolution.n=10", "time.t_end=5e-4", "output.interval=2"];
    let out = isph_run(&case, &dir, &sets, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = summary_of(&dir);
    // the settings only under `settings`, in the case file's spelling
    assert_eq!(v["settings"]["case"]["name"], "poiseuille");
    assert_eq!(v["settings"]["time"]["scheme"], "pmiii");
    assert_eq!(v["settings"]["particles"]["motion"], "lagrangian");
    for echo in [
        "case",
        "scheme",
        "motion",
        "preconditioner",
        "n",
        "k",
        "gravity",
    ] {
        assert!(v.get(echo).is_none(), "summary echoes the setting {echo}");
    }
    let number = |path: &[&str]| {
        let x = path.iter().fold(&v, |x, k| &x[*k]);
        x.as_f64().filter(|f| f.is_finite())
    };
    for key in [
        &["n_particles"][..],
        &["n_steps"],
        &["re"],
        &["h"],
        &["dx"],
        &["dt_case"],
        &["t"],
        &["velocity_error_rms"],
        &["velocity_error_rms_relative"],
        &["velocity_error_max"],
        &["pressure_error_rms"],
        &["pressure_error_max"],
        &["u_error_rms"],
        &["u_error_max"],
        &["max_abs_v"],
        &["max_divergence"],
        &["max_linear_residual"],
        &["pressure_matrix_asymmetry"],
        &["pressure_incompatibility"],
        &["pressure_range"],
        &["mean_viscous_iterations"],
        &["mean_pressure_iterations"],
        &["mean_position_iterations"],
        &["wall_seconds"],
        &["particle_steps_per_second"],
        &["timings", "pressure_solve"],
    ] {
        assert!(
            number(key).is_some(),
            "summary key {key:?} is not a finite number"
        );
    }
    // the exact pressure of Poiseuille is uniform: no relative pressure error to report
    assert!(v["pressure_error_rms_relative"].is_null());
    assert_eq!(v["n_particles"], 50);
    assert_eq!(v["n_steps"], 4);
    let profile = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    assert!(profile.starts_with("x,y,u,u_exact\n") && profile.lines().count() == 51);
    let pvd = std::fs::read_to_string(dir.join("poiseuille.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3);
    assert!(String::from_utf8_lossy(&out.stdout).contains("velocity_error_rms="));
}

#[test]
fn solver_failure_names_step_and_quantity_and_keeps_earlier_files() {
    let dir = scratch("fail");
    let case = case_path("cases/poiseuille.toml").display().to_string();
    // an earlier, successful run in the same folder: its outputs must not survive the failure
    let first = isph_run(&case, &dir, &["resolution.n=10", "time.t_end=2.5e-4"], &[]);
    assert!(first.status.success());
    std::fs::write(dir.join(".summary.json.1.0.tmp"), "debris of a killed run").unwrap();
    // a tolerance no solve reaches in 3 iterations: the fallbacks (GMRES, rebuilt and other
    // preconditioners) fail too
    let sets = [
        "resolution.n=20",
        "solver.max_iterations=3",
        "solver.tolerance=1e-300",
    ];
    let out = isph_run(&case, &dir, &sets, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("step 1") && err.contains("did not converge"),
        "{err}"
    );
    // the initial frame and the series listing it are complete; no half-written file remains
    let pvd = std::fs::read_to_string(dir.join("poiseuille.pvd")).unwrap();
    assert!(pvd.trim_end().ends_with("</VTKFile>") && pvd.contains("poiseuille_000000.vtu"));
    let vtu = std::fs::read_to_string(dir.join("poiseuille_000000.vtu")).unwrap();
    assert!(vtu.trim_end().ends_with("</VTKFile>"));
    let tmp = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .to_string_lossy()
                .ends_with(".tmp")
        })
        .count();
    assert_eq!(tmp, 0);
    for stale in [
        "summary.json",
        "profile.csv",
        "poiseuille_000002.vtu",
        ".isph.lock",
    ] {
        assert!(
            !dir.join(stale).exists(),
            "{stale} is left from the earlier run"
        );
    }
}

/// Every shipped case file runs a few steps (at most 12 particles per unit length).
#[test]
fn every_shipped_case_runs() {
    let dir = case_path("cases");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let cfg = isph::case::settings::CaseSettings::load(&path, &[]).unwrap();
            let end = format!("time.t_end={}", 3.0 * cfg.dt);
            let out_dir = scratch(&format!("shipped-{n}"));
            let file = path.display().to_string();
            // at most 12 per unit length (the DFG channel, 4.1 long, takes only its own 10)
            let res = format!("resolution.n={}", cfg.n.min(12));
            let out = isph_run(&file, &out_dir, &[&res, &end], &[]);
            assert!(
                out.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 2);
}

/// `output.units = "physical"` writes the same fields scaled by H, U (and U for u_exact).
#[test]
fn physical_units_scale_the_profile() {
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let read = |units: &str| {
        let dir = scratch(&format!("units-{units}"));
        let unit = format!("output.units={units}");
        let sets = ["resolution.n=10", "time.t_end=5e-4", unit.as_str()];
        assert!(isph_run(&case, &dir, &sets, &[]).status.success());
        let text = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        rows
    };
    let (dimless, physical) = (read("dimensionless"), read("physical"));
    assert_eq!(dimless.len(), physical.len());
    for (a, b) in dimless.iter().zip(&physical) {
        assert!((b[0] - a[0] * 1e-3).abs() < 1e-15 && (b[1] - a[1] * 1e-3).abs() < 1e-15);
        assert!((b[2] - a[2] * 1.25e-5).abs() < 1e-17 && (b[3] - a[3] * 1.25e-5).abs() < 1e-17);
    }
}

/// The benchmark and matrix-export commands refuse bad flags with exit code 2, naming the flag.
#[test]
fn bench_and_matrices_flags_are_checked() {
    let dir = scratch("bench-flags");
    let out = dir.display().to_string();
    let poiseuille = case_path("cases/poiseuille.toml").display().to_string();
    let bad: [(Vec<&str>, &[&str]); 6] = [
        (
            vec!["bench", "--out", &out, "--preconditioners", "jacobi"],
            &["--preconditioners", "jacobi"],
        ),
        // named as the flag given, not as the `--set resolution.n` of each benchmark run
        (
            vec!["bench", "--out", &out, "--n", "0"],
            &["argument `--n 0`: N = 0: must be at least 2"],
        ),
        (
            vec!["bench", "--out", &out, "--n", "448,142"],
            &["--n", "increasing"],
        ),
        (vec!["bench", "--out", &out, "--steps", "0"], &["--steps"]),
        (vec!["bench", "--out", &out, "--repeat", "0"], &["--repeat"]),
        (
            vec!["matrices", &poiseuille, "--out", &out, "--tolerance", "2"],
            &["--tolerance"],
        ),
    ];
    for (args, needles) in bad {
        let out = isph(&args);
        assert_rejected(&out, needles);
        assert!(!String::from_utf8_lossy(&out.stderr).contains("--set"));
    }
    // a key given to every run is checked once, before any run, naming it
    let set = "solver.amg_transfers=\"kept\"";
    let out = isph(&["bench", "--out", &out, "--set", set]);
    assert_rejected(&out, &["solver.amg_transfers", "unknown value"]);
}

/// `isph bench --set KEY=VALUE` gives the key to every run: each run's summary.json records it.
#[test]
fn bench_sets_a_key_in_every_run() {
    let dir = scratch("bench-set");
    let out = dir.display().to_string();
    let args = [
        "bench",
        "--out",
        &out,
        "--n",
        "20,30",
        "--preconditioners",
        "amg",
        "--steps",
        "2",
        "--set",
        "solver.amg_transfers=\"formed\"",
    ];
    let o = isph(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for n in [20, 30] {
        let summary = dir.join(format!("n{n}-amg-t0-r1")).join("summary.json");
        let text = std::fs::read_to_string(&summary).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            json["settings"]["solver"]["amg_transfers"], "formed",
            "N = {n}"
        );
        assert_eq!(json["settings"]["resolution"]["n"], n, "N = {n}");
    }
}

/// `isph matrices` writes Matrix Market files that read back, and both solves reach the
/// tolerance on the manufactured right side.
#[test]
fn matrices_are_exported_and_solved() {
    let dir = scratch("matrices");
    let out = dir.display().to_string();
    let poiseuille = case_path("cases/poiseuille.toml").display().to_string();
    let o = isph(&[
        "matrices",
        &poiseuille,
        "--out",
        &out,
        "--set",
        "resolution.n=20",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("pressure.mtx")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    let size: Vec<usize> = lines
        .next()
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!((size[0], size[1], lines.count()), (200, 200, size[2]));
    let solves: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("solves.json")).unwrap()).unwrap();
    for trial in solves["pressure"].as_array().unwrap() {
        assert!(trial["residual"].as_f64().unwrap() <= 1e-10, "{trial}");
    }
}

/// The numbers of the `Points` array of an ASCII `.vtu` file.
fn vtu_points(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("<Points>").expect("points");
    let block = &text[start..];
    let body = &block[block.find('>').unwrap() + 1..block.find("</Points>").unwrap()];
    let data = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    data.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

/// ParaView frames keep the particles' initial order while the memory order is re-sorted at
/// every step: the last frame of a re-sorted run lists the same particles, in the same order, at
/// the same places as a run never re-sorted (to the linear solves' tolerance, 1e-10: ILU(0)
/// depends on the order, and the frames print 12 digits).
#[test]
fn paraview_frames_keep_the_particle_order_across_re_sorts() {
    let case = case_path("cases/taylor_green.toml").display().to_string();
    let frames = |sort: &str| {
        let dir = scratch(&format!("order-{sort}"));
        let sets = [
            "resolution.n=16",
            "time.t_end=0.1",
            "output.interval=1",
            "output.vtk_format=\"ascii\"",
        ];
        let extra = format!("particles.sort_interval={sort}");
        let sets: Vec<&str> = sets.iter().copied().chain([extra.as_str()]).collect();
        let out = isph_run(&case, &dir, &sets, &[]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut last: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "vtu"))
            .collect();
        last.sort();
        vtu_points(last.last().unwrap())
    };
    let (never, every) = (frames("0"), frames("1"));
    assert_eq!(never.len(), every.len());
    let worst = never
        .iter()
        .zip(&every)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "positions differ by {worst}");
}

/// A free-surface run writes what a user reads: the step size of every step (`steps.csv`), the
/// surface as an ordered polyline per frame (`surface.csv`: the top row of the tank, left to
/// right) and the `free_surface` flag in the ParaView frames.
#[test]
fn a_free_surface_run_writes_steps_surface_and_flags() {
    let dir = scratch("free-surface");
    let case = case_path("cases/hydrostatic.toml").display().to_string();
    let out = isph_run(&case, &dir, &["resolution.n=10", "time.t_end=0.3"], &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let steps = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    let rows: Vec<Vec<f64>> = steps
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // dt = min(0.05, 0.25 sqrt(h / g)) with h = 0.1547: 0.05 each step, six steps to t = 0.3
    assert_eq!(rows.len(), 6);
    assert!(rows
        .iter()
        .all(|r| (r[2] - 0.05).abs() < 1e-12 && r[3] == 20.0));
    let surface = std::fs::read_to_string(dir.join("surface.csv")).unwrap();
    let last: Vec<Vec<f64>> = surface
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .filter(|r| r[0] == 6.0)
        .collect();
    assert_eq!(last.len(), 20, "the top row, one polyline");
    assert!(last
        .iter()
        .all(|r| r[2] == 0.0 && (r[5] - 0.95).abs() < 1e-6));
    assert!(
        last.windows(2).all(|w| w[1][4] > w[0][4]),
        "ordered left to right"
    );
    let frame = std::fs::read_to_string(dir.join("hydrostatic_000006.vtu")).unwrap();
    assert!(frame.contains("Name=\"free_surface\""));
}

/// Fluid under gravity with nothing below it is allowed (it falls) but said: a warning on
/// stderr and in `summary.json`.
#[test]
fn fluid_above_nothing_is_run_with_a_warning() {
    let dir = scratch("above-nothing");
    let case = case_path("tests/cases/fluid_above_nothing.toml")
        .display()
        .to_string();
    let out = isph_run(&case, &dir, &[], &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("fluid above nothing"));
    let json = summary_of(&dir);
    let warnings = json["warnings"].as_array().unwrap();
    assert!(warnings
        .iter()
        .any(|w| w.as_str().unwrap().contains("fluid above nothing")));
}

/// `free_surface.positive_pressure`: near the surface a negative pressure becomes `p = 0` and
/// the system is solved again; the dam break at N = 20 needs it from about t = 1.2 on, and
/// with the option off nothing is changed.
#[test]
fn positive_pressure_fixes_are_counted_only_when_asked() {
    let case = case_path("cases/dam_break.toml").display().to_string();
    let count = |on: bool| {
        let dir = scratch(&format!("positivity-{on}"));
        let set = format!("free_surface.positive_pressure={on}");
        let sets = ["resolution.n=20", "time.t_end=1.4", set.as_str()];
        let out = isph_run(&case, &dir, &sets, &[]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        summary_of(&dir)["positivity_fixes"].as_u64().unwrap()
    };
    assert!(count(true) > 0);
    assert_eq!(count(false), 0);
}

/// One name per quantity (docs/outputs.md): the last rows of errors.csv, steps.csv and walls.csv
/// hold the values summary.json gives under the same names (`velocity_error_rms`, `t`,
/// `max_divergence`, a wall's `force_x` as `force[0]`).
#[test]
fn the_tables_and_the_summary_name_a_quantity_alike() {
    let dir = scratch("names");
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let out = isph_run(&case, &dir, &["resolution.n=10", "time.t_end=5e-4"], &[]);
    assert!(out.status.success());
    let v = summary_of(&dir);
    let last_row = |file: &str| {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        let header: Vec<String> = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect();
        let row: Vec<String> = text
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect();
        header.into_iter().zip(row).collect::<Vec<_>>()
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-8 * b.abs().max(1e-300);
    for file in ["errors.csv", "steps.csv"] {
        for (name, value) in last_row(file) {
            let Some(s) = v.get(&name).filter(|_| name != "step") else {
                continue;
            };
            let (a, b) = (value.parse::<f64>().ok(), s.as_f64());
            match (a, b) {
                (Some(a), Some(b)) => assert!(close(a, b), "{file} {name} = {a}, summary {b}"),
                (None, None) => {}
                _ => panic!("{file} {name} = {value:?}, summary {s}"),
            }
        }
    }
    let errors = last_row("errors.csv");
    assert!(
        errors
            .iter()
            .all(|(name, _)| ["step", "t"].contains(&name.as_str()) || v.get(name).is_some()),
        "an errors.csv column not in summary.json: {errors:?}"
    );
    let walls = last_row("walls.csv");
    let force_x: f64 = walls
        .iter()
        .find(|c| c.0 == "force_x")
        .unwrap()
        .1
        .parse()
        .unwrap();
    let load = v["wall_loads"].as_array().unwrap().last().unwrap();
    assert!(
        close(force_x, load["force"][0].as_f64().unwrap()),
        "{walls:?} {load}"
    );
    assert_eq!(walls[2].1.trim_matches('"'), load["wall"]);
}
