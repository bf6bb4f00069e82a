//! The maxima of a sampled periodic signal (a lift or drag history), each refined by the
//! parabola through its sample and the two beside it, so that the peak's time and value do
//! not depend on where the samples fall to first order in the spacing.

/// A local maximum of a sampled signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// When (the parabola's vertex).
    pub t: f64,
    /// Its value there.
    pub value: f64,
}

/// The local maxima of `values` sampled at increasing times `t` that stand above the mean of
/// the record's second half (a signal oscillating about it; wiggles below it are not maxima
/// of the oscillation), in time order.
pub fn peaks(t: &[f64], values: &[f64]) -> Vec<Peak> {
    let n = t.len().min(values.len());
    if n < 3 {
        return Vec::new();
    }
    let half = &values[n / 2..n];
    let mean = half.iter().sum::<f64>() / half.len() as f64;
    (1..n - 1)
        .filter(|&k| values[k] > values[k - 1] && values[k] >= values[k + 1] && values[k] > mean)
        .map(|k| {
            vertex(
                [t[k - 1], t[k], t[k + 1]],
                [values[k - 1], values[k], values[k + 1]],
            )
        })
        .collect()
}

/// The vertex of the parabola through three points (the middle sample when they are on a
/// line or the parabola opens upwards).
fn vertex(t: [f64; 3], v: [f64; 3]) -> Peak {
    let (h0, h1) = (t[1] - t[0], t[2] - t[1]);
    let (d0, d2) = (v[0] - v[1], v[2] - v[1]);
    // v = a s^2 + b s + v1 with s = t - t1 through (-h0, d0) and (h1, d2)
    let a = (d0 * h1 + d2 * h0) / (h0 * h1 * (h0 + h1));
    let b = (d2 - a * h1 * h1) / h1;
    if a.is_nan() || a >= 0.0 {
        return Peak {
            t: t[1],
            value: v[1],
        };
    }
    let s = -b / (2.0 * a);
    Peak {
        t: t[1] + s,
        value: v[1] - b * b / (4.0 * a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_parabola_s_vertex_is_exact() {
        // v = 2 - 3 (t - 0.4)^2 on uneven samples
        let f = |t: f64| 2.0 - 3.0 * (t - 0.4) * (t - 0.4);
        let p = vertex([0.1, 0.5, 0.6], [f(0.1), f(0.5), f(0.6)]);
        assert!(
            (p.t - 0.4).abs() < 1e-14 && (p.value - 2.0).abs() < 1e-14,
            "{p:?}"
        );
    }

    /// A sine of frequency 0.3 and amplitude 1 about 3 sampled 20 times a period: the peaks'
    /// spacing is the period to the parabola's error (O(h^2) of the phase, here below 1e-4 of
    /// the period), their values 1 to O(h^2) of the curvature (here below 1e-4).
    #[test]
    fn the_peaks_of_a_sine_give_its_period_and_amplitude() {
        let (f, dt) = (0.3, 1.0 / (0.3 * 20.0));
        let t: Vec<f64> = (0..200).map(|k| 0.013 + k as f64 * dt).collect();
        let v: Vec<f64> = t.iter().map(|t| 3.0 + (2.0 * PI * f * t).sin()).collect();
        let p = peaks(&t, &v);
        assert_eq!(p.len(), 10);
        for w in p.windows(2) {
            let period = w[1].t - w[0].t;
            assert!((period * f - 1.0).abs() < 1e-4, "period {period}");
        }
        assert!(p.iter().all(|p| (p.value - 4.0).abs() < 1e-3), "{p:?}");
    }

    #[test]
    fn wiggles_below_the_mean_are_not_peaks() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let v = [0.0, -0.5, -0.4, -0.6, 1.0, 0.0, -1.0];
        let p = peaks(&t, &v);
        assert_eq!(p.len(), 1);
        assert!((p[0].t - 4.0).abs() < 0.5);
    }
}
