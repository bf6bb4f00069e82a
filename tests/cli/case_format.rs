//! The shipped Poiseuille and Couette cases, now plain case files (geometry, walls, forcing and
//! exact solution from the file), give the results of the hard-coded flows they replace.

use crate::common::run_case;
use isph::case::settings::CaseSettings;

/// `(case, scheme, motion, rms u_x error, max u_x error)` at N = 20, k = 1.5470663, printed with
/// `{:?}` by the code before the case-file format (commit f1e7717, hard-coded flows).
const BEFORE: [(&str, &str, &str, f64, f64); 8] = [
    (
        "poiseuille",
        "pmiii",
        "lagrangian",
        0.004636127008902441,
        0.005124229663491145,
    ),
    (
        "poiseuille",
        "pmiii",
        "frozen",
        0.004593763312042876,
        0.0051299328782383885,
    ),
    (
        "poiseuille",
        "pmii",
        "lagrangian",
        0.0046360016321227455,
        0.005123493214248723,
    ),
    (
        "poiseuille",
        "pmii",
        "frozen",
        0.0045937633120435376,
        0.005129932882651164,
    ),
    (
        "couette",
        "pmiii",
        "lagrangian",
        0.0012018391267621354,
        0.0018822864390875549,
    ),
    (
        "couette",
        "pmiii",
        "frozen",
        0.0009886377116841007,
        0.0015475634276098105,
    ),
    (
        "couette",
        "pmii",
        "lagrangian",
        0.001201225323606961,
        0.0018820639269139239,
    ),
    (
        "couette",
        "pmii",
        "frozen",
        0.0009886377116841373,
        0.0015475634273612315,
    ),
];

/// Mirror images reproduce the hard-coded flows bit for bit; the multiple boundary tangents
/// (the default), whose images of a straight wall coincide and share their parent's mass, to
/// 1e-10 relative with frozen particles (measured 2e-12). With moving particles the tangent
/// images are chosen once per step on `x^n` and the trial points of §6 see the images of their
/// particle's row (so that the outer iterations converge, `sph::neighbourhood`): images that
/// enter the support at its edge during the step, where `W` is nearly zero, are left out.
/// Measured 3.6e-9 relative on Couette at N = 20; the bound is 1e-8.
#[test]
fn shipped_cases_reproduce_the_hard_coded_flows() {
    for images in ["mirror", "tangents"] {
        straight_walls_reproduce(images, if images == "mirror" { 1e-12 } else { 1e-10 }, 1e-8);
    }
}

fn straight_walls_reproduce(images: &str, bit_tol: f64, moving_tol: f64) {
    for (case, scheme, motion, rms, max) in BEFORE {
        let sets = [
            "resolution.n=20".to_string(),
            format!("time.scheme=\"{scheme}\""),
            format!("particles.motion=\"{motion}\""),
            format!("boundary.images=\"{images}\""),
            // the lattice order of the hard-coded flows (a re-sort changes sums' order: round-off)
            "particles.sort_interval=0".to_string(),
        ];
        let s = run_case(&format!("cases/{case}.toml"), &sets);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        // PMII with moving particles takes grad q^{n+1/2} at the midpoint of the paths since
        // the Taylor–Green work (it was on x^{n+1}): a deliberate change of 1e-7 relative here,
        // where q is uniform; everything else is bit for bit
        // moving particles solve the singular pressure problem of Couette every step: since
        // the pin holds the row's own scale (session 26) its iterations take another path to
        // the same solution, within the solver's tolerance (1e-10; measured 1e-12)
        let tol = match (scheme, motion) {
            ("pmii", "lagrangian") => 1e-5,
            (_, "lagrangian") if images == "tangents" => moving_tol,
            (_, "lagrangian") => bit_tol.max(1e-10),
            _ => bit_tol,
        };
        assert!(
            rel(s.u_error_rms.unwrap(), rms) < tol && rel(s.u_error_max.unwrap(), max) < tol,
            "{images}: {case} {scheme} {motion}: {:?} {:?} vs {rms:?} {max:?}",
            s.u_error_rms.unwrap(),
            s.u_error_max.unwrap()
        );
    }
}

/// The worked example of `docs/cases.md` is a valid case and runs.
#[test]
fn the_documented_example_runs() {
    let doc = include_str!("../../docs/cases.md");
    let start = doc.find("```toml\n").expect("an example") + "```toml\n".len();
    let text = &doc[start..start + doc[start..].find("```").unwrap()];
    let sets = [
        "time.t_end=0.025".to_string(),
        "resolution.n=20".to_string(),
    ];
    let cfg = isph::case::settings::CaseSettings::parse(text, "docs/cases.md", &sets).unwrap();
    let s = isph::run::run(&cfg, &isph::run::RunOptions::default()).unwrap();
    assert!(s.velocity_error_rms_relative.unwrap() < 0.05);
}

/// `CaseSettings::resolved` is the case as it runs: each shipped case's table with every
/// default written in. Read back as a case file it gives the same settings (nothing implicit is
/// lost), and it holds the defaults by their case-file names.
#[test]
fn the_resolved_settings_are_a_complete_case_file() {
    for file in &crate::common::case_files("cases") {
        let cfg = CaseSettings::load(file, &["resolution.n=10".to_string()]).unwrap();
        let text = toml::to_string(&cfg.resolved).unwrap();
        let again = CaseSettings::parse(&text, "resolved.toml", &[])
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", file.display()));
        assert!(again == cfg, "{}: differs when read back", file.display());
    }
    let cfg = CaseSettings::load(&crate::common::case_path("cases/poiseuille.toml"), &[]).unwrap();
    let get = |section: &str, key: &str| cfg.resolved[section][key].clone();
    assert_eq!(get("solver", "tolerance"), toml::Value::Float(1e-10));
    assert_eq!(get("solver", "preconditioner"), "auto".into());
    assert_eq!(get("particles", "sort_interval"), toml::Value::Integer(20));
    assert_eq!(get("kernel", "k"), toml::Value::Float(1.5470663));
    assert_eq!(get("case", "name"), "poiseuille".into());
}
