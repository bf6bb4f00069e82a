//! `[[probe]]`: named points, or `count` points evenly from `from` to `to`, where the fields
//! are sampled at every output step (`io::probes`).

use crate::case::flow::FlowSpec;
use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;

/// One named probe.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// Name (the file is `probe_<name>.csv`).
    pub name: String,
    /// Where it samples.
    pub points: Vec<Vec2>,
}

/// At most this many probe points over all probes: each is an SPH fit at every output step.
pub const MAX_PROBE_POINTS: usize = 100_000;

/// Reads every `[[probe]]`: at most [`MAX_PROBE_POINTS`] points in all, each in the box and,
/// unless the fluid has a free surface (it moves: a point may be dry for a while), within one
/// spacing `dx` of a particle of the initial lattice: inside the fluid or on its walls, never
/// inside a solid, where the fields would be extrapolated.
pub(crate) fn read_probes(root: &mut Reader, flow: &FlowSpec, dx: f64) -> Result<Vec<Probe>> {
    let mut probes: Vec<Probe> = Vec::new();
    let mut lattice = None;
    let mut total = 0;
    for mut sec in root.sections("probe")? {
        let name = probe_name(&mut sec, &probes)?;
        let points = probe_points(&mut sec, MAX_PROBE_POINTS - total)?;
        total += points.len();
        check_in_box(&sec, &points, &flow.domain)?;
        if !flow.free_surface {
            let cells = lattice.get_or_insert_with(|| {
                let nodes = flow.region.fill(&flow.domain, dx);
                CellList::new(nodes, &flow.domain, dx)
            });
            check_near_fluid(&sec, &points, cells, dx)?;
        }
        sec.finish()?;
        probes.push(Probe { name, points });
    }
    Ok(probes)
}

fn probe_name(sec: &mut Reader, probes: &[Probe]) -> Result<String> {
    let name = sec.string("name")?.unwrap_or_default();
    let safe = |c: char| c.is_ascii_alphanumeric() || "_-".contains(c);
    if name.is_empty() || !name.chars().all(safe) {
        let msg = "give a name of letters, digits, '_' and '-' (it names probe_<name>.csv)";
        return Err(sec.err("name", msg));
    }
    if probes.iter().any(|p| p.name == name) {
        return Err(sec.err("name", format!("a second probe named {name:?}")));
    }
    Ok(name)
}

/// `points`, or `count` points evenly from `from` to `to`; at most `room` of them.
fn probe_points(sec: &mut Reader, room: usize) -> Result<Vec<Vec2>> {
    let too_many = |count: usize| {
        format!(
            "{count} points, but all probes together may hold at most {MAX_PROBE_POINTS} \
             (each is a fit at every output step)"
        )
    };
    if sec.has("points") {
        for k in ["from", "to", "count"] {
            if sec.has(k) {
                return Err(sec.err(k, "give points, or from, to and count, not both"));
            }
        }
        let points = sec.points("points")?;
        if points.is_empty() {
            return Err(sec.err("points", "is empty: give at least one point"));
        }
        if points.len() > room {
            return Err(sec.err("points", too_many(points.len())));
        }
        return Ok(points);
    }
    let (from, to) = (sec.vec2("from", None)?, sec.vec2("to", None)?);
    let count = sec.usize("count", None, 2)?;
    if count > room {
        return Err(sec.err("count", too_many(count)));
    }
    Ok((0..count)
        .map(|i| from + (to - from) * (i as f64 / (count - 1) as f64))
        .collect())
}

fn check_in_box(sec: &Reader, points: &[Vec2], domain: &Domain) -> Result<()> {
    let outside = points
        .iter()
        .position(|p| (0..2).any(|a| !(domain.lo[a]..=domain.hi[a]).contains(&p[a])));
    match outside {
        Some(i) => {
            let msg = format!(
                "point {i} at {:?} is outside the domain box",
                points[i].to_array()
            );
            Err(sec.err("points", msg))
        }
        None => Ok(()),
    }
}

/// Every point within `dx` of a lattice node of the fluid.
fn check_near_fluid(sec: &Reader, points: &[Vec2], fluid: &CellList, dx: f64) -> Result<()> {
    let dry = points.iter().position(|p| {
        let mut near = false;
        fluid.for_each_within(*p, dx, |_, _| near = true);
        !near
    });
    match dry {
        Some(i) => {
            let msg = format!(
                "point {i} at {:?} is not in the fluid: no particle within one spacing dx = \
                 {dx:.4e} of it (inside a solid, or off the fluid region)",
                points[i].to_array()
            );
            Err(sec.err(if sec.has("points") { "points" } else { "from" }, msg))
        }
        None => Ok(()),
    }
}
