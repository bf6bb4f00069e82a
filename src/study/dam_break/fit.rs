//! What a dam-break front is judged by (issue 19): its speed `dZ/dT` over the run-out, where
//! the measurements agree with each other, and its distance from a measurement after one
//! fitted start offset `dT`, which absorbs the experiment's release (a gate that takes time
//! to lift, a contact line) that a simulation released at once does not have.

use super::FrontPoint;

/// The `T` over which the speed is the least-squares slope of `Z(T)`.
pub const SPEED_RANGE: (f64, f64) = (1.5, 2.9);

/// The `T` over which the front shifted by `dT` is compared with a measurement.
pub const OFFSET_RANGE: (f64, f64) = (0.85, 2.9);

/// The largest `|dT|` searched.
const MAX_OFFSET: f64 = 1.0;

/// The least-squares slope `dZ/dT` of the front `points` (`(T, Z)` of every step), sampled
/// every `SPEED_SAMPLE` in `T` (linear between steps) over `SPEED_RANGE`, if the run covers at
/// least half the range.
pub fn speed(points: &[(f64, f64)]) -> Option<f64> {
    let t0 = points.first()?.0.max(SPEED_RANGE.0);
    let t1 = points.last()?.0.min(SPEED_RANGE.1);
    if t1 - t0 < 0.5 * (SPEED_RANGE.1 - SPEED_RANGE.0) {
        return None;
    }
    // on a uniform grid in T: adaptive steps would weigh densely stepped stretches more
    let m = ((t1 - t0) / SPEED_SAMPLE).ceil() as usize;
    let inside: Vec<(f64, f64)> = (0..=m)
        .map(|k| t0 + (t1 - t0) * k as f64 / m as f64)
        .map(|t| (t, super::interpolate(points, t)))
        .collect();
    let n = inside.len() as f64;
    let mean_t = inside.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_z = inside.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut tz, mut tt) = (0.0, 0.0);
    for (t, z) in inside {
        tz += (t - mean_t) * (z - mean_z);
        tt += (t - mean_t) * (t - mean_t);
    }
    Some(tz / tt)
}

/// The spacing in `T` of the samples the speed is fitted to.
const SPEED_SAMPLE: f64 = 1e-3;

/// A run's front against one measurement after a start offset.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetFit {
    /// `Martin & Moyce` or `Koshizuka & Oka`.
    pub source: &'static str,
    /// The offset: the run's `Z(T - dT)` is compared with the measured `Z(T)`.
    pub dt: f64,
    /// Each measurement in `OFFSET_RANGE` against the shifted run.
    pub points: Vec<FrontPoint>,
}

impl OffsetFit {
    /// The largest `|Z_run(T - dT) - Z| / Z` of the points.
    pub fn worst(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.deviation().abs())
            .fold(0.0, f64::max)
    }
}

/// The offset `dT` in `[-1, 1]` that minimises the sum of squared relative deviations of the
/// run's `front` (`(T, Z)` of every step), shifted to `Z(T - dT)`, from the `measured` points
/// in `OFFSET_RANGE`: a scan in steps of 1e-3, then golden sections to 1e-7 around the best.
/// `None` if fewer than two measurements are in range or the run does not cover them under
/// any offset.
pub fn offset(
    source: &'static str,
    front: &[(f64, f64)],
    measured: &[(f64, f64)],
) -> Option<OffsetFit> {
    let inside: Vec<(f64, f64)> = measured
        .iter()
        .copied()
        .filter(|p| (OFFSET_RANGE.0..=OFFSET_RANGE.1).contains(&p.0))
        .collect();
    let (first, last) = (inside.first()?.0, inside.last()?.0);
    let (t0, t1) = (front.first()?.0, front.last()?.0);
    // every shifted T - dT inside the run: last - t1 <= dT <= first - t0
    let lo = (last - t1).max(-MAX_OFFSET);
    let hi = (first - t0).min(MAX_OFFSET);
    if inside.len() < 2 || lo > hi {
        return None;
    }
    let cost = |dt: f64| -> f64 {
        inside
            .iter()
            .map(|&(t, z)| (super::interpolate(front, t - dt) / z - 1.0).powi(2))
            .sum()
    };
    let dt = minimise(cost, lo, hi);
    let points = inside
        .iter()
        .map(|&(t, z)| FrontPoint {
            source,
            t,
            measured: z,
            computed: super::interpolate(front, t - dt),
        })
        .collect();
    Some(OffsetFit { source, dt, points })
}

/// The minimiser of `f` on `[lo, hi]`: the best of a scan in steps of 1e-3, refined by golden
/// sections over the scan's neighbouring steps.
fn minimise(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let steps = ((hi - lo) / 1e-3).ceil().max(1.0) as usize;
    let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
    let best = (0..=steps)
        .map(|k| (k, f(at(k))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(k, _)| k);
    let (mut a, mut b) = (at(best.saturating_sub(1)), at((best + 1).min(steps)));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-7 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight front `Z = 1 + 1.3 T` has speed 1.3; sampled at 0.01.
    fn line(t_end: f64) -> Vec<(f64, f64)> {
        (0..=(t_end * 100.0) as usize)
            .map(|k| {
                let t = k as f64 / 100.0;
                (t, 1.0 + 1.3 * t)
            })
            .collect()
    }

    #[test]
    fn the_speed_of_a_straight_front_is_its_slope() {
        let s = speed(&line(3.0)).unwrap();
        assert!((s - 1.3).abs() < 1e-12, "{s}");
        // a run that stops before the range is half covered has no speed
        assert_eq!(speed(&line(2.1)), None);
    }

    #[test]
    fn the_offset_of_a_delayed_front_is_found() {
        // the measurement is the run's front 0.25 later: Z_m(T) = Z_run(T - 0.25)
        let run = line(3.2);
        let measured: Vec<(f64, f64)> = [0.9, 1.2, 2.0, 2.5, 2.9]
            .iter()
            .map(|&t| (t, 1.0 + 1.3 * (t - 0.25)))
            .collect();
        let fit = offset("test", &run, &measured).unwrap();
        assert!((fit.dt - 0.25).abs() < 1e-6, "{}", fit.dt);
        assert!(fit.worst() < 1e-6, "{}", fit.worst());
        assert_eq!(fit.points.len(), 5);
    }

    #[test]
    fn no_offset_without_two_measurements_in_range() {
        assert_eq!(offset("test", &line(3.0), &[(1.0, 2.0)]), None);
        assert_eq!(offset("test", &[], &[(1.0, 2.0), (2.0, 3.0)]), None);
    }
}
