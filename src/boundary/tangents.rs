//! How images are made: mirrors across straight boundaries, or the weighted multiple boundary
//! tangents of METHOD.md §7 with what their per-particle filters need (marker lookup, the wall
//! outline for the path test, the fluid region).

use crate::boundary::conditions::Boundary;
use crate::boundary::markers::{Marker, MarkerSet};
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::region::Region;
use crate::geometry::vec2::Vec2;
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
        let points = markers.markers.iter().map(|m| m.pos.to_array()).collect();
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
            chords: markers.chords.clone(),
            incident,
            region,
            weighting,
            spacing: markers.spacing,
        }
    }
}

impl TangentWalls {
    /// `dr` with its component towards the wall of the nearest marker within `radius` of `p`
    /// limited so that the particle stays at least `keep` from that marker's tangent line
    /// (particle shifting: no shift through a wall, none that brings a particle closer than
    /// `keep`; a particle already closer is not shifted towards the wall at all). Shifts away
    /// from the wall and along it are kept.
    pub fn tangential_shift(&self, p: [f64; 2], dr: [f64; 2], radius: f64, keep: f64) -> [f64; 2] {
        let Some((d, n)) = self.wall_distance(p, radius) else {
            return dr;
        };
        let towards = dr[0] * n.x + dr[1] * n.y;
        let allowed = (d - keep).max(0.0);
        if towards > allowed {
            let cut = towards - allowed;
            [dr[0] - cut * n.x, dr[1] - cut * n.y]
        } else {
            dr
        }
    }
}

impl TangentWalls {
    /// The distance of `p` from the tangent line of its nearest marker within `radius`
    /// (positive on the fluid side) and that marker's outward normal.
    pub fn wall_distance(&self, p: [f64; 2], radius: f64) -> Option<(f64, Vec2)> {
        let mut nearest: Option<(f64, usize, [f64; 2])> = None;
        self.cells.for_each_within(p, radius, |k, d| {
            let r = d[0].hypot(d[1]);
            if nearest.is_none_or(|(best, _, _)| r < best) {
                nearest = Some((r, k, d));
            }
        });
        let (_, k, d) = nearest?;
        let n = self.normal[k];
        Some((-(d[0] * n.x + d[1] * n.y), n))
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
        condition: m.condition,
        weight: if m.split { 0.5 } else { 1.0 },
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

    /// Shifting next to a wall: the part of a shift towards the wall goes, the rest stays;
    /// a particle put at `0.01` beyond the floor is seen beyond it (negative distance).
    #[test]
    fn shifts_never_point_through_a_wall() {
        let domain = Domain {
            lo: [0.0; 2],
            hi: [1.0; 2],
            periodic: [true, false],
        };
        let region = Region {
            parts: vec![(
                Shape::Rectangle {
                    lo: Vec2::new(0.0, 0.0),
                    hi: Vec2::new(1.0, 1.0),
                },
                Operation::Add,
            )],
        };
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
        let near = [0.43, 0.05];
        assert_eq!(
            t.tangential_shift(near, [0.01, -0.02], 0.3, 0.05),
            [0.01, 0.0]
        );
        assert_eq!(
            t.tangential_shift(near, [0.01, 0.02], 0.3, 0.05),
            [0.01, 0.02]
        );
        // 0.08 from it: towards it by at most 0.03
        let farther = [0.43, 0.08];
        let cut = t.tangential_shift(farther, [0.01, -0.05], 0.3, 0.05);
        assert!(
            (cut[0] - 0.01).abs() < 1e-15 && (cut[1] + 0.03).abs() < 1e-12,
            "{cut:?}"
        );
        assert_eq!(
            t.tangential_shift(farther, [0.01, -0.02], 0.3, 0.05),
            [0.01, -0.02]
        );
        // far from every marker nothing changes
        assert_eq!(
            t.tangential_shift([0.43, 0.8], [0.0, -0.02], 0.3, 0.05),
            [0.0, -0.02]
        );
        let (d, n) = t.wall_distance([0.43, -0.01], 0.3).unwrap();
        assert!((d + 0.01).abs() < 1e-12 && n == Vec2::new(0.0, -1.0));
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
