//! Flow past a cylinder against the DFG benchmark (Schäfer & Turek 1996; the intervals in
//! `validation/cylinder/`): 2D-1 (Re = 20, steady) from a run's final state, 2D-2 (Re = 100,
//! periodic) from its histories. The cylinder is the case's one `circle` wall; `dp` comes from
//! a probe holding its front and rear points, `La` from a line probe along its centre-line
//! behind it (`cases/dfg_2d1.toml`'s `front_rear` and `wake`). Units: `dp` in Pa (the run's
//! pressure times `eta U / L`), `La` in m (times `L`), `St = f D / U` and the coefficients with
//! `[loads]`' reference length `D` and speed `U`.

use crate::error::Result;
use crate::io::history::{read_columns, read_columns_where};
use crate::io::plot::{line_plot, Curve, PlotSpec};
use crate::study::cylinder_case::{CylinderRun, Probe};
use crate::study::periodic::{peaks, Peak};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

const INTERVALS: &str = include_str!("../../validation/cylinder/schafer_turek1996_cylinder.csv");

/// Which of the benchmark's flows a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Benchmark {
    /// 2D-1: Re = 20, steady.
    Steady,
    /// 2D-2: Re = 100, periodic.
    Periodic,
}

impl Benchmark {
    /// The benchmark of Reynolds number `re`: 20 or 100.
    pub fn of_reynolds(re: f64) -> Option<Self> {
        let near = |r: f64| (re - r).abs() <= 1e-9 * r;
        [(20.0, Self::Steady), (100.0, Self::Periodic)]
            .into_iter()
            .find(|(r, _)| near(*r))
            .map(|(_, b)| b)
    }

    /// `2D-1` or `2D-2`, as the table names them.
    pub fn name(self) -> &'static str {
        match self {
            Self::Steady => "2D-1",
            Self::Periodic => "2D-2",
        }
    }
}

/// One quantity of the run against the benchmark's interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The benchmark's name (`cD`, `cL_max`, ..), with how the run measured it.
    pub quantity: String,
    /// The interval.
    pub lower: f64,
    /// The interval.
    pub upper: f64,
    /// The run's value.
    pub value: f64,
}

impl Row {
    /// 0 inside the interval, else the signed distance to its nearer end relative to that end.
    pub fn deviation(&self) -> f64 {
        if self.value > self.upper {
            (self.value - self.upper) / self.upper.abs()
        } else if self.value < self.lower {
            (self.value - self.lower) / self.lower.abs()
        } else {
            0.0
        }
    }
}

/// A run against the benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderComparison {
    /// Which flow.
    pub benchmark: Benchmark,
    /// The quantities.
    pub rows: Vec<Row>,
    /// `(t, cD, cL)` of the cylinder at every output frame (walls.csv), from the wall stress.
    pub history: Vec<[f64; 3]>,
    /// The same from the momentum balance (walls.csv's `volume_*_coefficient`; empty when
    /// walls.csv has no such columns).
    pub volume_history: Vec<[f64; 3]>,
    /// 2D-2: the relative change of the lift's maximum over the last period (how periodic the
    /// record is); `None` for 2D-1.
    pub periodicity: Option<f64>,
}

/// The benchmark's `[lower, upper]` of `quantity` in `benchmark`.
pub fn interval(benchmark: Benchmark, quantity: &str) -> (f64, f64) {
    INTERVALS
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f.len() == 4 && f[0] == benchmark.name() && f[1] == quantity)
        .map(|f| {
            (
                f[2].parse().unwrap_or(f64::NAN),
                f[3].parse().unwrap_or(f64::NAN),
            )
        })
        .unwrap_or((f64::NAN, f64::NAN))
}

/// Compares the run in `dir` (its `summary.json` or `checkpoint.json`, `walls.csv`, the probes)
/// with the benchmark, `benchmark` or else that of its Reynolds number.
pub fn compare(dir: &Path, benchmark: Option<Benchmark>) -> Result<CylinderComparison> {
    let run = CylinderRun::read(dir)?;
    let benchmark = match benchmark.or_else(|| Benchmark::of_reynolds(run.re)) {
        Some(b) => b,
        None => {
            return Err(run.invalid(format!(
                "Re = {} is neither 20 (2D-1) nor 100 (2D-2)",
                run.re
            )))
        }
    };
    let history = run.coefficient_history(WALL_STRESS)?;
    let volume_history = run
        .coefficient_history(MOMENTUM_BALANCE)
        .unwrap_or_default();
    let mut comparison = CylinderComparison {
        benchmark,
        rows: Vec::new(),
        history,
        volume_history,
        periodicity: None,
    };
    match benchmark {
        Benchmark::Steady => steady(&run, &mut comparison)?,
        Benchmark::Periodic => periodic(&run, &mut comparison)?,
    }
    for r in &comparison.rows {
        if !r.value.is_finite() {
            return Err(run.invalid(format!("{} is {}", r.quantity, r.value)));
        }
    }
    Ok(comparison)
}

/// 2D-1: the final state's coefficients (the steady momentum balance of summary.json, and the
/// wall stress), `La` and `dp`.
fn steady(run: &CylinderRun, c: &mut CylinderComparison) -> Result<()> {
    let b = Benchmark::Steady;
    let row = |quantity: &str, how: &str, value: f64| {
        let (lower, upper) = interval(b, quantity);
        Row {
            quantity: format!("{quantity} ({how})"),
            lower,
            upper,
            value,
        }
    };
    if let Some([cd, cl]) = run.volume_coefficients() {
        c.rows.push(row("cD", "momentum balance", cd));
        c.rows.push(row("cL", "momentum balance", cl));
    }
    let last = *c
        .history
        .last()
        .ok_or_else(|| run.invalid("walls.csv has no cylinder row".into()))?;
    c.rows.push(row("cD", "wall stress", last[1]));
    c.rows.push(row("cL", "wall stress", last[2]));
    c.rows.push(row("La", "m", run.recirculation_length()?));
    let dp = run.pressure_difference()?;
    let (_, last_dp) = *dp
        .last()
        .ok_or_else(|| run.invalid("no front/rear probe rows".into()))?;
    c.rows.push(row("dp", "Pa", last_dp));
    Ok(())
}

/// The columns of walls.csv with the cylinder's coefficients from the wall stress.
const WALL_STRESS: [&str; 3] = ["t", "drag_coefficient", "lift_coefficient"];
/// The same from the momentum balance (`flows::loads::volume_loads`).
const MOMENTUM_BALANCE: [&str; 3] = ["t", "volume_drag_coefficient", "volume_lift_coefficient"];

/// The last full period of a lift history (three successive maxima `t_a < t_b < t_c`):
/// `[a, b, c]`, or how many maxima there were.
fn last_period(history: &[[f64; 3]]) -> std::result::Result<[Peak; 3], usize> {
    let t: Vec<f64> = history.iter().map(|h| h[0]).collect();
    let lift: Vec<f64> = history.iter().map(|h| h[2]).collect();
    match peaks(&t, &lift).as_slice() {
        [.., a, b, c] => Ok([*a, *b, *c]),
        other => Err(other.len()),
    }
}

/// `(cD_max, cL_max)` of `history` over its last lift period `[pb, pc]`.
fn maxima(history: &[[f64; 3]], [_, pb, pc]: [Peak; 3]) -> (f64, f64) {
    let t: Vec<f64> = history.iter().map(|h| h[0]).collect();
    let drag: Vec<f64> = history.iter().map(|h| h[1]).collect();
    let cd_max = peaks(&t, &drag)
        .iter()
        .filter(|p| p.t >= pb.t && p.t <= pc.t)
        .fold(f64::NAN, |m: f64, p: &Peak| m.max(p.value));
    (cd_max, pb.value.max(pc.value))
}

/// 2D-2: over the last full period of the wall-stress lift (three successive maxima
/// `t_a < t_b < t_c`): `cL_max` and `cD_max` from the wall stress and, where walls.csv has
/// them, from the momentum balance (over its own last period), `St = D / ((t_c - t_a) / 2 U)`,
/// `dp` at `t_b` plus half a period.
fn periodic(run: &CylinderRun, c: &mut CylinderComparison) -> Result<()> {
    let b = Benchmark::Periodic;
    let [pa, pb, pc] = last_period(&c.history).map_err(|found| {
        run.invalid(format!(
            "the lift has {found} maxima in walls.csv, 3 needed (a periodic record of two \
             periods: run longer, or write frames more often)"
        ))
    })?;
    let period = 0.5 * (pc.t - pa.t);
    let dp = run.pressure_difference()?;
    let row = |quantity: &str, how: &str, value: f64| {
        let (lower, upper) = interval(b, quantity);
        Row {
            quantity: format!("{quantity} ({how})"),
            lower,
            upper,
            value,
        }
    };
    if let Ok(lift) = last_period(&c.volume_history) {
        let (cd_max, cl_max) = maxima(&c.volume_history, lift);
        c.rows.push(row("cD_max", "momentum balance", cd_max));
        c.rows.push(row("cL_max", "momentum balance", cl_max));
    }
    let (cd_max, cl_max) = maxima(&c.history, [pa, pb, pc]);
    c.rows.push(row("cD_max", "wall stress", cd_max));
    c.rows.push(row("cL_max", "wall stress", cl_max));
    let strouhal = run.reference_length / (period * run.reference_speed);
    c.rows.push(row("St", "wall-stress lift", strouhal));
    c.rows
        .push(row("dp", "Pa", value_at(&dp, pb.t + 0.5 * period)));
    c.periodicity = Some((pc.value - pb.value).abs() / pc.value.abs());
    Ok(())
}

/// `cylinder_drag.png` and `cylinder_lift.png` in `out`: each run's coefficient history.
pub fn plot(out: &Path, runs: &[(String, CylinderComparison)]) -> Result<()> {
    for (k, name, title) in [
        (1, "drag", "cylinder: drag coefficient c_D against t"),
        (2, "lift", "cylinder: lift coefficient c_L against t"),
    ] {
        let curves: Vec<Curve> = runs
            .iter()
            .map(|(label, c)| Curve {
                label: label.clone(),
                points: c.history.iter().map(|h| (h[0], h[k])).collect(),
                guide: false,
            })
            .collect();
        let spec = PlotSpec {
            title,
            x_label: "t",
            y_label: if k == 1 { "c_D" } else { "c_L" },
            log_x: false,
            log_y: false,
            legend: SeriesLabelPosition::UpperRight,
        };
        line_plot(&out.join(format!("cylinder_{name}.png")), &spec, &curves)?;
    }
    Ok(())
}

/// `series` (time, value) at `t`, linear between its samples; NaN outside.
fn value_at(series: &[(f64, f64)], t: f64) -> f64 {
    let k = series.partition_point(|s| s.0 < t);
    if k == 0 || k == series.len() {
        return f64::NAN;
    }
    let ((t0, v0), (t1, v1)) = (series[k - 1], series[k]);
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

impl CylinderRun {
    /// `(t, cD, cL)` of the cylinder in `walls.csv` (the columns `names`), each row complete.
    pub fn coefficient_history(&self, names: [&str; 3]) -> Result<Vec<[f64; 3]>> {
        let path = self.dir.join("walls.csv");
        let rows = read_columns_where(&path, Some(("wall", &self.wall)), &names)?;
        rows.iter()
            .enumerate()
            .map(|(k, r)| match (r[0], r[1], r[2]) {
                (Some(t), Some(d), Some(l)) => Ok([t, d, l]),
                _ => Err(self.invalid(format!(
                    "walls.csv: row {} of wall `{}` lacks t or a coefficient (no [loads]?)",
                    k + 1,
                    self.wall
                ))),
            })
            .collect()
    }

    /// `(t, p(front) - p(rear))` in Pa at every frame.
    pub fn pressure_difference(&self) -> Result<Vec<(f64, f64)>> {
        let Probe { name, front, rear } = self.front_rear()?;
        let path = self.dir.join(format!("probe_{name}.csv"));
        let rows = read_columns(&path, &["t", "point", "p"])?;
        let at = |k: usize| rows.iter().filter(move |r| r[1] == Some(k as f64));
        let pressure_unit = self.pressure_unit;
        at(front)
            .zip(at(rear))
            .map(|(f, r)| match (f[0], f[2], r[2]) {
                (Some(t), Some(pf), Some(pr)) => Ok((t, (pf - pr) * pressure_unit)),
                _ => Err(self.invalid(format!("probe_{name}.csv: a missing t or p"))),
            })
            .collect()
    }

    /// Where `u` turns positive on the wake probe at the last frame, from the rear point, in m.
    pub fn recirculation_length(&self) -> Result<f64> {
        let name = self.wake()?;
        let path = self.dir.join(format!("probe_{name}.csv"));
        let rows = read_columns(&path, &["step", "x", "u"])?;
        let last = rows.last().and_then(|r| r[0]);
        let line: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r[0] == last)
            .filter_map(|r| Some((r[1]?, r[2]?)))
            .collect();
        let crossing = line
            .windows(2)
            .find(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
            .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1));
        match crossing {
            Some(x) => Ok((x - self.rear_x) * self.length_unit),
            None => Err(self.invalid(format!(
                "probe_{name}.csv: u does not turn positive along the wake (no recirculation)"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_intervals_are_the_benchmarks() {
        assert_eq!(interval(Benchmark::Steady, "cD"), (5.57, 5.59));
        assert_eq!(interval(Benchmark::Periodic, "St"), (0.295, 0.305));
        assert_eq!(Benchmark::of_reynolds(100.0), Some(Benchmark::Periodic));
        assert_eq!(Benchmark::of_reynolds(50.0), None);
    }

    #[test]
    fn deviations_are_relative_to_the_nearer_end() {
        let r = |value| Row {
            quantity: "x".into(),
            lower: 2.0,
            upper: 4.0,
            value,
        };
        assert_eq!(r(3.0).deviation(), 0.0);
        assert_eq!(r(5.0).deviation(), 0.25);
        assert_eq!(r(1.0).deviation(), -0.5);
    }

    #[test]
    fn values_are_interpolated_in_time() {
        let s = [(0.0, 1.0), (1.0, 3.0)];
        assert_eq!(value_at(&s, 0.25), 1.5);
        assert!(value_at(&s, 2.0).is_nan());
    }
}
