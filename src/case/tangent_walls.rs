//! Walls of any shape for the multiple-boundary-tangent images (`boundary.images = "tangents"`):
//! markers placed and checked against the fluid lattice, errors naming the key (the walls'
//! conditions are checked where they are read, `crate::case::geometry_reader`).

use crate::boundary::conditions::Boundary;
use crate::boundary::markers::{place, MarkerSet};
use crate::boundary::tangents::{marker_lines, TangentWalls, Weighting};
use crate::boundary::wall_checks::first_crossing;
use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::geometry::domain::Domain;
use crate::geometry::region::Region;
use crate::geometry::vec2::Vec2;
use crate::geometry::walls::{Wall, WallShape};

/// The marker lines and filter data of `walls` around `region`, checked on the lattice `nodes`.
#[allow(clippy::too_many_arguments)] // reason: each argument is one independent case input
pub(crate) fn tangent_walls(
    root: &Reader,
    walls: &[Wall],
    region: &Region,
    domain: &Domain,
    nodes: &[Vec2],
    dx: f64,
    support: f64,
    options: (f64, Weighting, bool, bool),
) -> Result<(Vec<Boundary>, MarkerSet, TangentWalls)> {
    let (spacing_dx, weighting, free_surface, extrapolate_curved) = options;
    let spacing = spacing_dx * dx;
    if spacing >= support {
        let msg = format!(
            "{spacing_dx} dx is not smaller than the kernel support 2h = {:.3} dx: particles \
             would see no marker",
            support / dx
        );
        return Err(root.err("boundary.marker_spacing", msg));
    }
    crate::case::wall_limits::check_markers(root, walls, spacing_dx, dx)?;
    let markers = place(walls, region, domain, spacing).map_err(|e| {
        let msg = format!("(`{}`) {}", walls[e.wall].name, e.message);
        root.err(&format!("wall[{}]", e.wall), msg)
    })?;
    check_crossings(root, walls, &markers, domain)?;
    check_leaks(root, region, domain, nodes, &markers, dx, free_surface)?;
    let names: Vec<String> = walls.iter().map(|w| w.name.clone()).collect();
    let mut lines = marker_lines(&markers, &names);
    if extrapolate_curved {
        for (line, m) in lines.iter_mut().zip(&markers.markers) {
            line.circle = match walls[m.wall].shape {
                WallShape::Circle { centre, radius } | WallShape::Arc { centre, radius, .. } => {
                    Some((centre, radius))
                }
                _ => None,
            };
        }
    }
    let filter = TangentWalls::new(&markers, domain, region.clone(), support, weighting);
    Ok((lines, markers, filter))
}

/// No chord of one wall crosses a chord of another (nor of itself).
fn check_crossings(
    root: &Reader,
    walls: &[Wall],
    markers: &MarkerSet,
    domain: &Domain,
) -> Result<()> {
    let m = &markers.markers;
    let chords: Vec<(Vec2, Vec2)> = markers
        .chords
        .iter()
        .map(|c| markers.chord_ends(c, domain))
        .collect();
    if let Some((a, b)) = first_crossing(&chords) {
        let (ca, cb) = (markers.chords[a], markers.chords[b]);
        let (wa, wb) = (m[ca[0] as usize].wall, m[cb[0] as usize].wall);
        let msg = format!(
            "(`{}`) crosses wall[{wb}] (`{}`) near {:?}",
            walls[wa].name,
            walls[wb].name,
            chords[a].0.to_array()
        );
        return Err(root.err(&format!("wall[{wa}]"), msg));
    }
    Ok(())
}

/// Every fluid particle next to the edge of the fluid (a lattice neighbour outside it, periodic
/// sides wrapped) has a marker within `2 dx`: otherwise the fluid leaks (unless the case has a
/// free surface: such an edge is part of it).
fn check_leaks(
    root: &Reader,
    region: &Region,
    domain: &Domain,
    nodes: &[Vec2],
    markers: &MarkerSet,
    dx: f64,
    free_surface: bool,
) -> Result<()> {
    let reach = 2.0 * dx.max(markers.spacing);
    let cells = crate::geometry::cells::CellList::new(
        markers.markers.iter().map(|m| m.pos).collect(),
        domain,
        reach,
    );
    let steps = [[dx, 0.0], [-dx, 0.0], [0.0, dx], [0.0, -dx]].map(Vec2::from);
    for p in nodes {
        let edge = steps.iter().any(|&s| {
            let q = domain.wrap(*p + s);
            let inside_box =
                (0..2).all(|a| domain.periodic[a] || (domain.lo[a]..=domain.hi[a]).contains(&q[a]));
            !inside_box || !region.contains(q)
        });
        let mut on_wall = None;
        cells.for_each_within(*p, reach, |k, d| {
            let m = &markers.markers[k];
            if d.dot(m.normal).abs() < 1e-6 * dx && d.dot(m.normal.perp()).abs() <= markers.spacing
            {
                on_wall = Some(m.wall);
            }
        });
        if let Some(w) = on_wall {
            let msg = format!(
                "the lattice puts the particle {:?} on wall[{w}]: move the wall or choose \
                 another resolution.n",
                p.to_array()
            );
            return Err(root.err("resolution.n", msg));
        }
        let mut seen = false;
        if edge && !free_surface {
            cells.for_each_within(*p, reach, |_, _| seen = true);
            if !seen {
                let msg = format!(
                    "the fluid leaks at {:?}: no wall between it and the outside (add a \
                     [[wall]] or make that side periodic)",
                    p.to_array()
                );
                return Err(root.err("fluid", msg));
            }
        }
    }
    Ok(())
}
