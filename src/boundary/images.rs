//! Image particles (METHOD.md §7): mirrors across straight boundaries, or reflections across the
//! tangent lines of boundary markers (multiple boundary tangents).
//!
//! Mirror images: every fluid particle within `2h` of a boundary line gets its mirror image across it. Near two
//! boundaries (a corner, or a channel thinner than the support) images are reflected again, up to
//! two reflections: across perpendicular lines the two orders give one corner image; across
//! parallel lines both orders are kept. An image never carries unknowns of its own: its value is
//! an affine function `sign * f_parent + offset` of its parent's, so it folds into the parent's
//! column of a sparse system and `A`, `-B` stay symmetric.

use crate::boundary::conditions::{Boundary, ScalarBc, VelocityMap};
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::region::Region;
use crate::geometry::vec2::Vec2;
use std::collections::HashMap;

/// At most this many successive reflections make an image.
const MAX_CHAIN: usize = 2;

/// One reflection in an image's history: across `boundary`, of a point at distance `r` whose
/// path along the normal meets the wall at distance `r_wall` (`r` but at a curved wall whose
/// Dirichlet images are extrapolated, [`Boundary::wall_distance`]) at the point `foot` (on
/// the line when `r_wall = r`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reflection {
    boundary: usize,
    r: f64,
    r_wall: f64,
    foot: Vec2,
}

impl Reflection {
    fn of(boundary: usize, wall: &Boundary, p: Vec2) -> Self {
        let (r, r_wall) = (wall.inside_distance(p), wall.wall_distance(p));
        Reflection {
            boundary,
            r,
            r_wall,
            foot: p + wall.normal * r_wall,
        }
    }
}

/// The images of one configuration.
#[derive(Debug, Clone, Default)]
pub struct Images {
    /// Image positions.
    pub pos: Vec<Vec2>,
    /// The fluid particle each image mirrors.
    pub parent: Vec<usize>,
    chain: Vec<[Option<Reflection>; MAX_CHAIN]>,
    /// Multiple boundary tangents: the markers whose tangent line made each image (one, or
    /// several markers of one straight face, whose reflections of the parent coincide).
    makers: Vec<Vec<u32>>,
}

/// The affine map from parent value to image value, for one scalar field.
#[derive(Debug, Clone, Default)]
pub struct ImageValues {
    /// `sign` of each image (`-1` homogeneous Dirichlet, `+1` homogeneous Neumann, products at
    /// corners).
    pub sign: Vec<f64>,
    /// The inhomogeneous part of each image's value.
    pub offset: Vec<f64>,
}

impl Images {
    /// Images of `pos` across `boundaries` for a kernel of support `support`.
    pub fn build(pos: &[Vec2], boundaries: &[Boundary], support: f64) -> Self {
        let mut images = Images::default();
        for (i, &p) in pos.iter().enumerate() {
            for (b, wall) in boundaries.iter().enumerate() {
                let d = wall.inside_distance(p);
                if !(0.0..support).contains(&d) {
                    continue;
                }
                let first = Reflection::of(b, wall, p);
                let q = wall.reflect(p);
                images.push(i, q, [Some(first), None]);
                for (b2, wall2) in boundaries.iter().enumerate() {
                    let d2 = wall2.inside_distance(q);
                    let commutes = wall.normal.dot(wall2.normal).abs() < 1e-12;
                    if b2 == b || (commutes && b2 < b) || !(0.0..support).contains(&d2) {
                        continue;
                    }
                    let q2 = wall2.reflect(q);
                    if boundaries.iter().all(|w| w.inside_distance(q2) > -support) {
                        images.push(i, q2, [Some(first), Some(Reflection::of(b2, wall2, q))]);
                    }
                }
            }
        }
        images
    }

    /// Multiple-boundary-tangent images: for every marker line `k` and every particle `j` on its
    /// fluid side within `support` of the marker, the reflection `j_k` of `j` across the line,
    /// kept only if it falls outside the fluid `region` (§7 step 4, the filter that does not
    /// depend on the particle of interest). Positions are wrapped into the periodic box.
    /// Markers on one tangent line (`line_of[k] = Some(first marker of the line)`: a straight
    /// face) reflect `j` to one point: they make one image, listed with all its makers, instead
    /// of one image per marker (`None`: a marker alone on its line, a curved wall).
    pub fn build_tangents(
        pos: &[Vec2],
        lines: &[Boundary],
        line_of: &[Option<u32>],
        support: f64,
        (domain, region): (&Domain, &Region),
    ) -> Self {
        let mut images = Images::default();
        // the image of (parent, line) made so far
        let mut made: HashMap<(u32, u32), u32> = HashMap::new();
        let cells = CellList::new(pos.to_vec(), domain, support);
        for (k, line) in lines.iter().enumerate() {
            cells.for_each_within(line.point, support, |j, d| {
                // the copy of j next to the marker
                let p = line.point - d;
                if line.inside_distance(p) <= 0.0 {
                    return;
                }
                let key = line_of[k].map(|first| (j as u32, first));
                if let Some(&m) = key.and_then(|key| made.get(&key)) {
                    images.makers[m as usize].push(k as u32);
                    return;
                }
                let q = domain.wrap(line.reflect(p));
                if !region.contains(q) {
                    if let Some(key) = key {
                        made.insert(key, images.len() as u32);
                    }
                    images.push(j, q, [Some(Reflection::of(k, line, p)), None]);
                    images.makers.push(vec![k as u32]);
                }
            });
        }
        images
    }

    /// The images `(parent, line)` listed in `pairs`, each the reflection of the copy of its
    /// parent next to the marker (no filter: the pairs were chosen on another configuration).
    pub fn build_selected(
        pos: &[Vec2],
        lines: &[Boundary],
        pairs: &[(u32, u32)],
        domain: &Domain,
    ) -> Self {
        let mut images = Images::default();
        for &(j, k) in pairs {
            let line = &lines[k as usize];
            let d = domain.min_image(pos[j as usize], line.point);
            let p = line.point + d;
            let q = domain.wrap(line.reflect(p));
            images.makers.push(vec![k]);
            let k = k as usize;
            images.push(j as usize, q, [Some(Reflection::of(k, line, p)), None]);
        }
        images
    }

    /// The line (marker) the image was last reflected across.
    pub fn line(&self, m: usize) -> usize {
        self.chain[m][0].map_or(usize::MAX, |r| r.boundary)
    }

    /// The markers that made tangent image `m` (empty for mirror images).
    pub fn makers(&self, m: usize) -> &[u32] {
        self.makers.get(m).map_or(&[], Vec::as_slice)
    }

    /// What identifies each image: its parent and the lines it is reflected across (`usize::MAX`
    /// for none), so that two configurations with the same keys have the same images.
    pub fn keys(&self) -> Vec<[usize; 3]> {
        let line = |r: &Option<Reflection>| r.as_ref().map_or(usize::MAX, |r| r.boundary);
        (self.parent.iter().zip(&self.chain))
            .map(|(&p, c)| [p, line(&c[0]), line(&c[1])])
            .collect()
    }

    fn push(&mut self, parent: usize, pos: Vec2, chain: [Option<Reflection>; MAX_CHAIN]) {
        self.pos.push(pos);
        self.parent.push(parent);
        self.chain.push(chain);
    }

    /// The fluid particle a searched point `j` stands for among `n` particles: itself, or an
    /// image's parent.
    pub fn particle_of(&self, j: usize, n: usize) -> usize {
        if j < n {
            j
        } else {
            self.parent[j - n]
        }
    }

    /// Number of images.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no images.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Whether corner image `m` sits at a corner where the walls' velocities differ (the ends
    /// of a moving lid): both reflections across walls that impose a velocity and meet, whose
    /// velocities differ at the point where their lines cross. Symmetry lines, parallel walls
    /// and walls moving as one body are not such corners. The velocities at time `t`.
    pub fn at_velocity_jump(&self, m: usize, boundaries: &[Boundary], t: f64) -> bool {
        let [Some(a), Some(b)] = self.chain[m] else {
            return false;
        };
        let (wa, wb) = (&boundaries[a.boundary], &boundaries[b.boundary]);
        let det = wa.normal.cross(wb.normal);
        if det.abs() <= 1e-9 {
            return false;
        }
        // the corner: n_a . x = n_a . p_a and n_b . x = n_b . p_b
        let (ca, cb) = (wa.normal.dot(wa.point), wb.normal.dot(wb.point));
        let corner = Vec2::new(
            (ca * wb.normal.y - cb * wa.normal.y) / det,
            (cb * wa.normal.x - ca * wb.normal.x) / det,
        );
        let velocities = (
            wa.condition.imposed_velocity(corner, t),
            wb.condition.imposed_velocity(corner, t),
        );
        let (Some(va), Some(vb)) = velocities else {
            return false;
        };
        (va.x - vb.x).hypot(va.y - vb.y) > 1e-12
    }

    /// Whether image `m` was reflected across two of `boundaries` that meet (a corner image),
    /// not once or across two parallel lines (a thin channel).
    pub fn at_corner(&self, m: usize, boundaries: &[Boundary]) -> bool {
        match self.chain[m] {
            [Some(a), Some(b)] => {
                let (na, nb) = (boundaries[a.boundary].normal, boundaries[b.boundary].normal);
                na.cross(nb).abs() > 1e-9
            }
            _ => false,
        }
    }

    /// Image values for one scalar field: `bc(boundary, parent, foot)` is the condition the
    /// field satisfies on `boundary` at the foot point `foot` of the reflection of `parent`.
    pub fn values(&self, bc: impl Fn(usize, usize, Vec2) -> ScalarBc) -> ImageValues {
        let (sign, offset) = self
            .chain
            .iter()
            .zip(&self.parent)
            .map(|(chain, &parent)| {
                chain.iter().flatten().fold((1.0, 0.0), |(s, c), refl| {
                    let bc = bc(refl.boundary, parent, refl.foot);
                    let (s2, c2) = bc.affine_to_wall(refl.r, refl.r_wall);
                    (s2 * s, s2 * c + c2)
                })
            })
            .unzip();
        ImageValues { sign, offset }
    }
}

impl Images {
    /// Image velocity maps: `map(boundary, parent, foot)` is the map of one reflection; chains
    /// compose.
    pub fn vector_values(
        &self,
        map: impl Fn(usize, usize, Vec2) -> VelocityMap,
    ) -> Vec<VelocityMap> {
        let identity = VelocityMap {
            m: [[1.0, 0.0], [0.0, 1.0]],
            c: Vec2::ZERO,
        };
        self.chain
            .iter()
            .zip(&self.parent)
            .map(|(chain, &parent)| {
                chain.iter().flatten().fold(identity, |acc, refl| {
                    map(refl.boundary, parent, refl.foot).after(&acc)
                })
            })
            .collect()
    }
}

/// A scalar field on fluid particles seen through its images: index `j` runs over the fluid
/// particles, then the images.
#[derive(Debug, Clone, Copy)]
pub struct Extended<'a> {
    /// Values on the fluid particles.
    pub real: &'a [f64],
    /// The images.
    pub images: &'a Images,
    /// Their affine maps for this field.
    pub values: &'a ImageValues,
}

impl Extended<'_> {
    /// Value at searched point `j` (fluid particle or image).
    #[inline]
    pub fn at(&self, j: usize) -> f64 {
        let n = self.real.len();
        if j < n {
            self.real[j]
        } else {
            let m = j - n;
            self.values.sign[m] * self.real[self.images.parent[m]] + self.values.offset[m]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::walls::{WallCondition, WallMotion};

    fn wall(name: &str, point: Vec2, normal: Vec2) -> Boundary {
        Boundary {
            name: name.into(),
            point,
            normal,
            condition: WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
            weight: 1.0,
            circle: None,
        }
    }

    /// The ends of a moving lid are corners where the wall velocity jumps; a corner of two
    /// fixed walls and a symmetry line's corner are not.
    #[test]
    fn a_lid_corner_is_a_velocity_jump() {
        let top = |condition| Boundary {
            condition,
            ..wall("top", Vec2::new(0.0, 1.0), Vec2::new(0.0, 1.0))
        };
        let lid = WallCondition::NoSlip(WallMotion::Translation(Vec2::new(1.0, 0.0)));
        let fixed = WallCondition::NoSlip(WallMotion::Translation(Vec2::default()));
        for (condition, jumps) in [(lid, 1), (fixed, 0), (WallCondition::Symmetry, 0)] {
            let walls = [
                top(condition.clone()),
                wall("left", Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0)),
            ];
            let images = Images::build(&[Vec2::new(0.1, 0.9)], &walls, 0.5);
            assert_eq!(images.len(), 3);
            let found = (0..images.len())
                .filter(|&m| images.at_velocity_jump(m, &walls, 0.0))
                .count();
            assert_eq!(found, jumps, "{condition:?}");
        }
    }

    #[test]
    fn particle_near_a_corner_gets_three_images() {
        // walls y = 0 (normal -y) and x = 0 (normal -x); the particle sees both
        let walls = [
            wall("bottom", Vec2::new(0.0, 0.0), Vec2::new(0.0, -1.0)),
            wall("left", Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0)),
        ];
        let images = Images::build(&[Vec2::new(0.1, 0.2)], &walls, 0.5);
        let mut pos = images.pos.clone();
        pos.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        let want = [[-0.1, -0.2], [-0.1, 0.2], [0.1, -0.2]].map(Vec2::from);
        assert_eq!(pos, want);
        // Dirichlet f = 1 on the bottom, Neumann df/dn = 0 on the left
        let vals = images.values(|b, _, _| {
            if b == 0 {
                ScalarBc::Dirichlet(1.0)
            } else {
                ScalarBc::Neumann(0.0)
            }
        });
        for (m, p) in images.pos.iter().enumerate() {
            let expect = match (p.x < 0.0, p.y < 0.0) {
                (false, true) => (-1.0, 2.0),
                (true, false) => (1.0, 0.0),
                (true, true) => (-1.0, 2.0),
                _ => unreachable!(),
            };
            assert_eq!((vals.sign[m], vals.offset[m]), expect, "image at {p:?}");
        }
    }

    #[test]
    fn particle_far_from_walls_has_none_and_neumann_offsets_scale_with_distance() {
        let walls = [wall("bottom", Vec2::new(0.0, 0.0), Vec2::new(0.0, -1.0))];
        let images = Images::build(&[Vec2::new(0.3, 0.7), Vec2::new(0.3, 0.1)], &walls, 0.5);
        assert_eq!(images.parent, vec![1]);
        let vals = images.values(|_, _, _| ScalarBc::Neumann(2.0));
        // f' = f + 2 r g with r = 0.1
        assert!((vals.offset[0] - 0.4).abs() < 1e-15 && vals.sign[0] == 1.0);
    }

    #[test]
    fn thin_channel_keeps_both_orders_of_double_reflection() {
        let walls = [
            wall("bottom", Vec2::new(0.0, 0.0), Vec2::new(0.0, -1.0)),
            wall("top", Vec2::new(0.0, 0.5), Vec2::new(0.0, 1.0)),
        ];
        let images = Images::build(&[Vec2::new(0.0, 0.1)], &walls, 0.6);
        let mut ys: Vec<f64> = images.pos.iter().map(|p| p.y).collect();
        ys.sort_by(|a, b| a.partial_cmp(b).unwrap());
        // across bottom: -0.1; across top: 0.9 (0.4 from the top, inside the support); no second
        // reflection: the images are 0.6 and 0.9 from the other line, not inside the support 0.6
        assert_eq!(ys.len(), 2);
        assert!((ys[0] + 0.1).abs() < 1e-12 && (ys[1] - 0.9).abs() < 1e-12);
        let images = Images::build(&[Vec2::new(0.0, 0.25)], &walls, 1.0);
        let mut ys: Vec<f64> = images.pos.iter().map(|p| p.y).collect();
        ys.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let expect = [-0.75, -0.25, 0.75, 1.25];
        assert_eq!(ys.len(), 4);
        for (y, e) in ys.iter().zip(expect) {
            assert!((y - e).abs() < 1e-12);
        }
    }
}
