//! Study jobs: validation, grids, runs that fail, minima and orders.

use super::*;

#[test]
fn k_ranges_and_lists() {
    let ks = parse_k("1.0:3.0:0.02").unwrap();
    assert_eq!(ks.len(), 101);
    assert_eq!((ks[0], ks[26], ks[100]), (1.0, 1.52, 3.0));
    assert_eq!(parse_k("1.2,1.52, 2").unwrap(), vec![1.2, 1.52, 2.0]);
    let bads = [
        "2:1:0.1", "1:2:0", "1:2", "0:1:0.5", "-1", "a,b", "1.5,", "1.5,1.5",
    ];
    for bad in bads.into_iter().chain(["1:1.000000001:1e-12"]) {
        assert!(matches!(parse_k(bad), Err(Error::Argument { .. })), "{bad}");
    }
}

/// A grid of 8e9 jobs was built before the run count was checked (memory abort).
#[test]
fn a_grid_beyond_the_run_limit_is_refused_unbuilt() {
    let many = vec!["pmiii".to_string(); 2000];
    let ns: Vec<usize> = (1..=2000).collect();
    let ks = vec![1.5; 2000];
    let err = Job::grid(&many, &many[..1], &ns, &ks).unwrap_err();
    assert!(err.to_string().contains("8.000e9 runs"), "{err}");
    let one = ["pmiii".to_string()];
    assert_eq!(Job::grid(&one, &one, &[10, 20], &[1.5]).unwrap().len(), 2);
}

#[test]
fn curves_group_by_key_whatever_the_order() {
    let pt = |n: usize, k: f64| Point {
        job: Job {
            scheme: "pmiii".into(),
            motion: "frozen".into(),
            n,
            k,
        },
        dx: 1.0 / n as f64,
        h: k / n as f64,
        error_rms: Some(0.0),
        error_max: Some(0.0),
        n_steps: Some(1),
        t_end: 1.0,
        wall_seconds: Some(0.0),
        failure: None,
    };
    let points = [pt(10, 1.2), pt(10, 1.5), pt(20, 1.2), pt(20, 1.5)];
    let by_k = curves(&points, |j| j.k.to_bits());
    assert_eq!(by_k.len(), 2);
    assert_eq!(
        by_k[1].iter().map(|p| p.job.n).collect::<Vec<_>>(),
        vec![10, 20]
    );
    assert_eq!(curves(&points, |j| j.n).len(), 2);
}

#[test]
fn a_case_without_exact_solution_is_rejected() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/poiseuille.toml");
    let mut s = setup(&CaseSettings::load(&path, &[]).unwrap());
    assert!(require_exact(&path, &s).is_ok());
    s.exact = None;
    let err = require_exact(&path, &s).unwrap_err();
    assert!(err.is_input_error() && err.to_string().contains("no exact solution"));
}

/// One diverging run is recorded and the others go on; all diverging is an error.
#[test]
fn a_diverging_run_is_recorded_not_fatal() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/poiseuille.toml");
    let sets = ["time.t_end=2.5e-4".to_string()];
    let jobs: Vec<Job> = [1.5, 2.0]
        .iter()
        .map(|&k| Job {
            scheme: "pmiii".into(),
            motion: "frozen".into(),
            n: 10,
            k,
        })
        .collect();
    let mut prepared = prepare(&path, &sets, &jobs).unwrap();
    prepared[1].1.max_iterations = 0;
    let points = run_all(prepared.clone(), Metric::Velocity, || {}).unwrap();
    assert!(points[0].failure.is_none() && points[0].error_rms.is_some_and(f64::is_finite));
    assert!(points[1]
        .failure
        .as_deref()
        .unwrap()
        .contains("did not converge"));
    let p = &points[1];
    assert_eq!((p.error_rms, p.error_max, p.n_steps), (None, None, None));
    prepared[0].1.max_iterations = 0;
    assert!(matches!(
        run_all(prepared, Metric::Velocity, || {}),
        Err(Error::Study { .. })
    ));
}

#[test]
fn minima_and_orders() {
    let some = |e: &[f64]| e.iter().map(|&v| Some(v)).collect::<Vec<_>>();
    let (g, l) = minima(&some(&[3.0, 1.0, 2.0, 0.5, 4.0, 4.5]));
    assert_eq!((g, l), (Some(3), vec![1, 3]));
    let o = orders(&[0.1, 0.05, 0.025], &some(&[4e-2, 1e-2, 2.5e-3]));
    assert_eq!(o[0], None);
    assert!((o[1].unwrap() - 2.0).abs() < 1e-12 && (o[2].unwrap() - 2.0).abs() < 1e-12);
}

/// A failed run (no error) is neither a minimum nor bounds one, and has no order.
#[test]
fn missing_errors_are_skipped_by_minima_and_orders() {
    let e = [Some(3.0), None, Some(2.0), Some(0.5), Some(4.0), None];
    assert_eq!(minima(&e), (Some(3), vec![3]));
    assert_eq!(minima(&[None, None]), (None, vec![]));
    let o = orders(&[0.1, 0.05, 0.025], &[Some(4e-2), None, Some(2.5e-3)]);
    assert_eq!(o, vec![None, None, None]);
}

/// A study's columns are the summary.json keys of its metric, holding the same values.
#[test]
fn the_study_columns_are_the_summary_keys_of_the_metric() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/poiseuille.toml");
    let sets = [
        "resolution.n=10".to_string(),
        "time.t_end=2.5e-4".to_string(),
    ];
    let cfg = CaseSettings::load(&path, &sets).unwrap();
    let s = crate::run::run_here(&cfg, &Default::default()).unwrap();
    let json = serde_json::to_value(&s).unwrap();
    for metric in [Metric::Velocity, Metric::Pressure] {
        let (rms, max) = metric.of(&s);
        let [rms_key, max_key] = metric.columns();
        assert_eq!(json[rms_key].as_f64(), rms, "{rms_key}");
        assert_eq!(json[max_key].as_f64(), max, "{max_key}");
        assert!(rms.is_some() && max.is_some());
    }
}
