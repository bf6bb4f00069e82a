//! Restarts: a run interrupted and continued from its checkpoint in the same folder writes
//! every output the uninterrupted run writes, byte for byte (only `summary.json` holds
//! timings and work counts that differ, and `checkpoint.json` the count of preconditioner
//! builds); checkpoints of another case or a tampered state are refused.

use crate::cli::{assert_rejected, isph, isph_run, scratch};
use crate::common::case_path;
use std::path::{Path, PathBuf};

/// The case file `case` run with `sets` to `t_end` into `dir`, from `restart` if given; the run
/// must succeed.
fn run_to(case: &str, dir: &Path, sets: &[&str], t_end: &str, restart: Option<&Path>) {
    let t = format!("time.t_end={t_end}");
    let all: Vec<&str> = sets.iter().copied().chain([t.as_str()]).collect();
    let r = restart.map(|p| p.display().to_string());
    let extra: Vec<&str> = r.iter().flat_map(|r| ["--restart", r.as_str()]).collect();
    let out = isph_run(case, dir, &all, &extra);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `case` run to `t_full` in one folder, and in another to `t_half` then restarted there from
/// its checkpoint to `t_full`, as a user continues a run (`tag` names the scratch folders):
/// the two folders and the half-way checkpoint ([`state_without_builds`]).
fn restarted(
    case: &str,
    tag: &str,
    sets: &[&str],
    t_half: &str,
    t_full: &str,
) -> (PathBuf, PathBuf, serde_json::Value) {
    let case = case_path(case).display().to_string();
    let (full, resumed) = (
        scratch(&format!("restart-{tag}-full")),
        scratch(&format!("restart-{tag}-resumed")),
    );
    run_to(&case, &full, sets, t_full, None);
    run_to(&case, &resumed, sets, t_half, None);
    let checkpoint = state_without_builds(&resumed);
    // the checkpoint is read before the run writes its next one
    let from = resumed.join("checkpoint.json");
    run_to(&case, &resumed, sets, t_full, Some(&from));
    (full, resumed, checkpoint)
}

/// The checkpoint of the run in `dir` as JSON, with `totals.preconditioner_builds` blanked: a
/// run restarted with fixed particles factors its matrices once more, the only count a restart
/// changes.
fn state_without_builds(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["totals"]["preconditioner_builds"] = serde_json::Value::Null;
    v
}

/// The keys of `summary.json` that legitimately differ after a restart: wall-clock timings and
/// peak memory (of this process), where the run started, and work counts of the restarted part
/// (neighbour searches, preconditioner builds: a restart searches and factors afresh).
const SUMMARY_VARIES: [&str; 9] = [
    "wall_seconds",
    "step_seconds",
    "particle_steps_per_second",
    "timings",
    "peak_memory_mb",
    "restarted_from_step",
    "neighbour_searches",
    "neighbour_reuses",
    "preconditioner_builds",
];

/// `summary.json` of `dir` without [`SUMMARY_VARIES`].
fn summary_without_timings(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in SUMMARY_VARIES {
        v[key] = serde_json::Value::Null;
    }
    v
}

/// The files of `dir`, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut f: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    f.sort();
    f
}

/// The resumed run wrote what the uninterrupted one did: the same files, each byte for byte
/// (`summary.json` but for [`SUMMARY_VARIES`], `checkpoint.json` but for its count of builds).
fn assert_same_outputs(full: &Path, resumed: &Path) {
    assert_eq!(files(full), files(resumed), "the folders hold other files");
    for file in files(full) {
        match file.as_str() {
            "summary.json" => assert!(
                summary_without_timings(full) == summary_without_timings(resumed),
                "summary.json differs beyond timings and work counts"
            ),
            "checkpoint.json" => assert!(
                state_without_builds(full) == state_without_builds(resumed),
                "checkpoints differ"
            ),
            _ => assert!(
                std::fs::read(full.join(&file)).unwrap()
                    == std::fs::read(resumed.join(&file)).unwrap(),
                "{file} differs"
            ),
        }
    }
}

/// A run stopped at step 2 and restarted from its checkpoint ends exactly where an uninterrupted
/// run ends (PMIII and PMII, moving particles).
#[test]
fn restart_from_a_checkpoint_is_bit_for_bit() {
    for scheme in ["pmiii", "pmii"] {
        let s = format!("time.scheme={scheme}");
        let sets = ["resolution.n=10", s.as_str(), "output.interval=2"];
        let (full, resumed, _) =
            restarted("cases/poiseuille.toml", scheme, &sets, "2.5e-4", "5e-4");
        // the whole solver state, bit for bit (serde_json writes floats that round-trip)
        let state = |d: &Path| std::fs::read(d.join("checkpoint.json")).unwrap();
        assert!(
            state(&full) == state(&resumed),
            "{scheme}: checkpoints differ"
        );
        assert_same_outputs(&full, &resumed);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(resumed.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(
            (
                summary["n_steps"].as_u64(),
                summary["restarted_from_step"].as_u64()
            ),
            (Some(4), Some(2))
        );
    }
}

/// Eulerian particles carry `N^{n-1}` of the Adams–Bashforth advection in the checkpoint: a run
/// restarted at step 2 ends bit for bit where an uninterrupted one does (without it the first
/// resumed step would be forward Euler).
#[test]
fn an_eulerian_restart_keeps_the_advection_history() {
    // dx = 1/16, cfl 2: dt = 1/8 exactly, 4 steps to t = 0.5
    let case = "cases/taylor_green_eulerian.toml";
    let sets = ["resolution.n=16", "time.cfl=2", "output.interval=2"];
    let (full, resumed, checkpoint) = restarted(case, "eulerian", &sets, "0.25", "0.5");
    assert_eq!(checkpoint["advection"].as_array().map(Vec::len), Some(256));
    assert_eq!(checkpoint["last_dt"].as_f64(), Some(0.125));
    assert_same_outputs(&full, &resumed);
}

/// Heun's advection (`time.advection = "heun"`, docs/eulerian.md (E.5)) needs no history: its
/// corrector starts again from `x^n`, `u^n` and `q^{n+1/2}`, which the checkpoint holds, and
/// the restarted run ends bit for bit where the uninterrupted one does.
#[test]
fn a_restart_with_heuns_advection_is_bit_for_bit() {
    let case = "cases/taylor_green_eulerian.toml";
    let sets = [
        "resolution.n=16",
        "time.cfl=2",
        "time.advection=heun",
        "output.interval=2",
    ];
    let (full, resumed, _) = restarted(case, "heun", &sets, "0.25", "0.5");
    assert_same_outputs(&full, &resumed);
}

/// ALE particles carry `v^{n-1}` of the Adams–Bashforth positions in the checkpoint, and the
/// configuration the next step reuses is built again from the positions: a restarted run ends
/// bit for bit where an uninterrupted one does.
#[test]
fn an_ale_restart_keeps_the_transport_history() {
    // dx = 1/16, cfl 0.5: dt = 1/32 exactly, 8 steps to t = 0.25
    let sets = [
        "resolution.n=16",
        "particles.motion=ale",
        "time.cfl=0.5",
        "time.divergence_relaxation=0.1",
        "output.interval=4",
    ];
    let case = "cases/taylor_green.toml";
    let (full, resumed, checkpoint) = restarted(case, "ale", &sets, "0.125", "0.25");
    assert_eq!(checkpoint["transport"].as_array().map(Vec::len), Some(256));
    assert_same_outputs(&full, &resumed);
}

/// ALE particles with transported volumes (docs/eulerian.md (A.7)) carry `V^n` and the rate
/// `div du^{n-1}` of their Adams–Bashforth volumes in the checkpoint (re-sorted with the
/// particles every 3 steps): the restarted run ends bit for bit where the uninterrupted one
/// does, its frames' volumes included.
#[test]
fn an_ale_restart_keeps_the_transported_volumes() {
    let sets = [
        "resolution.n=16",
        "particles.motion=ale",
        "particles.shifting=fickian",
        "particles.volumes=transported",
        "particles.sort_interval=3",
        "time.pressure_stabilization=0.2",
        "time.cfl=0.5",
        "output.interval=4",
    ];
    let case = "cases/taylor_green.toml";
    let (full, resumed, checkpoint) = restarted(case, "volumes", &sets, "0.125", "0.25");
    assert_eq!(checkpoint["volumes"].as_array().map(Vec::len), Some(256));
    assert_eq!(
        checkpoint["volume_rate"].as_array().map(Vec::len),
        Some(256)
    );
    assert_same_outputs(&full, &resumed);
}

/// Moving particles through open boundaries (the open channel at N = 10 with ALE particles,
/// re-sorted every 3 steps, marker tangents for walls.csv, its probes and frames): particles are
/// created and removed at every step, the checkpoint holds their number, ids, the inflow
/// columns' depths and the next id, and the restarted run writes every output the
/// uninterrupted one does, byte for byte.
#[test]
fn a_restart_with_particles_entering_and_leaving_is_bit_for_bit() {
    let sets = [
        "resolution.n=10",
        "particles.motion=ale",
        "particles.shifting=fickian",
        "particles.sort_interval=3",
        "boundary.images=tangents",
        "time.scheme=pmiii",
        "output.interval=3",
    ];
    let case = "cases/poiseuille_open.toml";
    let (full, resumed, checkpoint) = restarted(case, "open", &sets, "0.2", "0.4");
    assert_eq!(
        checkpoint["inflow_depth"].as_array().map(Vec::len),
        Some(10)
    );
    assert!(
        checkpoint["next_id"].as_u64() > Some(200),
        "{}",
        checkpoint["next_id"]
    );
    let summary = summary_of(&full);
    assert!(
        summary["particles_created"].as_u64() >= Some(30),
        "{summary}"
    );
    assert!(
        summary["particles_removed"].as_u64() >= Some(30),
        "{summary}"
    );
    assert_same_outputs(&full, &resumed);
}

/// The recomputed pressure of (A.6) (cases/taylor_green_ale.toml) starts each step from the
/// checkpoint's `p^{n-1/2}` alone (its `chi` solve is warm-started from it): every output of a
/// restarted run equals the uninterrupted run's.
#[test]
fn a_restart_with_the_recomputed_pressure_is_bit_for_bit() {
    let sets = ["resolution.n=16", "time.cfl=0.5", "output.interval=4"];
    let case = "cases/taylor_green_ale.toml";
    let (full, resumed, _) = restarted(case, "recomputed", &sets, "0.125", "0.25");
    assert_same_outputs(&full, &resumed);
}

/// The cavity (walls with markers, probes) at N = 12: 48 steps, stopped at step 24 and
/// continued in place. Every output file equals the uninterrupted run's (walls.csv and the
/// probes held only the rows from the restart on), with re-sorts every 3 steps and AMG
/// hierarchies kept across steps (a restart cannot rebuild a kept hierarchy: each frame drops
/// them, in both runs) inside the interval.
#[test]
fn a_restart_in_place_keeps_every_history_of_walls_probes_and_frames() {
    let sets = [
        "resolution.n=12",
        "output.interval=8",
        "particles.sort_interval=3",
        "solver.preconditioner=amg",
        "solver.reuse_hierarchy=true",
    ];
    let (full, resumed, _) = restarted("cases/cavity.toml", "cavity", &sets, "0.5", "1.0");
    let summary = summary_of(&full);
    assert_eq!(summary["n_steps"].as_u64(), Some(48));
    // hierarchies were kept: fewer builds than 3 systems x 48 steps
    assert!(
        summary["preconditioner_builds"].as_u64() < Some(144),
        "{summary}"
    );
    assert!(summary["resorts"].as_u64() >= Some(10), "{summary}");
    assert_same_outputs(&full, &resumed);
    let walls = std::fs::read_to_string(resumed.join("walls.csv")).unwrap();
    assert_eq!(walls.lines().count(), 1 + 2 * 7, "{walls}");
}

/// Fixed particles next to wall markers (the Eulerian cavity with marker tangents, N = 12,
/// re-sorted every 3 steps): walls.csv's unsteady volume loads take `u^n` of the step before
/// each frame, which the checkpoint keeps. Continued in place every output equals the
/// uninterrupted run's; continued into another folder, whose first frame is the checkpoint's
/// step written again, walls.csv starts with the uninterrupted run's rows of that step.
#[test]
fn an_eulerian_restart_keeps_the_velocity_of_the_unsteady_loads() {
    let sets = [
        "resolution.n=12",
        "output.interval=1",
        "particles.sort_interval=3",
        "boundary.images=\"tangents\"",
    ];
    let case = "cases/cavity_eulerian.toml";
    let (full, resumed, checkpoint) = restarted(case, "cavity-eulerian", &sets, "0.25", "0.5");
    assert!(checkpoint["last_velocity"]
        .as_array()
        .is_some_and(|v| !v.is_empty()));
    assert_same_outputs(&full, &resumed);
    let elsewhere = scratch("restart-cavity-eulerian-elsewhere");
    let from = full.join("checkpoint.json");
    let case = case_path(case).display().to_string();
    run_to(&case, &elsewhere, &sets, "0.5", Some(&from));
    let walls = |dir: &Path| std::fs::read_to_string(dir.join("walls.csv")).unwrap();
    let (all, again) = (walls(&full), walls(&elsewhere));
    // the last step's rows (two walls) of the uninterrupted run, the first after the header of
    // the continued one
    let last: Vec<&str> = all.lines().skip(all.lines().count() - 2).collect();
    let first: Vec<&str> = again.lines().skip(1).take(2).collect();
    assert_eq!(first, last, "{again}");
}

/// A steady state is found at the step the uninterrupted run finds it (t = 1, the first step
/// one time unit from the start): the checkpoint keeps the kinetic energy of the last time unit
/// (a restart at t = 0.5 started it afresh and ran on to t = 1.5).
#[test]
fn a_restart_finds_the_steady_state_where_the_uninterrupted_run_does() {
    let sets = [
        "resolution.n=12",
        "output.interval=8",
        "time.steady_tolerance=1e3",
    ];
    let (full, resumed, checkpoint) = restarted("cases/cavity.toml", "steady", &sets, "0.5", "2.0");
    assert_eq!(checkpoint["energy"].as_array().map(Vec::len), Some(25));
    assert_eq!(
        summary_of(&full)["steady_at"].as_f64().map(f64::round),
        Some(1.0)
    );
    assert_same_outputs(&full, &resumed);
}

/// A free surface (fixed steps, so that the restart's step is a frame of both runs):
/// `surface.csv` holds the restart frame once, as the uninterrupted run's.
#[test]
fn a_restart_in_place_keeps_the_surface_history_once() {
    let sets = [
        "resolution.n=10",
        "output.interval=5",
        "particles.sort_interval=3",
        "time.adaptive=false",
        "time.dt=0.05",
    ];
    let (full, resumed, _) = restarted("cases/standing_wave.toml", "surface", &sets, "0.5", "1.0");
    assert_same_outputs(&full, &resumed);
}

/// The strained patch (free surface, `time.divergence_relaxation`, the built-in exact solution
/// in errors.csv; fixed steps so that the restart's step is a frame of both runs): every output
/// of the restarted run equals the uninterrupted run's.
#[test]
fn a_restart_of_the_strained_patch_is_bit_for_bit() {
    let sets = [
        "resolution.n=10",
        "output.interval=4",
        "time.adaptive=false",
        "time.dt=0.01",
    ];
    let case = "cases/strained_patch.toml";
    let (full, resumed, _) = restarted(case, "patch", &sets, "0.08", "0.16");
    assert_same_outputs(&full, &resumed);
}

/// `summary.json` of the run in `dir`.
fn summary_of(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_checkpoint_of_another_resolution_is_rejected() {
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let dir = scratch("restart-bad");
    let d = dir.display().to_string();
    let sets = ["resolution.n=10", "time.t_end=2.5e-4"];
    assert!(isph_run(&case, &dir, &sets, &[]).status.success());
    let cp = dir.join("checkpoint.json").display().to_string();
    // every setting that changes the solution is checked, naming the key in the case file's
    // spelling
    for (set, needle) in [
        (
            "resolution.n=12",
            "resolution.n = 10 in the checkpoint, 12 in the case",
        ),
        (
            "time.scheme=pmii",
            "time.scheme = \"pmiii\" in the checkpoint, \"pmii\" in the case",
        ),
        (
            "case.name=\"other\"",
            "case.name = \"poiseuille\" in the checkpoint, \"other\" in the case",
        ),
    ] {
        let sets = ["resolution.n=10", set];
        let out = isph_run(&case, &dir, &sets, &["--restart", &cp]);
        assert_rejected(&out, &["--restart", needle]);
    }
    // a tampered state: a wrong time, a particle far outside the box
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["t"] = serde_json::json!(0.001);
    std::fs::write(dir.join("t.json"), v.to_string()).unwrap();
    let t = dir.join("t.json").display().to_string();
    let out = isph_run(&case, &dir, &["resolution.n=10"], &["--restart", &t]);
    assert_rejected(&out, &["--restart", "has t = 0.001 at step 2"]);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["pos"][0] = serde_json::json!([100.0, 100.0]);
    std::fs::write(dir.join("pos.json"), v.to_string()).unwrap();
    let pos = dir.join("pos.json").display().to_string();
    let out = isph_run(&case, &dir, &["resolution.n=10"], &["--restart", &pos]);
    assert_rejected(
        &out,
        &[
            "--restart",
            "particle 0 at [100.0, 100.0] is outside the domain",
        ],
    );
    std::fs::write(dir.join("junk.json"), "{}").unwrap();
    let junk = dir.join("junk.json").display().to_string();
    assert_rejected(
        &isph(&["run", &case, "--out", &d, "--restart", &junk]),
        &["--restart", "not a checkpoint"],
    );
}

/// `checkpoint.json` of the run in `dir` with `edit` applied, written as `name` there.
fn tampered(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> String {
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path.display().to_string()
}

/// An adaptive case's checkpoint with an impossible `t` or `step` is refused (`t = 1e300` and
/// `step = 1e15` exited 0 at once, `t = -1000` ran on); a particle inside the inner cylinder of
/// Taylor–Couette is refused (it was accepted, the run failing later with exit 1); a restart
/// with another `particles.sort_interval` is refused (it was accepted and gave other results).
#[test]
fn impossible_times_particles_in_walls_and_another_sort_interval_are_refused() {
    let wave = case_path("cases/standing_wave.toml").display().to_string();
    let dir = scratch("restart-adaptive");
    let sets = ["resolution.n=10", "time.t_end=0.2"];
    assert!(isph_run(&wave, &dir, &sets, &[]).status.success());
    let cases: [(&str, serde_json::Value, &str); 4] = [
        (
            "t",
            1e300.into(),
            "has t = 1e300, past the case's time.t_end = 0.2",
        ),
        ("t", (-1000.0).into(), "has t = -1000"),
        (
            "step",
            1_000_000_000_000_000u64.into(),
            "past the limit of 1e7 steps",
        ),
        ("last_dt", 1e9.into(), "has a last step of 1e9"),
    ];
    for (k, (key, value, needle)) in cases.into_iter().enumerate() {
        let cp = tampered(&dir, &format!("{k}.json"), |v| v[key] = value.clone());
        let out = isph_run(&wave, &dir, &sets, &["--restart", &cp]);
        assert_rejected(&out, &["--restart", needle]);
    }
    let tc = case_path("cases/taylor_couette.toml").display().to_string();
    let dir = scratch("restart-cylinder");
    let sets = ["resolution.n=10", "time.t_end=0.05"];
    assert!(isph_run(&tc, &dir, &sets, &[]).status.success());
    let cp = tampered(&dir, "in.json", |v| {
        v["pos"][0] = serde_json::json!([0.1, 0.2])
    });
    let out = isph_run(&tc, &dir, &sets, &["--restart", &cp]);
    let needle = "particle 0 at [0.1, 0.2] is inside the solid behind wall `inner cylinder`";
    assert_rejected(&out, &["--restart", needle]);
    let cp = dir.join("checkpoint.json").display().to_string();
    let sort = [
        "resolution.n=10",
        "time.t_end=0.1",
        "particles.sort_interval=5",
    ];
    let out = isph_run(&tc, &dir, &sort, &["--restart", &cp]);
    let needle = "particles.sort_interval = 20 in the checkpoint, 5 in the case";
    assert_rejected(&out, &["--restart", needle]);
    let same = ["resolution.n=10", "time.t_end=0.1"];
    assert!(isph_run(&tc, &dir, &same, &["--restart", &cp])
        .status
        .success());
}

/// A checkpoint of the format that recorded its settings as text is refused with what to do.
#[test]
fn a_checkpoint_with_settings_as_text_is_refused_clearly() {
    let case = case_path("cases/poiseuille.toml").display().to_string();
    let dir = scratch("restart-old-format");
    let sets = ["resolution.n=10", "time.t_end=2.5e-4"];
    assert!(isph_run(&case, &dir, &sets, &[]).status.success());
    let path = dir.join("checkpoint.json");
    let mut cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    cp["format"] = "isph-checkpoint-2".into();
    cp["settings"] = serde_json::json!({ "resolution.n": "10" });
    std::fs::write(&path, cp.to_string()).unwrap();
    let cp = path.display().to_string();
    let out = isph_run(&case, &dir, &sets, &["--restart", &cp]);
    assert_rejected(&out, &["--restart", "settings as text", "from the start"]);
}
