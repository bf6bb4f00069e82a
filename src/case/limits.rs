//! What a case may ask of the machine: particles, memory and steps, estimated before anything is
//! allocated, so that a run that cannot finish is refused up front with the estimate.

use crate::case::case_settings::CaseSettings;
use crate::case::toml_reader::Reader;
use crate::error::{Error, Result};
use crate::expression::Expression;
use crate::geometry::domain::Domain;
use crate::geometry::region::Region;
use crate::geometry::shapes::Shape;
use crate::geometry::vec2::Vec2;
use std::io::Read;
use std::path::Path;

/// At most this many bytes in a case file (4 MiB: a wall of 1e5 points takes 2.5 MB).
pub const MAX_CASE_BYTES: u64 = 4 * 1024 * 1024;

/// At most this many fluid particles.
pub const MAX_PARTICLES: f64 = 5.0e7;
/// At most this many time steps.
pub const MAX_STEPS: f64 = 1.0e7;
/// Memory a run may plan for (bytes): 20 GiB of the project machine's 24.
pub const MAX_BYTES: f64 = 20.0 * 1024.0 * 1024.0 * 1024.0;
/// At least this `k = h/dx`: the support `2h` then holds the 8 lattice neighbours at `dx` and
/// `sqrt(2) dx`. Below it the error grows fast: Poiseuille at N = 40, t = 0.025 is wrong by
/// 1.1 % at k = 1.0, 2.0 % at 0.9, 17.5 % at 0.8, and fails at 0.6 (at 0.50000001 the error
/// was 10 times the solution).
pub const MIN_K: f64 = 1.0;
/// At most this `k`: about `pi (2k)^2 = 1257` neighbours per particle, and a smoothing error
/// `(k dx)^2` that needs 10 times the particles of `k = 1` for the same accuracy.
pub const MAX_K: f64 = 10.0;

/// Bytes per particle: fields, positions and cells (about 1 KiB), plus per neighbour a pair
/// (32 B), three matrix entries and their IC(0) factors (about 100 B) and images (about 30 B).
pub fn bytes_per_particle(k: f64) -> f64 {
    let neighbours = std::f64::consts::PI * (2.0 * k) * (2.0 * k);
    1024.0 + 160.0 * neighbours
}

/// An upper bound of the particle count: the domain's area over `dx^2`.
pub fn particle_bound(domain: &Domain, dx: f64) -> f64 {
    domain.length(0) * domain.length(1) / (dx * dx)
}

/// Refuses a resolution and kernel that cannot run: `k` too small to hold neighbours, too many
/// particles, or more memory than the machine has.
pub(crate) fn check_size(root: &Reader, domain: &Domain, n: usize, k: f64) -> Result<()> {
    if !(MIN_K..=MAX_K).contains(&k) {
        let msg = format!(
            "must be in [{MIN_K}, {MAX_K}] (the support 2h = 2 k dx must hold the nearest 8 \
             neighbours, and not thousands), got {}",
            sci(k)
        );
        return Err(root.err("kernel.k", msg));
    }
    let dx = 1.0 / n as f64;
    let particles = particle_bound(domain, dx);
    if particles > MAX_PARTICLES {
        let msg = format!(
            "n = {n} gives up to {particles:.3e} particles; at most {MAX_PARTICLES:.0e} can run"
        );
        return Err(root.err("resolution.n", msg));
    }
    let bytes = particles * bytes_per_particle(k);
    if bytes > MAX_BYTES {
        let msg = format!(
            "n = {n}, k = {} need about {:.1} GiB ({particles:.3e} particles with {:.0} \
             neighbours each); at most {:.0} GiB",
            sci(k),
            bytes / 1024f64.powi(3),
            std::f64::consts::PI * 4.0 * k * k,
            MAX_BYTES / 1024f64.powi(3)
        );
        return Err(root.err("resolution.n", msg));
    }
    Ok(())
}

/// At most this many point-in-shape tests (a polygon of `V` vertices counting `V`) to fill the
/// lattice: about a minute's work, done again in the set-up checks and for images each step.
pub const MAX_SHAPE_TESTS: f64 = 1e10;

/// Refuses `[[fluid]]` parts whose point tests over the lattice would exceed
/// [`MAX_SHAPE_TESTS`] (a polygon of 1e5 vertices on a 1000 x 1000 lattice).
pub(crate) fn check_fluid(root: &Reader, region: &Region, domain: &Domain, n: usize) -> Result<()> {
    let cost: f64 = region
        .parts
        .iter()
        .map(|(shape, _)| match shape {
            Shape::Polygon { vertices } => vertices.len() as f64,
            _ => 1.0,
        })
        .sum();
    let particles = particle_bound(domain, 1.0 / n as f64);
    if cost * particles > MAX_SHAPE_TESTS {
        let msg = format!(
            "{} parts with {} vertices in all on up to {} lattice nodes: {} point tests; at \
             most {} (fewer vertices or parts, or a lower resolution.n)",
            region.parts.len(),
            sci(cost),
            sci(particles),
            sci(cost * particles),
            sci(MAX_SHAPE_TESTS)
        );
        return Err(root.err("fluid", msg));
    }
    Ok(())
}

/// The text of the case file `path`, of at most [`MAX_CASE_BYTES`]: no more than one byte
/// beyond is read, so `/dev/zero` or a huge file is refused without filling the memory.
pub fn read_case_file(path: &Path) -> Result<String> {
    let bad = |message: String| Error::CaseFile {
        path: path.into(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_CASE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(e.to_string()))?;
    if bytes.len() as u64 > MAX_CASE_BYTES {
        let mib = MAX_CASE_BYTES / (1024 * 1024);
        return Err(bad(format!("larger than {mib} MiB: not a case file")));
    }
    String::from_utf8(bytes).map_err(|e| bad(format!("not UTF-8 text: {e}")))
}

/// `x` in `%e` style: exactly when that is short (`5.0000001e-1`, `1e300`), else with four
/// significant digits (`1e-7` for `1.0000000000000001e-7`).
pub fn sci(x: f64) -> String {
    let exact = format!("{x:e}");
    if exact.len() <= 14 {
        return exact;
    }
    let text = format!("{x:.3e}");
    match text.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => text,
    }
}

/// Refuses more than [`MAX_STEPS`] steps.
pub(crate) fn check_steps(root: &Reader, key: &str, t_end: f64, dt: f64) -> Result<()> {
    let steps = t_end / dt;
    if steps.is_nan() || steps > MAX_STEPS {
        let msg = format!(
            "t_end / dt = {steps:.3e} steps; at most {MAX_STEPS:.0e} (raise dt or lower t_end)"
        );
        return Err(root.err(key, msg));
    }
    Ok(())
}

/// Refuses an adaptive run that needs more than [`MAX_STEPS`] steps at least: each step is at
/// most `dt`, `C dx / max|u|` with `max|u|` at least the reference velocity 1 (a flow from rest
/// is driven to speeds of order 1, as for `time.cfl`) and `C_g sqrt(h / max|f|)` with the force
/// and gravity at `t = 0`. The key is that of the condition that binds.
pub(crate) fn check_adaptive_steps(root: &Reader, cfg: &CaseSettings) -> Result<()> {
    let Some(rule) = cfg.adaptive else {
        return Ok(());
    };
    let (dx, h, g) = (cfg.dx(), cfg.k * cfg.dx(), cfg.gravity_dimensionless());
    let nodes = cfg.flow.region.fill(&cfg.flow.domain, dx);
    let at = |e: Option<&Expression>, p: Vec2| e.map_or(0.0, |e| e.eval(p.x, p.y, 0.0));
    let init = cfg.flow.initial.as_ref();
    let force = cfg.flow.forcing.as_ref();
    let (mut speed, mut accel) = (1.0f64, 0.0f64);
    for p in &nodes {
        let u = (at(init.map(|i| &i.u), *p), at(init.map(|i| &i.v), *p));
        speed = speed.max(u.0.hypot(u.1));
        let f = (
            at(force.map(|f| &f[0]), *p),
            at(force.map(|f| &f[1]), *p) - g,
        );
        accel = accel.max(f.0.hypot(f.1));
    }
    let advective = rule.cfl * dx / speed;
    let wave = if accel > 0.0 {
        rule.gravity_wave * (h / accel).sqrt()
    } else {
        f64::INFINITY
    };
    let (key, dt, what) = if advective <= wave {
        let what = format!(
            "C dx / max|u| = {} (max|u| = {})",
            sci(advective),
            sci(speed)
        );
        ("time.cfl", advective, what)
    } else {
        let what = format!(
            "C_g sqrt(h / max|f|) = {} (max|f| = {})",
            sci(wave),
            sci(accel)
        );
        ("time.gravity_wave", wave, what)
    };
    let steps = cfg.t_end / dt.min(cfg.dt);
    if steps.is_nan() || steps > MAX_STEPS {
        let msg = format!(
            "the adaptive step is at most {what}: at least {} steps to t_end = {}; at most \
             {MAX_STEPS:.0e}",
            sci(steps),
            sci(cfg.t_end)
        );
        return Err(root.err(key, msg));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_in_e_style() {
        assert_eq!(sci(1.0000000000000001e-7), "1e-7");
        assert_eq!(sci(1.25e-9), "1.25e-9");
        assert_eq!(sci(1e300), "1e300");
        assert_eq!(sci(-0.012345), "-1.2345e-2");
        assert_eq!(sci(-0.01234567891234), "-1.235e-2");
        assert_eq!(sci(0.50000001), "5.0000001e-1");
        assert_eq!(sci(f64::INFINITY), "inf");
    }

    #[test]
    fn a_million_particles_fit_and_a_billion_do_not() {
        let unit = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [true; 2],
        };
        assert!((particle_bound(&unit, 1e-3) - 1e6).abs() < 1e-3);
        // measured (issue 9): 1.5 GB peak for 204,800 particles at k = 1.547, 7.3 kB each
        let per = bytes_per_particle(1.547);
        assert!(
            per > 0.5 * 7.3e3 && per < 2.0 * 7.3e3,
            "{per} bytes per particle"
        );
        assert!(particle_bound(&unit, 1e-5) > MAX_PARTICLES);
    }
}
