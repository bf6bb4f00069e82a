//! `isph matrices`: the first step's matrices as Matrix Market files, each solved with IC(0),
//! AMG and the direct Cholesky factor (solves.json).

use isph::case::settings::CaseSettings;
use isph::io::console::Console;
use isph::io::output::write_atomic;
use isph::linalg::krylov::Preconditioner;
use isph::study::solvers::{first_systems, trial, System};
use std::path::Path;

/// Writes the matrices of `case` (with `set`) into `out` and solves each to `tolerance`.
pub fn matrices(
    case: &Path,
    out: &Path,
    set: &[String],
    tolerance: f64,
    console: &mut Console,
) -> anyhow::Result<()> {
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(isph::Error::Argument {
            flag: "--tolerance".into(),
            message: format!("must be in (0, 1), got {tolerance}"),
        }
        .into());
    }
    let cfg = CaseSettings::load(case, set)?;
    // the folder a live run writes is not ours to write into
    let _lock = isph::io::run_folder::RunFolder::lock(out)?;
    let s = isph::case::setup::setup(&cfg);
    let mut report = serde_json::Map::new();
    for sys in first_systems(&s.model, &s.particles) {
        let path = out.join(format!("{}.mtx", sys.name));
        let text = isph::io::matrix_market::matrix_market(&sys.matrix);
        write_atomic(&path, text.as_bytes())?;
        let trials = solve_each(&sys, tolerance, console)?;
        report.insert(sys.name.to_string(), trials.into());
    }
    let json = serde_json::to_string_pretty(&report)?;
    write_atomic(&out.join("solves.json"), json.as_bytes())?;
    Ok(())
}

/// Solves `sys` with IC(0), AMG and the direct factor, a line on the console for each; the
/// trials as JSON.
fn solve_each(
    sys: &System,
    tolerance: f64,
    console: &mut Console,
) -> anyhow::Result<Vec<serde_json::Value>> {
    let mut trials = Vec::new();
    for kind in [
        Preconditioner::Ic0,
        Preconditioner::Amg,
        Preconditioner::Direct,
    ] {
        let t = trial(&sys.matrix, kind, tolerance)?;
        console.line(format_args!(
            "{} n={} nnz={} {:?}: {} its, setup {:.3} s, solve {:.3} s, levels {}, complexity {:.2}",
            sys.name,
            sys.matrix.n(),
            sys.matrix.nnz(),
            kind,
            t.iterations,
            t.setup_s,
            t.solve_s,
            t.levels,
            t.operator_complexity
        ))?;
        trials.push(serde_json::to_value(t)?);
    }
    Ok(trials)
}
