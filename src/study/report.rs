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
    let mut rows = Vec::new();
    let mut err_curves = Vec::new();
    let mut order_curves = Vec::new();
    let mut lines = Vec::new();
    for c in &curves(points, |j| j.k.to_bits()) {
        let curve = KCurve::of(c);
        rows.extend(curve.rows(c));
        lines.push(curve.line(name));
        err_curves.push(curve.errors);
        order_curves.push(curve.orders);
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
    plot_errors(dir, points, name, err_curves)?;
    plot_orders(dir, points, name, order_curves)?;
    Ok(lines)
}

/// One curve of fixed `k` of the convergence study: its errors, orders and plotted curves.
struct KCurve {
    label: String,
    error: Vec<Option<f64>>,
    order: Vec<Option<f64>>,
    errors: Curve,
    orders: Curve,
}

impl KCurve {
    fn of(c: &[&Point]) -> Self {
        let dx: Vec<f64> = c.iter().map(|p| p.dx).collect();
        let error: Vec<Option<f64>> = c.iter().map(|p| p.error_rms).collect();
        let order = orders(&dx, &error);
        let label = curve_label(c[0], format!("k = {}", c[0].job.k));
        let errors = Curve {
            label: label.clone(),
            points: (dx.iter().zip(&error))
                .filter_map(|(&d, e)| Some((d, (*e)?)))
                .collect(),
            guide: false,
        };
        // order between dx_{i-1} and dx_i, plotted at their geometric mean
        let orders = Curve {
            label: label.clone(),
            points: (1..dx.len())
                .filter_map(|i| order[i].map(|v| ((dx[i - 1] * dx[i]).sqrt(), v)))
                .collect(),
            guide: false,
        };
        Self {
            label,
            error,
            order,
            errors,
            orders,
        }
    }

    /// The rows of convergence.csv.
    fn rows(&self, c: &[&Point]) -> Vec<Vec<String>> {
        (c.iter().zip(&self.order))
            .map(|(p, o)| {
                vec![
                    p.job.scheme.clone(),
                    p.job.motion.clone(),
                    p.job.k.to_string(),
                    p.job.n.to_string(),
                    format!("{:e}", p.dx),
                    format!("{:e}", p.h),
                    field(p.error_rms, sci),
                    field(p.error_max, sci),
                    field(*o, |v| format!("{v:.4}")),
                ]
            })
            .collect()
    }

    /// The summary line: errors and orders (the first point has no order; a failed run's
    /// error and the orders beside it are n/a).
    fn line(&self, name: &str) -> String {
        let os: Vec<String> = (self.order.iter().skip(1))
            .map(|&v| number(v, |v| format!("{v:.2}")))
            .collect();
        let es: Vec<String> = (self.error.iter())
            .map(|&v| number(v, |v| format!("{v:.2e}")))
            .collect();
        format!(
            "{}: {name} errors {} ; orders {}",
            self.label,
            es.join(", "),
            os.join(", ")
        )
    }
}

/// convergence.png: the RMS error against dx, with a slope-2 guide.
fn plot_errors(dir: &Path, points: &[Point], name: &str, mut curves: Vec<Curve>) -> Result<()> {
    if let Some(guide) = slope_two_guide(points) {
        curves.push(guide);
    }
    let spec = PlotSpec {
        title: &format!("RMS error of {name} at {} against dx", at_time(points)),
        x_label: "dx",
        y_label: &format!("RMS error of {name}"),
        log_x: true,
        log_y: true,
        legend: SeriesLabelPosition::LowerRight,
    };
    line_plot(&dir.join("convergence.png"), &spec, &curves)
}

/// order.png: the observed orders against dx, with the line of order 2.
fn plot_orders(dir: &Path, points: &[Point], name: &str, mut curves: Vec<Curve>) -> Result<()> {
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
        curves.push(Curve {
            label: "order 2".into(),
            points: vec![(dmin, 2.0), (dmax, 2.0)],
            guide: true,
        });
    }
    line_plot(&dir.join("order.png"), &spec, &curves)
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
