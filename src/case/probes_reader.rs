//! `[[probe]]`: named points, or `count` points evenly from `from` to `to`, where the fields
//! are sampled at every output step (`io::probes`).

use crate::case::toml_reader::Reader;
use crate::error::Result;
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

/// Reads every `[[probe]]`; points must lie in the box.
pub(crate) fn read_probes(root: &mut Reader, domain: &Domain) -> Result<Vec<Probe>> {
    let mut probes: Vec<Probe> = Vec::new();
    for mut sec in root.sections("probe")? {
        let name = sec.string("name")?.unwrap_or_default();
        let safe = |c: char| c.is_ascii_alphanumeric() || "_-".contains(c);
        if name.is_empty() || !name.chars().all(safe) {
            let msg = "give a name of letters, digits, '_' and '-' (it names probe_<name>.csv)";
            return Err(sec.err("name", msg));
        }
        if probes.iter().any(|p| p.name == name) {
            return Err(sec.err("name", format!("a second probe named {name:?}")));
        }
        let points = if sec.has("points") {
            for k in ["from", "to", "count"] {
                if sec.has(k) {
                    return Err(sec.err(k, "give points, or from, to and count, not both"));
                }
            }
            sec.points("points")?
        } else {
            let (from, to) = (sec.vec2("from", None)?, sec.vec2("to", None)?);
            let count = sec.usize("count", None, 2)?;
            (0..count)
                .map(|i| from + (to - from) * (i as f64 / (count - 1) as f64))
                .collect()
        };
        let outside = points.iter().position(|p| {
            (0..2).any(|a| !(domain.lo[a]..=domain.hi[a]).contains(&p.to_array()[a]))
        });
        if let Some(i) = outside {
            let msg = format!(
                "point {i} at {:?} is outside the domain box",
                points[i].to_array()
            );
            return Err(sec.err("points", msg));
        }
        sec.finish()?;
        probes.push(Probe { name, points });
    }
    Ok(probes)
}
