//! Probes: fields sampled at named points (or evenly along named lines) at every output step,
//! each to `probe_<name>.csv`, by the least-squares fit of `sph::sampling` (like DualSPHysics'
//! MeasureTool). Values are dimensionless.

pub use crate::case::probes_reader::Probe;
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::io::history::csv_field;
use crate::sph::kernel::CubicSpline;
use crate::sph::sampling::{around, fit};

/// The probe's CSV header.
pub const PROBE_HEADER: &str = "step,t,point,x,y,u,v,p\n";

/// `(u, v, p)` at each point of `probe` (NaN where the fit fails: no fluid around the point).
pub fn sample(
    probe: &Probe,
    pos: &[Vec2],
    vel: &[Vec2],
    pressure: &[f64],
    domain: &Domain,
    kernel: &CubicSpline,
) -> Vec<[f64; 3]> {
    let cells = CellList::new(pos.to_vec(), domain, kernel.support());
    let (ux, uy): (Vec<f64>, Vec<f64>) = vel.iter().map(|u| (u.x, u.y)).unzip();
    probe
        .points
        .iter()
        .map(|z| {
            let near = around(&cells, pos.len(), kernel, *z);
            let value = |f: &[f64]| fit(&near, kernel.h(), f, None).map_or(f64::NAN, |q| q[0]);
            [value(&ux), value(&uy), value(pressure)]
        })
        .collect()
}

/// CSV rows of one sampling; a value the fit could not give (NaN) is an empty field.
pub fn probe_rows(step: usize, t: f64, probe: &Probe, values: &[[f64; 3]]) -> String {
    probe
        .points
        .iter()
        .zip(values)
        .enumerate()
        .map(|(k, (z, v))| {
            let [u, v, p] = v.map(|x| csv_field(Some(x)));
            format!("{step},{t:.9e},{k},{:.9e},{:.9e},{u},{v},{p}\n", z.x, z.y)
        })
        .collect()
}
