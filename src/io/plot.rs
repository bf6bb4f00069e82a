//! PNG line plots for the error study (plotters, with the font shipped in `assets/`).

use crate::error::{Error, Result};
use crate::io::output::write_atomic;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, KeyPointWeight};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the shipped font assets/DejaVuSans.ttf is invalid"));
    });
}

/// One labelled curve.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Draw as a dashed grey guide line instead of a coloured series.
    pub guide: bool,
}

/// What the plot looks like.
#[derive(Debug, Clone)]
pub struct PlotSpec<'a> {
    /// Title on top.
    pub title: &'a str,
    /// X axis label.
    pub x_label: &'a str,
    /// Y axis label.
    pub y_label: &'a str,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Where the legend goes (pick an empty corner).
    pub legend: SeriesLabelPosition,
}

/// Distinct, readable line colours (the "tab10" set).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn bounds(curves: &[Curve], axis: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let vals = curves
        .iter()
        .flat_map(|c| c.points.iter().map(&axis))
        .filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12);
    (lo - pad, hi + pad)
}

/// Draws `curves` to the PNG file `path` (written atomically).
pub fn line_plot(path: &Path, spec: &PlotSpec, curves: &[Curve]) -> Result<()> {
    register_font();
    let tmp = path.with_extension("tmp.png");
    draw(&tmp, spec, curves).map_err(|e| Error::Io {
        path: path.into(),
        source: std::io::Error::other(e.to_string()),
    })?;
    let bytes = std::fs::read(&tmp).map_err(|e| Error::Io {
        path: tmp.clone(),
        source: e,
    })?;
    let _ = std::fs::remove_file(&tmp);
    write_atomic(path, &bytes)
}

type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// An axis drawn linearly in `log10(value)` for a log axis, with its grid at decades (bold) and
/// at 2..9 times a decade (light), or a plain linear axis.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if !self.log {
            return RangedCoordf64::from(self.lo..self.hi).key_points(hint);
        }
        let light = matches!(hint.weight(), KeyPointWeight::Any);
        // a range narrower than two decades also labels 2 and 5 times each decade
        let narrow = self.hi - self.lo < 2.0;
        let mut pts = Vec::new();
        for d in (self.lo.floor() as i32)..=(self.hi.ceil() as i32) {
            for m in 1..=9 {
                if m == 1 || light || (narrow && (m == 2 || m == 5)) {
                    pts.push(d as f64 + (m as f64).log10());
                }
            }
        }
        pts.retain(|p| *p >= self.lo && *p <= self.hi);
        pts
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Maps a value onto the drawn (linear) axis: `log10` for a log axis.
fn to_axis(v: f64, log: bool) -> f64 {
    if log {
        v.log10()
    } else {
        v
    }
}

/// Labels a tick of the drawn axis with the value it stands for (`1e-3`, `2e-3`, ...).
fn tick_label(v: f64, log: bool) -> String {
    if log {
        format!("{:.0e}", 10f64.powf(v))
    } else {
        format!("{v:.2}")
    }
}

fn draw(path: &Path, spec: &PlotSpec, curves: &[Curve]) -> DrawResult {
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    // log axes are drawn as linear axes of log10(value), labelled with the value
    let drawn: Vec<Curve> = curves
        .iter()
        .map(|c| Curve {
            points: c
                .points
                .iter()
                .filter(|p| (!spec.log_x || p.0 > 0.0) && (!spec.log_y || p.1 > 0.0))
                .map(|p| (to_axis(p.0, spec.log_x), to_axis(p.1, spec.log_y)))
                .collect(),
            ..c.clone()
        })
        .collect();
    let (x0, x1) = bounds(&drawn, |p| p.0);
    let (y0, y1) = bounds(&drawn, |p| p.1);
    let mut chart = ChartBuilder::on(&root)
        .caption(spec.title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(
            Axis {
                lo: x0,
                hi: x1,
                log: spec.log_x,
            },
            Axis {
                lo: y0,
                hi: y1,
                log: spec.log_y,
            },
        )?;
    let (lx, ly) = (spec.log_x, spec.log_y);
    chart
        .configure_mesh()
        .x_desc(spec.x_label)
        .y_desc(spec.y_label)
        .x_label_formatter(&|v| tick_label(*v, lx))
        .y_label_formatter(&|v| tick_label(*v, ly))
        .label_style(("sans-serif", 18))
        .bold_line_style(BLACK.mix(0.25))
        .light_line_style(BLACK.mix(0.08))
        .draw()?;
    series(&mut chart, &drawn, spec.legend.clone())?;
    root.present()?;
    Ok(())
}

fn series<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    curves: &[Curve],
    legend: SeriesLabelPosition,
) -> DrawResult
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let mut index = 0;
    for c in curves {
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if c.guide {
            let style = ShapeStyle::from(&BLACK.mix(0.5)).stroke_width(2);
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, style))?
                .label(c.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
            continue;
        }
        // colour, dash and marker all change from curve to curve, so that curves that
        // coincide stay visible: odd curves dashed, markers circle / triangle / cross,
        // filled then hollow
        let i = index;
        index += 1;
        let col = COLOURS[i % COLOURS.len()].to_rgba();
        let style = ShapeStyle::from(&col).stroke_width(2);
        let series = if i % 2 == 1 {
            chart.draw_series(DashedLineSeries::new(pts.clone(), 12, 6, style))?
        } else {
            chart.draw_series(LineSeries::new(pts.clone(), style))?
        };
        series
            .label(c.label.clone())
            .legend(move |(x, y)| marker(i, (x + 10, y), style));
        chart.draw_series(pts.into_iter().map(|p| marker(i, p, style)))?;
    }
    chart
        .configure_series_labels()
        .position(legend)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .draw()?;
    Ok(())
}

/// Marker `i` of the series: circle, triangle, cross; filled for the first three, then hollow.
fn marker<DB, C>(i: usize, at: C, style: ShapeStyle) -> DynElement<'static, DB, C>
where
    DB: DrawingBackend,
    C: Clone + 'static,
{
    let style = if (i / 3).is_multiple_of(2) {
        style.filled()
    } else {
        style
    };
    match i % 3 {
        0 => Circle::new(at, 5, style).into_dyn(),
        1 => TriangleMarker::new(at, 6, style).into_dyn(),
        _ => Cross::new(at, 5, style).into_dyn(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png() {
        let dir = std::env::temp_dir().join(format!("isph-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.png");
        let curves = vec![
            Curve {
                label: "a".into(),
                points: vec![(1.0, 1e-3), (2.0, 1e-4), (3.0, 5e-4)],
                guide: false,
            },
            Curve {
                label: "slope".into(),
                points: vec![(1.0, 1e-3), (3.0, 1e-4)],
                guide: true,
            },
        ];
        for (lx, ly) in [(false, true), (true, true), (true, false), (false, false)] {
            let spec = PlotSpec {
                title: "test",
                x_label: "k",
                y_label: "error",
                log_x: lx,
                log_y: ly,
                legend: SeriesLabelPosition::UpperRight,
            };
            line_plot(&p, &spec, &curves).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
