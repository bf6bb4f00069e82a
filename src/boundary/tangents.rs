//! How images are made: mirrors across straight boundaries, or the weighted multiple boundary
//! tangents of METHOD.md §7 with what their per-particle filters need (marker lookup, the wall
//! outline for the path test, the fluid region).

use crate::boundary::conditions::Boundary;
use crate::boundary::images::Images;
use crate::boundary::markers::{Marker, MarkerSet};
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::region::Region;
use crate::geometry::vec2::Vec2;
use std::collections::HashMap;
use std::sync::Arc;

/// How the images of one parent seen by one particle share the parent's mass (§7 step 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Weighting {
    /// `alpha = W(x_i - x_{j_k}) / sum_l W(x_i - x_{j_l})` (the method's default).
    #[default]
    Kernel,
    /// The original method: the mass divided by the number of images.
    Count,
}

/// The image method of a run.
#[derive(Debug, Clone, Default)]
pub enum ImageMethod {
    /// Mirror images across straight, infinite boundary lines (double reflections at corners).
    #[default]
    Mirror,
    /// One reflection per boundary marker, filtered and weighted per particle.
    Tangents(Arc<TangentWalls>),
}

impl PartialEq for ImageMethod {
    /// Same method (the markers themselves are compared where they are kept, in the case).
    fn eq(&self, other: &Self) -> bool {
        matches!(
            (self, other),
            (ImageMethod::Mirror, ImageMethod::Mirror)
                | (ImageMethod::Tangents(_), ImageMethod::Tangents(_))
        )
    }
}

/// The markers as the per-particle filters use them.
#[derive(Debug, Clone)]
pub struct TangentWalls {
    /// Marker positions, binned with cells of side `support + spacing`.
    pub cells: CellList,
    /// Image weight factor of each marker (1, or 1/2 for split markers).
    pub weight: Vec<f64>,
    /// Outward unit normal of each marker.
    pub normal: Vec<Vec2>,
    /// Face of each marker: images of one parent share its mass within a face.
    pub face: Vec<u32>,
    /// Whether each marker is on an inflow or an outflow (the fluid crosses it).
    pub open: Vec<bool>,
    /// Chords of the wall outline (marker indices).
    pub chords: Vec<[u32; 2]>,
    /// The chords that touch each marker.
    pub incident: Vec<Vec<u32>>,
    /// Where the fluid is.
    pub region: Region,
    /// Mass sharing rule.
    pub weighting: Weighting,
    /// Largest marker spacing.
    pub spacing: f64,
    /// For each marker on a tangent line shared with other markers (a straight face: same
    /// face, wall, condition and normal, on one line), the line's first marker; `None` for a
    /// marker alone on its line. A shared line makes one image per parent (`Images::build_tangents`).
    pub line_of: Vec<Option<u32>>,
}

impl TangentWalls {
    /// The filter data of `markers` for a kernel of support `support`.
    pub fn new(
        markers: &MarkerSet,
        domain: &Domain,
        region: Region,
        support: f64,
        weighting: Weighting,
    ) -> Self {
        let points = markers.markers.iter().map(|m| m.pos).collect();
        let mut incident = vec![Vec::new(); markers.markers.len()];
        for (c, ch) in markers.chords.iter().enumerate() {
            for &k in ch {
                incident[k as usize].push(c as u32);
            }
        }
        Self {
            cells: CellList::new(points, domain, support + markers.spacing),
            weight: markers
                .markers
                .iter()
                .map(|m| if m.split { 0.5 } else { 1.0 })
                .collect(),
            normal: markers.markers.iter().map(|m| m.normal).collect(),
            face: markers.markers.iter().map(|m| m.face as u32).collect(),
            open: (markers.markers.iter())
                .map(|m| m.condition.is_open())
                .collect(),
            chords: markers.chords.clone(),
            incident,
            region,
            weighting,
            spacing: markers.spacing,
            line_of: shared_lines(&markers.markers),
        }
    }
}

/// The first marker of each marker's tangent line when other markers share it (see
/// [`TangentWalls::line_of`]): same face, wall, condition, split flag and normal (bit for bit),
/// points on one line to `1e-12` of their size.
fn shared_lines(markers: &[Marker]) -> Vec<Option<u32>> {
    let mut firsts: HashMap<(usize, [u64; 2]), Vec<u32>> = HashMap::new();
    let first: Vec<u32> = (markers.iter().enumerate())
        .map(|(k, m)| {
            let key = (m.face, [m.normal.x.to_bits(), m.normal.y.to_bits()]);
            let lines = firsts.entry(key).or_default();
            let on = |f: &&u32| {
                let q = &markers[**f as usize];
                let off = (m.pos - q.pos).dot(m.normal).abs();
                let same = q.wall == m.wall && q.condition == m.condition && q.split == m.split;
                same && off <= 1e-12 * (1.0 + m.pos.norm().max(q.pos.norm()))
            };
            match lines.iter().find(on) {
                Some(&f) => f,
                None => {
                    lines.push(k as u32);
                    k as u32
                }
            }
        })
        .collect();
    let mut count = vec![0u32; markers.len()];
    first.iter().for_each(|&f| count[f as usize] += 1);
    first
        .iter()
        .map(|&f| (count[f as usize] > 1).then_some(f))
        .collect()
}

impl TangentWalls {
    /// The markers within `support + spacing` of `z` (those whose chords the path test of §7
    /// may need), with their offsets `x_k - z`.
    pub fn markers_near(&self, z: Vec2, support: f64) -> Vec<(u32, Vec2)> {
        let mut near = Vec::with_capacity(16);
        self.cells
            .for_each_within(z, support + self.spacing, |k, d| {
                near.push((k as u32, -d));
            });
        near
    }

    /// Of the markers `near` a point ([`TangentWalls::markers_near`]), those within `support`
    /// of it (§7 step 4: an image is kept only if its marker is).
    pub fn within(near: &[(u32, Vec2)], support: f64) -> Vec<u32> {
        (near.iter())
            .filter(|(_, d)| d.norm() < support)
            .map(|(k, _)| *k)
            .collect()
    }

    /// The weight of tangent image `m` of `images` seen from a point whose markers within the
    /// support are `close`: the summed weights (1, or 1/2 for split markers) of the markers
    /// that made it and are close, 0 when none is (the image is not kept).
    pub fn image_weight(&self, images: &Images, m: usize, close: &[u32]) -> f64 {
        (images.makers(m).iter())
            .filter(|k| close.contains(k))
            .fold(0.0, |sum, &k| sum + self.weight[k as usize])
    }
}

impl TangentWalls {
    /// `dr` with its component towards the wall of the nearest marker within `radius` of `p`
    /// limited so that the particle stays at least `keep` from that marker's tangent line
    /// (particle shifting: no shift through a wall, none that brings a particle closer than
    /// `keep`; a particle already closer is not shifted towards the wall at all). Shifts away
    /// from the wall and along it are kept.
    pub fn tangential_shift(&self, p: Vec2, dr: Vec2, radius: f64, keep: f64) -> Vec2 {
        let Some((d, n)) = self.wall_distance(p, radius) else {
            return dr;
        };
        let towards = dr.dot(n);
        let allowed = (d - keep).max(0.0);
        if towards > allowed {
            let cut = towards - allowed;
            dr - n * cut
        } else {
            dr
        }
    }
}

impl TangentWalls {
    /// The distance of `p` from the tangent line of its nearest marker within `radius`
    /// (positive on the fluid side) and that marker's outward normal.
    pub fn wall_distance(&self, p: Vec2, radius: f64) -> Option<(f64, Vec2)> {
        self.nearest_distance(p, radius, |_| true)
    }

    /// [`TangentWalls::wall_distance`] to the nearest marker that is not on an open boundary.
    pub fn closed_wall_distance(&self, p: Vec2, radius: f64) -> Option<(f64, Vec2)> {
        self.nearest_distance(p, radius, |k| !self.open[k])
    }

    fn nearest_distance(
        &self,
        p: Vec2,
        radius: f64,
        counts: impl Fn(usize) -> bool,
    ) -> Option<(f64, Vec2)> {
        let mut nearest: Option<(f64, usize, Vec2)> = None;
        self.cells.for_each_within(p, radius, |k, d| {
            let r = d.x.hypot(d.y);
            if counts(k) && nearest.is_none_or(|(best, _, _)| r < best) {
                nearest = Some((r, k, d));
            }
        });
        let (_, k, d) = nearest?;
        let n = self.normal[k];
        Some((-d.dot(n), n))
    }
}

/// The reflection line (tangent line at the marker) of each marker, named after its wall.
pub fn marker_lines(markers: &MarkerSet, wall_names: &[String]) -> Vec<Boundary> {
    markers
        .markers
        .iter()
        .enumerate()
        .map(|(k, m)| marker_line(k, m, wall_names))
        .collect()
}

fn marker_line(k: usize, m: &Marker, wall_names: &[String]) -> Boundary {
    Boundary {
        name: format!("{} marker {k}", wall_names[m.wall]),
        point: m.pos,
        normal: m.normal,
        condition: m.condition.clone(),
        weight: if m.split { 0.5 } else { 1.0 },
        circle: None,
    }
}

/// True when the segments `a b` and `c d` cross at a point interior to both.
pub fn segments_cross(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let side = |p: Vec2, q: Vec2, r: Vec2| (q - p).cross(r - p);
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::markers::place;
    use crate::geometry::region::Operation;
    use crate::geometry::shapes::Shape;
    use crate::geometry::walls::{Wall, WallCondition, WallMotion, WallShape};

    /// The unit square, periodic along x, filled with fluid.
    fn unit_box() -> (Domain, Region) {
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, false],
        };
        let region = Region {
            parts: vec![(
                Shape::Rectangle {
                    lo: Vec2::ZERO,
                    hi: Vec2::new(1.0, 1.0),
                },
                Operation::Add,
            )],
        };
        (domain, region)
    }

    /// Shifting next to a wall: the part of a shift towards the wall goes, the rest stays;
    /// a particle put at `0.01` beyond the floor is seen beyond it (negative distance).
    #[test]
    fn shifts_never_point_through_a_wall() {
        let (domain, region) = unit_box();
        let walls = [Wall {
            name: "floor".into(),
            shape: WallShape::Segment {
                from: Vec2::new(0.0, 0.0),
                to: Vec2::new(1.0, 0.0),
            },
            condition: WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
        }];
        let markers = place(&walls, &region, &domain, 0.1).unwrap();
        let t = TangentWalls::new(&markers, &domain, region, 0.3, Weighting::Kernel);
        // 0.05 from the floor, kept 0.05 off it: no shift towards it
        let near = Vec2::new(0.43, 0.05);
        assert_eq!(
            t.tangential_shift(near, Vec2::new(0.01, -0.02), 0.3, 0.05),
            Vec2::new(0.01, 0.0)
        );
        assert_eq!(
            t.tangential_shift(near, Vec2::new(0.01, 0.02), 0.3, 0.05),
            Vec2::new(0.01, 0.02)
        );
        // 0.08 from it: towards it by at most 0.03
        let farther = Vec2::new(0.43, 0.08);
        let cut = t.tangential_shift(farther, Vec2::new(0.01, -0.05), 0.3, 0.05);
        assert!(
            (cut.x - 0.01).abs() < 1e-15 && (cut.y + 0.03).abs() < 1e-12,
            "{cut:?}"
        );
        assert_eq!(
            t.tangential_shift(farther, Vec2::new(0.01, -0.02), 0.3, 0.05),
            Vec2::new(0.01, -0.02)
        );
        // far from every marker nothing changes
        assert_eq!(
            t.tangential_shift(Vec2::new(0.43, 0.8), Vec2::new(0.0, -0.02), 0.3, 0.05),
            Vec2::new(0.0, -0.02)
        );
        let (d, n) = t.wall_distance(Vec2::new(0.43, -0.01), 0.3).unwrap();
        assert!((d + 0.01).abs() < 1e-12 && n == Vec2::new(0.0, -1.0));
    }

    /// The wall distance of the safeguard against walls skips the markers of an outflow (the
    /// fluid leaves through it): next to an outflow floor it sees none, next to a no-slip
    /// floor both distances agree.
    #[test]
    fn an_outflow_is_not_a_wall_to_keep_off() {
        let (domain, region) = unit_box();
        let floor = |condition| Wall {
            name: "floor".into(),
            shape: WallShape::Segment {
                from: Vec2::ZERO,
                to: Vec2::new(1.0, 0.0),
            },
            condition,
        };
        let p = Vec2::new(0.43, 0.05);
        for (condition, open) in [
            (WallCondition::Outflow, true),
            (
                WallCondition::NoSlip(WallMotion::Translation(Vec2::ZERO)),
                false,
            ),
        ] {
            let markers = place(&[floor(condition)], &region, &domain, 0.1).unwrap();
            let t = TangentWalls::new(&markers, &domain, region.clone(), 0.3, Weighting::Kernel);
            let all = t.wall_distance(p, 0.3).map(|d| d.0);
            assert!(all.is_some_and(|d| (d - 0.05).abs() < 1e-12));
            let closed = t.closed_wall_distance(p, 0.3).map(|d| d.0);
            assert_eq!(closed, if open { None } else { all });
        }
    }

    #[test]
    fn crossing_segments_and_touching_ones() {
        let v = Vec2::new;
        assert!(segments_cross(
            v(0.0, 0.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(1.0, 0.0)
        ));
        // sharing an end point is not a crossing, nor are parallel segments
        assert!(!segments_cross(
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0)
        ));
        assert!(!segments_cross(
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(0.0, 0.1),
            v(1.0, 0.1)
        ));
    }
}
