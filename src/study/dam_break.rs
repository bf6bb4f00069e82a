//! The dam break against Martin & Moyce (1952), Phil. Trans. R. Soc. Lond. A 244:312-324
//! (`a = 2.25 in` series) and Koshizuka & Oka (1996), Nucl. Sci. Eng. 123:421-434
//! (`validation/dam_break/`): the surge front `Z = x_front / a` against `T = t sqrt(2 g / a)`
//! from a run's `steps.csv`, `x_front` the largest particle `x` plus `dx / 2` (the edge of the
//! fluid that particle stands for), the deviation at each measured `T` in `[0.8, 3]` the run
//! reached, and a PNG of `Z(T)` against both data sets.

use crate::error::{Error, Result};
use crate::io::history::read_columns;
use crate::io::plot::{line_plot, Curve, PlotSpec};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

pub mod fit;

/// The front speed `dZ/dT` over `fit::SPEED_RANGE` that Martin & Moyce's measurements give:
/// the mean over digitisations of their Fig. 3 (1.24-1.34, issue 19; the two points of the
/// `a = 2.25 in` table in the range give 1.278).
pub const MEASURED_SPEED: f64 = 1.29;

const MARTIN_MOYCE: &str =
    include_str!("../../validation/dam_break/martin_moyce1952_dam_break_front.csv");
const KOSHIZUKA_OKA: &str =
    include_str!("../../validation/dam_break/koshizuka_oka1996_dam_break_front.csv");

/// The range of `T` the comparison covers.
pub const T_RANGE: (f64, f64) = (0.8, 3.0);

/// `(T, Z)` of Martin & Moyce's `a = 2.25 in` column.
pub fn martin_moyce() -> Vec<(f64, f64)> {
    rows(MARTIN_MOYCE)
        .filter(|r| r.len() == 3 && r[0] == 2.25)
        .map(|r| (r[1], r[2]))
        .collect()
}

/// `(T, Z)` of Koshizuka & Oka.
pub fn koshizuka_oka() -> Vec<(f64, f64)> {
    rows(KOSHIZUKA_OKA)
        .filter(|r| r.len() == 2)
        .map(|r| (r[0], r[1]))
        .collect()
}

fn rows(text: &str) -> impl Iterator<Item = Vec<f64>> + '_ {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter_map(|l| l.split(',').map(|v| v.trim().parse().ok()).collect())
}

/// One measured point against the run.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// `Martin & Moyce` or `Koshizuka & Oka`.
    pub source: &'static str,
    /// `T` of the measurement.
    pub t: f64,
    /// Measured `Z`.
    pub measured: f64,
    /// The run's `Z` at `T` (linear between steps).
    pub computed: f64,
}

impl FrontPoint {
    /// `(Z_run - Z_measured) / Z_measured`.
    pub fn deviation(&self) -> f64 {
        (self.computed - self.measured) / self.measured
    }
}

/// One run's front against the measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontComparison {
    /// `(T, Z)` of every step.
    pub front: Vec<(f64, f64)>,
    /// The measurements in `T_RANGE` up to the run's last `T`.
    pub points: Vec<FrontPoint>,
    /// The run's last `T`.
    pub t_reached: f64,
    /// The least-squares `dZ/dT` over `fit::SPEED_RANGE`, if the run covers it.
    pub speed: Option<f64>,
    /// The start offset fitted to each measurement over `fit::OFFSET_RANGE` (Martin & Moyce,
    /// the target; Koshizuka & Oka, a cross-check), if the run covers it.
    pub offsets: Vec<fit::OffsetFit>,
}

/// Reads `steps.csv` and `summary.json` of the run in `dir` (lengths in units of `a`).
pub fn compare(dir: &Path) -> Result<FrontComparison> {
    let (dx, froude) = scales(dir)?;
    let front = front(dir, dx, froude)?;
    let t_reached = front.last().map_or(0.0, |p| p.0);
    let mut points = Vec::new();
    for (source, data) in [
        ("Martin & Moyce", martin_moyce()),
        ("Koshizuka & Oka", koshizuka_oka()),
    ] {
        for (t, measured) in data {
            if (T_RANGE.0..=T_RANGE.1).contains(&t) && t <= t_reached {
                let computed = interpolate(&front, t);
                if !computed.is_finite() {
                    return Err(Error::Validation {
                        run: dir.display().to_string(),
                        message: format!("{source} T = {t}: the run's front is {computed}"),
                    });
                }
                points.push(FrontPoint {
                    source,
                    t,
                    measured,
                    computed,
                });
            }
        }
    }
    if points.is_empty() {
        return Err(Error::Validation {
            run: dir.display().to_string(),
            message: format!(
                "the run reached T = {t_reached:.3}, before the first measurement (T = {}): \
                 nothing to compare",
                T_RANGE.0
            ),
        });
    }
    let offsets = [
        ("Martin & Moyce", martin_moyce()),
        ("Koshizuka & Oka", koshizuka_oka()),
    ]
    .into_iter()
    .filter_map(|(source, data)| fit::offset(source, &front, &data))
    .collect();
    Ok(FrontComparison {
        speed: fit::speed(&front),
        offsets,
        front,
        points,
        t_reached,
    })
}

/// `(T, Z)` of every step in `steps.csv` of the run in `dir`: T = t sqrt(2 g / a) =
/// sqrt(2) t* / Fr; Z = x_max + dx / 2. A cut file, or one without these columns, is refused;
/// a missing or non-finite `t` or `x_max` fails the comparison, naming the step.
fn front(dir: &Path, dx: f64, froude: f64) -> Result<Vec<(f64, f64)>> {
    let path = dir.join("steps.csv");
    read_columns(&path, &["step", "t", "x_max"])?
        .iter()
        .enumerate()
        .map(|(k, r)| match (r[1], r[2]) {
            (Some(t), Some(x)) => Ok((2f64.sqrt() * t / froude, x + 0.5 * dx)),
            _ => Err(Error::Validation {
                run: path.display().to_string(),
                message: format!(
                    "line {} (step {}): t or x_max is missing or not finite (NaN)",
                    k + 2,
                    r[0].map_or("?".into(), |s| s.to_string())
                ),
            }),
        })
        .collect()
}

/// `dx` and the Froude number of the run in `dir`: from `summary.json`, or for a run that
/// stopped early from the settings of its last `checkpoint.json`.
fn scales(dir: &Path) -> Result<(f64, f64)> {
    let read = |file: &str| -> Result<serde_json::Value> {
        let bad = |message: String| Error::Argument {
            flag: dir.join(file).display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(dir.join(file))
            .map_err(|e| bad(format!("cannot read: {e}")))?;
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))
    };
    if let Ok(s) = read("summary.json") {
        if let (Some(dx), Some(fr)) = (s["dx"].as_f64(), s["froude"].as_f64()) {
            return Ok((dx, fr));
        }
    }
    let c = read("checkpoint.json")?;
    let settings = &c["settings"];
    let n = settings["resolution"]["n"].as_f64();
    let value = |key: &str| settings["physics"][key].as_f64();
    match (n, value("length"), value("velocity"), value("gravity")) {
        (Some(n), Some(l), Some(u), Some(g)) if g > 0.0 => Ok((1.0 / n, u / (g * l).sqrt())),
        _ => Err(Error::Argument {
            flag: dir.display().to_string(),
            message: "no resolution and gravity in summary.json or checkpoint.json (not a \
                      dam-break run?)"
                .into(),
        }),
    }
}

/// `Z` at `t`, linear between the two steps around it.
fn interpolate(front: &[(f64, f64)], t: f64) -> f64 {
    if front.len() < 2 {
        return front.first().map_or(f64::NAN, |p| p.1);
    }
    let k = front.partition_point(|p| p.0 < t).clamp(1, front.len() - 1);
    let ((t0, z0), (t1, z1)) = (front[k - 1], front[k]);
    z0 + (z1 - z0) * (t - t0) / (t1 - t0)
}

/// `dam_break_front.png` in `out`: each run's `Z(T)` and both data sets.
pub fn plot(out: &Path, runs: &[(String, FrontComparison)]) -> Result<()> {
    let mut curves: Vec<Curve> = runs
        .iter()
        .map(|(label, c)| Curve {
            label: label.clone(),
            points: c.front.iter().copied().filter(|p| p.0 <= 3.2).collect(),
            guide: false,
        })
        .collect();
    for (label, data) in [
        ("Martin & Moyce (1952), a = 2.25 in", martin_moyce()),
        ("Koshizuka & Oka (1996)", koshizuka_oka()),
    ] {
        let points = data.into_iter().filter(|p| p.0 <= 3.2).collect();
        curves.push(Curve {
            label: label.into(),
            points,
            guide: true,
        });
    }
    let spec = PlotSpec {
        title: "dam break: surge front Z = x / a against T = t sqrt(2g/a)",
        x_label: "T",
        y_label: "Z",
        log_x: false,
        log_y: false,
        legend: SeriesLabelPosition::UpperLeft,
    };
    line_plot(&out.join("dam_break_front.png"), &spec, &curves)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_hold_the_measurements() {
        let mm = martin_moyce();
        assert_eq!(mm.len(), 15);
        assert_eq!(mm[0], (0.832, 1.217));
        let ko = koshizuka_oka();
        assert_eq!(ko.len(), 9);
        assert_eq!(ko[0], (0.0, 1.0));
    }

    #[test]
    fn the_front_is_interpolated_between_steps() {
        let front = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        assert_eq!(interpolate(&front, 1.5), 3.0);
        assert_eq!(interpolate(&front, 0.25), 1.25);
    }
}
