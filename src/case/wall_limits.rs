//! What walls ask of the machine, estimated before a marker is placed: walls within reach of the
//! domain, markers not denser than [`MIN_MARKER_SPACING`] and not more than [`MAX_MARKERS`].

use crate::case::limits::sci;
use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::geometry::domain::Domain;
use crate::geometry::walls::Wall;

/// At most this many markers: the perimeter of the largest square box the particle limit
/// allows (7071 dx a side) takes 5.7e5 at the densest spacing; this leaves room for inner walls
/// and long thin boxes, at a few hundred bytes a marker.
pub const MAX_MARKERS: f64 = 4e6;
/// Markers at least this far apart (units of `dx`), given by `boundary.marker_spacing` or by
/// the points of a polyline: a particle makes images across every marker within its support,
/// so the cost grows as their inverse spacing (couette at N = 40: 3.6 times the default's
/// at 0.05 dx, 26 times at 0.01 dx) for no accuracy.
pub const MIN_MARKER_SPACING: f64 = 0.05;

/// Every wall lies within the domain, widened by the kernel support `support` on each side.
pub(crate) fn check_box(
    root: &Reader,
    walls: &[Wall],
    domain: &Domain,
    support: f64,
) -> Result<()> {
    for (i, wall) in walls.iter().enumerate() {
        let (lo, hi) = wall.shape.bounds();
        let out = (0..2).any(|a| lo[a] < domain.lo[a] - support || hi[a] > domain.hi[a] + support);
        if out {
            let msg = format!(
                "(`{}`) spans [{}, {}] to [{}, {}], beyond the domain {:?} to {:?} by more than \
                 the kernel support 2h = {}",
                wall.name,
                sci(lo.x),
                sci(lo.y),
                sci(hi.x),
                sci(hi.y),
                domain.lo.to_array(),
                domain.hi.to_array(),
                sci(support)
            );
            return Err(root.err(&format!("wall[{i}]"), msg));
        }
    }
    Ok(())
}

/// The markers `walls` will get at the spacing `spacing_dx * dx`: not denser than
/// [`MIN_MARKER_SPACING`] (the spacing itself and every polyline edge), not more than
/// [`MAX_MARKERS`] in all.
pub(crate) fn check_markers(root: &Reader, walls: &[Wall], spacing_dx: f64, dx: f64) -> Result<()> {
    if spacing_dx < MIN_MARKER_SPACING {
        let msg = format!(
            "{} dx: at least {MIN_MARKER_SPACING} dx (every marker within the support makes \
             images of every neighbour: denser markers cost more for no accuracy)",
            sci(spacing_dx)
        );
        return Err(root.err("boundary.marker_spacing", msg));
    }
    let spacing = spacing_dx * dx;
    let mut count = 0.0;
    for (i, wall) in walls.iter().enumerate() {
        match wall.shape.segments() {
            Some(segments) => {
                for (e, (a, b)) in segments.iter().enumerate() {
                    let len = (*b - *a).norm();
                    if len < MIN_MARKER_SPACING * dx {
                        let msg = format!(
                            "(`{}`) edge {e} from {:?} is {} long, {} dx: at least \
                             {MIN_MARKER_SPACING} dx (a marker sits at every point; merge them)",
                            wall.name,
                            a.to_array(),
                            sci(len),
                            sci(len / dx)
                        );
                        return Err(root.err(&format!("wall[{i}].points"), msg));
                    }
                    count += (len / spacing).ceil() + 1.0;
                }
            }
            None => count += (wall.shape.length() / spacing).ceil() + 1.0,
        }
    }
    if count > MAX_MARKERS {
        let msg = format!(
            "{} dx gives about {} markers on the walls; at most {}",
            sci(spacing_dx),
            sci(count),
            sci(MAX_MARKERS)
        );
        return Err(root.err("boundary.marker_spacing", msg));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::case::case_settings::CaseSettings;
    use std::path::Path;

    /// The limits leave every shipped case and test case alone.
    #[test]
    fn shipped_cases_pass_the_limits() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for dir in ["cases", "tests/cases"] {
            for entry in std::fs::read_dir(root.join(dir)).unwrap() {
                let path = entry.unwrap().path();
                if path.extension().is_some_and(|e| e == "toml") {
                    let cfg = CaseSettings::load(&path, &[]);
                    assert!(cfg.is_ok(), "{}: {}", path.display(), cfg.unwrap_err());
                }
            }
        }
    }
}
