//! The lid-driven cavity against Ghia, Ghia & Shin (1982), J. Comput. Phys. 48:387-411,
//! Tables I and II (Re = 100 and 1000; `validation/cavity/`): the last frame of a run's
//! centre-line probes, the deviation at each of the 17 + 17 points, and a PNG of both profiles.

use crate::error::{Error, Result};
use crate::io::history::read_columns;
use crate::io::plot::{line_plot, Curve, PlotSpec};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

/// The Reynolds numbers of Ghia's tables that are in `validation/cavity/`.
pub const TABLES: [u32; 2] = [100, 1000];

/// Ghia's `u` on `x = 0.5` and `v` on `y = 0.5` as text, at Reynolds number `re` (one of
/// [`TABLES`]).
fn table_text(re: u32) -> Option<[&'static str; 2]> {
    match re {
        100 => Some([
            include_str!("../../validation/cavity/ghia1982_re100_u_vertical_centreline.csv"),
            include_str!("../../validation/cavity/ghia1982_re100_v_horizontal_centreline.csv"),
        ]),
        1000 => Some([
            include_str!("../../validation/cavity/ghia1982_re1000_u_vertical_centreline.csv"),
            include_str!("../../validation/cavity/ghia1982_re1000_v_horizontal_centreline.csv"),
        ]),
        _ => None,
    }
}

/// `(coordinate, value)` rows of a reference table (comment lines start with `#`).
pub fn reference(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter_map(|l| {
            let (a, b) = l.split_once(',')?;
            Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
        })
        .collect()
}

/// Ghia's `u` on `x = 0.5` (by `y`) and `v` on `y = 0.5` (by `x`) at Reynolds number `re`;
/// `None` for a Reynolds number without a table here.
pub fn ghia(re: u32) -> Option<[Vec<(f64, f64)>; 2]> {
    table_text(re).map(|t| t.map(reference))
}

/// One run's comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct CavityComparison {
    /// `(y, u)` of the run on `x = 0.5`, Ghia's points in order.
    pub u: Vec<(f64, f64)>,
    /// `(x, v)` on `y = 0.5`.
    pub v: Vec<(f64, f64)>,
    /// Largest `|u - u_Ghia|` and `|v - v_Ghia|` (lid speeds): two profiles' deviations, not a
    /// vector.
    pub max_deviation: [f64; 2],
    /// The step of the frame compared.
    pub step: usize,
    /// The Reynolds number of the table compared with.
    pub re: u32,
}

/// The last frame of `probe_<name>.csv` in `dir`: `(step, [(x, y, u, v)])`, `None` where a
/// value is missing (a cut file is refused).
fn last_frame(dir: &Path, name: &str) -> Result<(usize, Vec<[Option<f64>; 4]>)> {
    let path = dir.join(format!("probe_{name}.csv"));
    let rows = read_columns(&path, &["step", "x", "y", "u", "v"])?;
    let last = rows
        .iter()
        .filter_map(|r| r[0])
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))));
    let frame: Vec<[Option<f64>; 4]> = rows
        .iter()
        .filter(|r| r[0].is_some() && r[0] == last)
        .map(|r| [r[1], r[2], r[3], r[4]])
        .collect();
    match last {
        Some(step) if !frame.is_empty() => Ok((step as usize, frame)),
        _ => Err(Error::Argument {
            flag: path.display().to_string(),
            message: "no probe rows (not a cavity run?)".into(),
        }),
    }
}

/// `(coordinate, value)` of each point of a frame (`axis`, `value`: columns of `[x, y, u, v]`):
/// a missing or non-finite value fails the comparison, naming the point.
fn profile(
    dir: &Path,
    (name, step): (&str, usize),
    frame: &[[Option<f64>; 4]],
    (axis, value): (usize, usize),
) -> Result<Vec<(f64, f64)>> {
    const NAMES: [&str; 4] = ["x", "y", "u", "v"];
    frame
        .iter()
        .enumerate()
        .map(|(k, r)| match (r[axis], r[value]) {
            (Some(a), Some(b)) => Ok((a, b)),
            (a, _) => Err(Error::Validation {
                run: dir.join(format!("probe_{name}.csv")).display().to_string(),
                message: format!(
                    "step {step}, point {k} ({} = {}): {} is missing or not finite (NaN); \
                     no deviation can be measured",
                    NAMES[axis],
                    a.map_or("?".into(), |a| a.to_string()),
                    NAMES[value]
                ),
            }),
        })
        .collect()
}

/// Compares the run in `dir` (written by `cases/cavity.toml`) with Ghia's tables at Reynolds
/// number `re` (one of [`TABLES`]). A missing or non-finite probe value is an
/// [`Error::Validation`] naming the point.
pub fn compare(dir: &Path, re: u32) -> Result<CavityComparison> {
    let [gu, gv] = ghia(re).ok_or_else(|| Error::Argument {
        flag: "--re".into(),
        message: format!("Ghia's tables are for Re = {TABLES:?}, not {re}"),
    })?;
    let (nu, nv) = ("u_vertical_centreline", "v_horizontal_centreline");
    let (step, pu) = last_frame(dir, nu)?;
    let (step_v, pv) = last_frame(dir, nv)?;
    if pu.len() != gu.len() || pv.len() != gv.len() {
        return Err(Error::Argument {
            flag: dir.display().to_string(),
            message: format!(
                "probes have {} and {} points, Ghia's tables 17 and 17",
                pu.len(),
                pv.len()
            ),
        });
    }
    let u = profile(dir, (nu, step), &pu, (1, 2))?;
    let v = profile(dir, (nv, step_v), &pv, (0, 3))?;
    let dev = |run: &[(f64, f64)], g: &[(f64, f64)]| {
        run.iter()
            .zip(g)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0, f64::max)
    };
    Ok(CavityComparison {
        max_deviation: [dev(&u, &gu), dev(&v, &gv)],
        u,
        v,
        step,
        re,
    })
}

/// `cavity_u.png` and `cavity_v.png` in `out`: each run's profile (labelled) and Ghia's points.
pub fn plot(out: &Path, runs: &[(String, CavityComparison)]) -> Result<()> {
    let re = runs.first().map_or(100, |r| r.1.re);
    let [gu, gv] = ghia(re).expect("compared with a table");
    let sorted = |mut p: Vec<(f64, f64)>| {
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let panels = [
        ("u", gu, "y", SeriesLabelPosition::UpperLeft),
        ("v", gv, "x", SeriesLabelPosition::UpperRight),
    ];
    for (k, (name, reference, axis, legend)) in panels.into_iter().enumerate() {
        let mut curves: Vec<Curve> = runs
            .iter()
            .map(|(label, c)| Curve {
                label: label.clone(),
                points: sorted(if k == 0 { c.u.clone() } else { c.v.clone() }),
                guide: false,
            })
            .collect();
        curves.push(Curve {
            label: "Ghia, Ghia & Shin (1982)".into(),
            points: sorted(reference),
            guide: true,
        });
        let title =
            format!("lid-driven cavity, Re = {re}: {name} on the centre-line ({axis} along it)");
        let spec = PlotSpec {
            title: &title,
            x_label: axis,
            y_label: name,
            log_x: false,
            log_y: false,
            legend,
        };
        line_plot(&out.join(format!("cavity_{name}.png")), &spec, &curves)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_hold_seventeen_points_each_with_the_lid_and_the_walls() {
        for (re, u_min) in [(100, -0.21090), (1000, -0.38289)] {
            let [u, v] = ghia(re).expect("a table");
            assert_eq!((u.len(), v.len()), (17, 17));
            assert_eq!(u[0], (1.0, 1.0));
            assert_eq!(*u.last().unwrap(), (0.0, 0.0));
            assert_eq!(v[0], (1.0, 0.0));
            // Ghia's minimum of u on x = 0.5
            assert!(u.iter().any(|p| p.1 == u_min), "Re = {re}");
        }
        assert!(ghia(400).is_none());
    }
}
