//! Files and printed summaries of the error study: `kscan.*`, `convergence.*`, `order.png`.

use crate::error::Result;
use crate::io::console::number;
use crate::io::output::write_atomic;
use crate::io::plot::{line_plot, Curve, PlotSpec};
use crate::study::jobs::{curves, minima, orders, Metric, Point};
use plotters::chart::SeriesLabelPosition;
use std::path::Path;

/// `T = ...` of the study (its runs share `t_end`).
fn at_time(points: &[Point]) -> String {
    // rounded to 9 digits: t_end = steps x dt carries round-off
    let t = |p: &Point| (p.t_end * 1e9).round() / 1e9;
    points
        .first()
        .map_or(String::new(), |p| format!("T = {}", t(p)))
}

fn curve_label(p: &Point, what: String) -> String {
    format!("{} {} {what}", p.job.scheme, p.job.motion)
}

/// A number of the study's CSV files, written by `format`; a missing one (a failed run), or one
/// that is not finite, is an empty field, as in every CSV a run writes.
fn field(x: Option<f64>, format: impl Fn(f64) -> String) -> String {
    match x {
        Some(v) if v.is_finite() => format(v),
        _ => String::new(),
    }
}

/// `1.234e-5`.
fn sci(v: f64) -> String {
    format!("{v:e}")
}

fn csv_bytes(header: &[&str], rows: impl Iterator<Item = Vec<String>>) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).expect("in-memory write");
    for r in rows {
        w.write_record(r).expect("in-memory write");
    }
    w.into_inner().expect("in-memory write")
}

/// Writes `kscan.csv` and `kscan.png`; returns one line per curve with its minima.
pub fn kscan(dir: &Path, points: &[Point], metric: Metric) -> Result<Vec<String>> {
    let name = metric.name();
    let header = [
        "scheme",
        "n",
        "dx",
        "k",
        "h",
        metric.columns()[0],
        metric.columns()[1],
        "n_steps",
        "wall_seconds",
        "motion",
    ];
    let rows = points.iter().map(|p| {
        vec![
            p.job.scheme.clone(),
            p.job.n.to_string(),
            format!("{:e}", p.dx),
            p.job.k.to_string(),
            format!("{:e}", p.h),
            field(p.error_rms, sci),
            field(p.error_max, sci),
            p.n_steps.map_or(String::new(), |s| s.to_string()),
            field(p.wall_seconds, |v| format!("{v:.3}")),
            p.job.motion.clone(),
        ]
    });
    write_atomic(&dir.join("kscan.csv"), &csv_bytes(&header, rows))?;
    let groups = curves(points, |j| j.n);
    let plotted: Vec<Curve> = groups
        .iter()
        .map(|c| Curve {
            label: curve_label(c[0], format!("N = {}", c[0].job.n)),
            points: c
                .iter()
                .filter_map(|p| Some((p.job.k, p.error_rms?)))
                .collect(),
            guide: false,
        })
        .collect();
    let spec = PlotSpec {
        title: &format!(
            "RMS error of {name} at {} against k = h/dx",
            at_time(points)
        ),
        x_label: "k = h / dx",
        y_label: &format!("RMS error of {name}"),
        log_x: false,
        log_y: true,
        legend: SeriesLabelPosition::LowerRight,
    };
    line_plot(&dir.join("kscan.png"), &spec, &plotted)?;
    Ok(groups
        .iter()
        .map(|c| {
            let e: Vec<Option<f64>> = c.iter().map(|p| p.error_rms).collect();
            let (g, local) = minima(&e);
            let ks: Vec<String> = local.iter().map(|&i| format!("{}", c[i].job.k)).collect();
            format!(
                "{}: global minimum at k = {} ({name} rms {}); local minima at k = {}",
                curve_label(c[0], format!("N={}", c[0].job.n)),
                number(g.map(|g| c[g].job.k), |k| k.to_string()),
                number(g.and_then(|g| e[g]), |v| format!("{v:.3e}")),
                if ks.is_empty() {
                    "none".into()
                } else {
                    ks.join(", ")
                }
            )
        })
        .collect())
}

/// Writes `convergence.csv`, `convergence.png` and `order.png`; returns one line per curve.
pub fn convergence(dir: &Path, points: &[Point], metric: Metric) -> Result<Vec<String>> {
    let name = metric.name();
    let groups = curves(points, |j| j.k.to_bits());
    let mut rows = Vec::new();
    let mut err_curves = Vec::new();
    let mut order_curves = Vec::new();
    let mut lines = Vec::new();
    for c in &groups {
        let dx: Vec<f64> = c.iter().map(|p| p.dx).collect();
        let e: Vec<Option<f64>> = c.iter().map(|p| p.error_rms).collect();
        let o = orders(&dx, &e);
        for (p, o) in c.iter().zip(&o) {
            rows.push(vec![
                p.job.scheme.clone(),
                p.job.motion.clone(),
                p.job.k.to_string(),
                p.job.n.to_string(),
                format!("{:e}", p.dx),
                format!("{:e}", p.h),
                field(p.error_rms, sci),
                field(p.error_max, sci),
                field(*o, |v| format!("{v:.4}")),
            ]);
        }
        let label = curve_label(c[0], format!("k = {}", c[0].job.k));
        err_curves.push(Curve {
            label: label.clone(),
            points: dx
                .iter()
                .zip(&e)
                .filter_map(|(&d, e)| Some((d, (*e)?)))
                .collect(),
            guide: false,
        });
        // order between dx_{i-1} and dx_i, plotted at their geometric mean
        let op: Vec<(f64, f64)> = (1..dx.len())
            .filter_map(|i| o[i].map(|v| ((dx[i - 1] * dx[i]).sqrt(), v)))
            .collect();
        order_curves.push(Curve {
            label: label.clone(),
            points: op,
            guide: false,
        });
        // the first point has no order; a failed run's error and the orders beside it are n/a
        let os: Vec<String> = o
            .iter()
            .skip(1)
            .map(|&v| number(v, |v| format!("{v:.2}")))
            .collect();
        let es: Vec<String> = e
            .iter()
            .map(|&v| number(v, |v| format!("{v:.2e}")))
            .collect();
        lines.push(format!(
            "{label}: {name} errors {} ; orders {}",
            es.join(", "),
            os.join(", ")
        ));
    }
    let header = [
        "scheme",
        "motion",
        "k",
        "n",
        "dx",
        "h",
        metric.columns()[0],
        metric.columns()[1],
        "order",
    ];
    write_atomic(
        &dir.join("convergence.csv"),
        &csv_bytes(&header, rows.into_iter()),
    )?;
    if let Some(guide) = slope_two_guide(points) {
        err_curves.push(guide);
    }
    let spec = PlotSpec {
        title: &format!("RMS error of {name} at {} against dx", at_time(points)),
        x_label: "dx",
        y_label: &format!("RMS error of {name}"),
        log_x: true,
        log_y: true,
        legend: SeriesLabelPosition::LowerRight,
    };
    line_plot(&dir.join("convergence.png"), &spec, &err_curves)?;
    let spec = PlotSpec {
        title: &format!("Observed order of the {name} error at {}", at_time(points)),
        x_label: "dx",
        y_label: "observed order",
        log_x: true,
        log_y: false,
        legend: SeriesLabelPosition::LowerRight,
    };
    let (dmin, dmax) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.dx), b.max(p.dx)));
    if dmax > dmin {
        order_curves.push(Curve {
            label: "order 2".into(),
            points: vec![(dmin, 2.0), (dmax, 2.0)],
            guide: true,
        });
    }
    line_plot(&dir.join("order.png"), &spec, &order_curves)?;
    Ok(lines)
}

/// A slope-2 line through the smallest error at the coarsest dx.
fn slope_two_guide(points: &[Point]) -> Option<Curve> {
    let dmax = points.iter().map(|p| p.dx).fold(f64::MIN, f64::max);
    let dmin = points.iter().map(|p| p.dx).fold(f64::MAX, f64::min);
    let e0 = points
        .iter()
        .filter(|p| p.dx == dmax)
        .filter_map(|p| p.error_rms.filter(|e| e.is_finite()))
        .reduce(f64::min)?;
    (dmax > dmin).then(|| Curve {
        label: "slope 2".into(),
        points: vec![(dmax, e0), (dmin, e0 * (dmin / dmax).powi(2))],
        guide: true,
    })
}
