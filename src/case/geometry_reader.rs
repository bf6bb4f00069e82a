//! The geometry sections of a case file: `[domain]`, `[[fluid]]` and `[[wall]]`.

use crate::case::toml_reader::Reader;
use crate::error::Result;
use crate::geometry::domain::Domain;
use crate::geometry::region::{Operation, Region};
use crate::geometry::shapes::{signed_area, Shape};
use crate::geometry::vec2::Vec2;
use crate::geometry::walls::{Wall, WallCondition, WallMotion, WallShape};

/// Below this length (dimensionless) a wall piece or polygon edge counts as zero.
const TINY: f64 = 1e-12;

/// `[domain]`: the box and its periodic axes.
pub(crate) fn read_domain(root: &mut Reader) -> Result<Domain> {
    let mut sec = root.section("domain", true)?;
    let lo = sec.vec2("lo", None)?;
    let hi = sec.vec2("hi", None)?;
    if !(hi.x > lo.x && hi.y > lo.y) {
        return Err(sec.err("hi", format!("must exceed lo = {lo:?} on both axes")));
    }
    let periodic = sec.bool_pair("periodic", [false, false])?;
    sec.finish()?;
    Ok(Domain {
        lo: lo.to_array(),
        hi: hi.to_array(),
        periodic,
    })
}

/// `[[fluid]]`: shapes added or subtracted in order; each must lie in the domain.
pub(crate) fn read_fluid(root: &mut Reader, domain: &Domain) -> Result<Region> {
    let parts = root.sections("fluid")?;
    if parts.is_empty() {
        return Err(root.err("fluid", "missing: give at least one [[fluid]] region"));
    }
    let mut region = Region::default();
    for mut part in parts {
        let shape = read_shape(&mut part)?;
        let ops = [("add", Operation::Add), ("subtract", Operation::Subtract)];
        let op = part.choice("operation", Some(Operation::Add), &ops)?;
        if region.parts.is_empty() && op == Operation::Subtract {
            return Err(part.err("operation", "the first region must add fluid"));
        }
        let (lo, hi) = shape.bounds();
        let eps = 1e-9;
        let (dlo, dhi) = (Vec2::from(domain.lo), Vec2::from(domain.hi));
        if lo.x < dlo.x - eps || lo.y < dlo.y - eps || hi.x > dhi.x + eps || hi.y > dhi.y + eps {
            let msg = format!(
                "extends outside the domain: bounds {:?}..{:?}, domain {:?}..{:?}",
                lo.to_array(),
                hi.to_array(),
                domain.lo,
                domain.hi
            );
            return Err(part.err("shape", msg));
        }
        part.finish()?;
        region.parts.push((shape, op));
    }
    Ok(region)
}

fn positive(x: f64) -> bool {
    x > 0.0
}

fn read_shape(sec: &mut Reader) -> Result<Shape> {
    let names = ["rectangle", "circle", "annulus", "polygon"];
    let kinds: Vec<(&str, usize)> = names.iter().copied().zip(0..).collect();
    Ok(match sec.choice("shape", None, &kinds)? {
        0 => {
            let (lo, hi) = (sec.vec2("lo", None)?, sec.vec2("hi", None)?);
            if !(hi.x > lo.x && hi.y > lo.y) {
                return Err(sec.err("hi", format!("must exceed lo = {lo:?} on both axes")));
            }
            Shape::Rectangle { lo, hi }
        }
        1 => Shape::Circle {
            centre: sec.vec2("centre", None)?,
            radius: sec.f64("radius", None, "positive", positive)?,
        },
        2 => {
            let centre = sec.vec2("centre", None)?;
            let inner = sec.f64("inner", None, "positive", positive)?;
            let outer = sec.f64("outer", None, "positive", positive)?;
            if outer <= inner {
                return Err(sec.err("outer", format!("must exceed inner = {inner}")));
            }
            Shape::Annulus {
                centre,
                inner,
                outer,
            }
        }
        _ => Shape::Polygon {
            vertices: closed_polygon(sec, "vertices")?,
        },
    })
}

/// A polygon given closed (last point = first), returned without the repeated point.
fn closed_polygon(sec: &mut Reader, key: &str) -> Result<Vec<Vec2>> {
    let mut pts = sec.points(key)?;
    let (first, last) = (pts.first().copied(), pts.last().copied());
    match (first, last) {
        (Some(a), Some(b)) if pts.len() >= 4 && (a - b).norm() <= TINY => {}
        _ => {
            let msg = "an open polygon: list at least 3 vertices and repeat the first at the end";
            return Err(sec.err(key, msg));
        }
    }
    pts.pop();
    check_edges(sec, key, &pts, true)?;
    if signed_area(&pts).abs() <= TINY {
        return Err(sec.err(key, "the polygon has zero area"));
    }
    Ok(pts)
}

fn check_edges(sec: &Reader, key: &str, pts: &[Vec2], closed: bool) -> Result<()> {
    let n = pts.len();
    let edges = if closed { n } else { n - 1 };
    for i in 0..edges {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        if (b - a).norm() <= TINY {
            let msg = format!("zero-length edge from point {i} at {:?}", a.to_array());
            return Err(sec.err(key, msg));
        }
    }
    Ok(())
}

/// `[[wall]]`: named wall pieces with their conditions.
pub(crate) fn read_walls(root: &mut Reader) -> Result<Vec<Wall>> {
    let mut walls = Vec::new();
    let mut names = std::collections::HashMap::new();
    for (i, mut sec) in root.sections("wall")?.into_iter().enumerate() {
        let name = sec.string("name")?.unwrap_or_else(|| format!("wall {i}"));
        if let Some(j) = names.insert(name.clone(), i) {
            let msg = format!(
                "`{name}` is also the name of wall[{j}]: the rows of walls.csv could not be told \
                 apart"
            );
            return Err(sec.err("name", msg));
        }
        let shape = read_wall_shape(&mut sec)?;
        let condition = read_condition(&mut sec)?;
        sec.finish()?;
        walls.push(Wall {
            name,
            shape,
            condition,
        });
    }
    Ok(walls)
}

fn read_wall_shape(sec: &mut Reader) -> Result<WallShape> {
    let names = ["segment", "polyline", "polygon", "arc", "circle"];
    let kinds: Vec<(&str, usize)> = names.iter().copied().zip(0..).collect();
    Ok(match sec.choice("shape", None, &kinds)? {
        0 => {
            let (from, to) = (sec.vec2("from", None)?, sec.vec2("to", None)?);
            if (to - from).norm() <= TINY {
                return Err(sec.err("to", "zero-length wall: `to` equals `from`"));
            }
            WallShape::Segment { from, to }
        }
        1 => {
            let points = sec.points("points")?;
            if points.len() < 2 {
                return Err(sec.err("points", "a polyline needs at least 2 points"));
            }
            check_edges(sec, "points", &points, false)?;
            WallShape::Polyline {
                points,
                closed: false,
            }
        }
        2 => WallShape::Polyline {
            points: closed_polygon(sec, "points")?,
            closed: true,
        },
        3 => {
            let centre = sec.vec2("centre", None)?;
            let radius = sec.f64("radius", None, "positive", positive)?;
            let from = sec.f64("from_angle", None, "finite", |_| true)?;
            let to = sec.f64("to_angle", None, "finite", |_| true)?;
            if to <= from || to - from > 360.0 {
                let msg = format!("must exceed from_angle = {from} by at most 360 (degrees)");
                return Err(sec.err("to_angle", msg));
            }
            let rad = std::f64::consts::PI / 180.0;
            WallShape::Arc {
                centre,
                radius,
                from: from * rad,
                to: to * rad,
            }
        }
        _ => WallShape::Circle {
            centre: sec.vec2("centre", None)?,
            radius: sec.f64("radius", None, "positive", positive)?,
        },
    })
}

fn read_condition(sec: &mut Reader) -> Result<WallCondition> {
    let kinds = [("no_slip", 0), ("symmetry", 1), ("free_slip", 1)];
    if sec.choice("condition", None, &kinds)? == 1 {
        for k in ["velocity", "rotation_rate", "rotation_centre"] {
            if sec.has(k) {
                return Err(sec.err(k, "a symmetry (free-slip) wall takes no motion"));
            }
        }
        return Ok(WallCondition::Symmetry);
    }
    let motion = if sec.has("rotation_rate") {
        if sec.has("velocity") {
            return Err(sec.err("velocity", "give velocity or rotation_rate, not both"));
        }
        WallMotion::Rotation {
            rate: sec.f64("rotation_rate", None, "finite", |_| true)?,
            centre: sec.vec2("rotation_centre", None)?,
        }
    } else {
        WallMotion::Translation(sec.vec2("velocity", Some(Vec2::default()))?)
    };
    Ok(WallCondition::NoSlip(motion))
}
