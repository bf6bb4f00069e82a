//! Set-up checks of a free-surface case (METHOD.md §8): the detection flags some particle of the
//! initial fluid (else exit 2, naming the threshold), and a warning where fluid under gravity
//! stands above nothing (no wall below it and no periodic `y`: it will fall freely).

use crate::case::flow::FlowSpec;
use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::geometry::vec2::Vec2;
use crate::sph::free_surface::{Surface, SurfaceParams};
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbourhood::Neighbourhood;

/// The surface of the initial lattice of `f` (spacing `dx`, kernel `h = k dx`) must not be
/// empty.
pub(crate) fn check_detection(
    root: &Reader,
    f: &FlowSpec,
    params: Option<SurfaceParams>,
    dx: f64,
    k: f64,
) -> Result<()> {
    let Some(params) = params else {
        return Ok(());
    };
    let pos = f.region.fill(&f.domain, dx);
    let kernel = CubicSpline::new(k * dx);
    let conf = Neighbourhood::new(pos, &f.domain, &f.boundaries, &f.images, &kernel, dx * dx);
    if Surface::find(&conf.list, &kernel, params).count() == 0 {
        let msg = format!(
            "{} flags no particle of the initial fluid as free surface: every edge of the \
             fluid is a wall or periodic (remove [free_surface]) or the threshold is too low",
            params.divergence
        );
        return Err(root.err("free_surface.divergence_threshold", msg));
    }
    Ok(())
}

/// Fluid particles under gravity with nothing below them: one warning naming the first.
/// `gravity` is the case's (0: none), `dx` the lattice spacing.
pub(crate) fn fluid_above_nothing(f: &FlowSpec, gravity: f64, dx: f64) -> Option<String> {
    if gravity == 0.0 || f.domain.periodic[1] {
        return None;
    }
    let segments: Vec<(Vec2, Vec2)> = match f.markers.markers.is_empty() {
        false => f
            .markers
            .chords
            .iter()
            .map(|c| f.markers.chord_ends(c, &f.domain))
            .collect(),
        true => f
            .walls
            .iter()
            .flat_map(|w| w.shape.segments().unwrap_or_default())
            .collect(),
    };
    let below = |p: &Vec2| {
        segments.iter().any(|(a, b)| {
            let (lo, hi) = (a.x.min(b.x), a.x.max(b.x));
            if !(lo..=hi).contains(&p.x) {
                return false;
            }
            // the wall's height at x = p.x (the lower end of a vertical piece)
            let y = match hi > lo {
                true => a.y + (p.x - a.x) / (b.x - a.x) * (b.y - a.y),
                false => a.y.min(b.y),
            };
            y < p.y
        })
    };
    let nodes = f.region.fill(&f.domain, dx);
    let lowest = nodes
        .iter()
        .filter(|p| !f.region.contains(Vec2::new(p.x, p.y - dx)))
        .find(|p| !below(p))?;
    Some(format!(
        "fluid above nothing: no wall below the particle at ({:.4}, {:.4}) and y is not \
         periodic; under gravity it falls freely",
        lowest.x, lowest.y
    ))
}
