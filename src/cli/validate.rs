//! `isph validate-cavity`, `validate-cylinder` and `validate-dam-break`: run folders against
//! measured or benchmark data.

use crate::cli::make_output_dir;
use isph::io::console::Console;
use std::path::{Path, PathBuf};

/// A run's name in the validation tables and plots: its folder's name.
fn run_label(dir: &Path) -> String {
    dir.file_name()
        .map_or("run".into(), |n| n.to_string_lossy().to_string())
}

/// Cavity runs against Ghia, Ghia & Shin at `re`: a table of deviations, PNGs in `out`.
pub fn validate_cavity(
    runs: &[PathBuf],
    out: &Path,
    re: u32,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::ghia::{compare, plot};
    make_output_dir(out)?;
    let mut all = Vec::new();
    console.line("run | step | max |u - Ghia| on x = 0.5 | max |v - Ghia| on y = 0.5")?;
    for dir in runs {
        let c = compare(dir, re)?;
        let label = run_label(dir);
        let [du, dv] = c.max_deviation;
        console.line(format_args!("{label} | {} | {du:.4} | {dv:.4}", c.step))?;
        all.push((label, c));
    }
    plot(out, &all)?;
    console.line(format_args!(
        "wrote {}/cavity_u.png and cavity_v.png",
        out.display()
    ))?;
    Ok(())
}

/// Dam-break runs against Martin & Moyce and Koshizuka & Oka: a table of the front, a PNG in
/// `out`.
pub fn validate_dam_break(
    runs: &[PathBuf],
    out: &Path,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::dam_break::{compare, plot};
    make_output_dir(out)?;
    let mut all = Vec::new();
    console.line("run | T reached | source | T | Z measured | Z run | deviation")?;
    for dir in runs {
        let c = compare(dir)?;
        let label = run_label(dir);
        for p in &c.points {
            console.line(format_args!(
                "{label} | {:.3} | {} | {:.3} | {:.3} | {:.3} | {:+.1}%",
                c.t_reached,
                p.source,
                p.t,
                p.measured,
                p.computed,
                100.0 * p.deviation()
            ))?;
        }
        all.push((label, c));
    }
    for (label, c) in &all {
        front_fit_lines(label, c, console)?;
    }
    plot(out, &all)?;
    console.line(format_args!("wrote {}/dam_break_front.png", out.display()))?;
    Ok(())
}

/// A dam-break run's front speed against Martin & Moyce's and its fitted start offsets.
fn front_fit_lines(
    label: &str,
    c: &isph::study::dam_break::FrontComparison,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::dam_break::{fit, MEASURED_SPEED};
    let (t0, t1) = fit::SPEED_RANGE;
    match c.speed {
        Some(s) => console.line(format_args!(
            "{label}: front speed dZ/dT over {t0} <= T <= {t1}: {s:.3} (Martin & Moyce \
             {MEASURED_SPEED}: {:+.1}%)",
            100.0 * (s / MEASURED_SPEED - 1.0)
        ))?,
        None => console.line(format_args!(
            "{label}: front speed: the run does not cover {t0} <= T <= {t1}"
        ))?,
    }
    let (t0, t1) = fit::OFFSET_RANGE;
    for f in &c.offsets {
        let shown: Vec<String> = f
            .points
            .iter()
            .map(|p| format!("T {:.3}: {:+.1}%", p.t, 100.0 * p.deviation()))
            .collect();
        console.line(format_args!(
            "{label}: start offset fitted to {} over {t0} <= T <= {t1}: dT = {:.3}, worst \
             deviation {:.1}% ({})",
            f.source,
            f.dt,
            100.0 * f.worst(),
            shown.join(", ")
        ))?;
    }
    Ok(())
}

/// Cylinder runs against the DFG benchmark's intervals: a table per run, PNGs in `out`.
pub fn validate_cylinder(
    runs: &[PathBuf],
    out: &Path,
    benchmark: Option<&str>,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::cylinder::{compare, plot, Benchmark};
    let benchmark = benchmark.map(|b| match b {
        "2d-1" => Benchmark::Steady,
        _ => Benchmark::Periodic,
    });
    make_output_dir(out)?;
    let mut all = Vec::new();
    console.line("run | benchmark | quantity | lower | upper | run's value | outside by")?;
    for dir in runs {
        let c = compare(dir, benchmark)?;
        let label = run_label(dir);
        for r in &c.rows {
            let outside = match r.deviation() {
                0.0 => "inside".to_string(),
                d => format!("{:+.2}%", 100.0 * d),
            };
            console.line(format_args!(
                "{label} | {} | {} | {} | {} | {:.5} | {outside}",
                c.benchmark.name(),
                r.quantity,
                r.lower,
                r.upper,
                r.value
            ))?;
        }
        if let Some(p) = c.periodicity {
            let p = 100.0 * p;
            console.line(format_args!(
                "{label}: the lift's maximum changed by {p:.3}% over the last period"
            ))?;
        }
        all.push((label, c));
    }
    plot(out, &all)?;
    console.line(format_args!(
        "wrote {}/cylinder_drag.png and cylinder_lift.png",
        out.display()
    ))?;
    Ok(())
}
