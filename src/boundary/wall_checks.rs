//! The searches of marker placement and its checks in `O(M log M)` for `M` markers: the piece
//! ends that meet (on a grid of cells) and the first pair of crossing chords (on a segment
//! tree). Both were comparisons of every pair, and a polyline of 1e5 points hung.

use crate::boundary::tangents::segments_cross;
use crate::geometry::domain::Domain;
use crate::geometry::segment_tree::{Segment, SegmentTree};
use crate::geometry::vec2::Vec2;
use std::collections::HashMap;

/// Points on a grid of cells at least `tol` wide that tile the periodic lengths exactly, so
/// that points within `tol` (across periodic sides) lie in neighbouring cells.
pub struct PointGrid {
    cells: HashMap<[i64; 2], Vec<usize>>,
    lo: Vec2,
    size: Vec2,
    /// Cells along each periodic axis (0 along the others).
    count: [i64; 2],
}

impl PointGrid {
    /// The grid of `points` (`tol > 0`) in `domain`.
    pub fn new(points: &[Vec2], domain: &Domain, tol: f64) -> Self {
        let mut size = Vec2::new(tol, tol);
        let mut count = [0; 2];
        for a in (0..2).filter(|&a| domain.periodic[a]) {
            let cells = (domain.length(a) / tol).floor().clamp(1.0, 1e15);
            size[a] = domain.length(a) / cells;
            count[a] = cells as i64;
        }
        let mut grid = Self {
            cells: HashMap::new(),
            lo: domain.lo,
            size,
            count,
        };
        for (i, p) in points.iter().enumerate() {
            let key = grid.key(domain.wrap(*p));
            grid.cells.entry(key).or_default().push(i);
        }
        grid
    }

    fn key(&self, p: Vec2) -> [i64; 2] {
        let k = |a: usize| {
            let i = ((p[a] - self.lo[a]) / self.size[a]).floor() as i64;
            if self.count[a] > 0 {
                i.rem_euclid(self.count[a])
            } else {
                i
            }
        };
        [k(0), k(1)]
    }

    /// The points in the 3 x 3 cells around `p` (wrapped `p`), each once, in increasing order.
    pub fn near(&self, p: Vec2, domain: &Domain) -> Vec<usize> {
        let c = self.key(domain.wrap(p));
        let mut out = Vec::new();
        for di in -1..=1 {
            for dj in -1..=1 {
                let mut key = [c[0] + di, c[1] + dj];
                for (k, &count) in key.iter_mut().zip(&self.count) {
                    if count > 0 {
                        *k = k.rem_euclid(count);
                    }
                }
                out.extend(self.cells.get(&key).into_iter().flatten());
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The first pair `(a, b)`, `a < b`, of segments that cross (in the order of
/// [`segments_cross`]: the smallest `a`, then the smallest `b`), if any.
pub fn first_crossing(segments: &[(Vec2, Vec2)]) -> Option<(usize, usize)> {
    let tagged = segments
        .iter()
        .enumerate()
        .map(|(tag, &(a, b))| Segment { a, b, tag })
        .collect();
    let tree = SegmentTree::new(tagged);
    for (a, &(p, q)) in segments.iter().enumerate() {
        let lo = Vec2::new(p.x.min(q.x), p.y.min(q.y));
        let hi = Vec2::new(p.x.max(q.x), p.y.max(q.y));
        let mut first = None;
        tree.for_each_overlapping(lo, hi, |s| {
            if s.tag > a && first.is_none_or(|f| s.tag < f) && segments_cross(p, q, s.a, s.b) {
                first = Some(s.tag);
            }
        });
        if let Some(b) = first {
            return Some((a, b));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_crossing(segments: &[(Vec2, Vec2)]) -> Option<(usize, usize)> {
        (0..segments.len()).find_map(|a| {
            let (p, q) = segments[a];
            (a + 1..segments.len())
                .find(|&b| segments_cross(p, q, segments[b].0, segments[b].1))
                .map(|b| (a, b))
        })
    }

    /// The tree finds the pair the scan of every pair found, and a polyline of 1e5 chords is
    /// checked at once (the scan of pairs took hours).
    #[test]
    fn crossings_match_the_scan_of_pairs_and_scale() {
        let star: Vec<(Vec2, Vec2)> = (0..40)
            .map(|k| {
                let a = k as f64 * 0.7;
                let c = Vec2::new((k as f64 * 0.3).sin(), (k as f64 * 0.5).cos());
                (c, c + Vec2::new(a.cos(), a.sin()) * 0.3)
            })
            .collect();
        for n in [2, 5, 10, 20, 40] {
            assert_eq!(
                first_crossing(&star[..n]),
                brute_crossing(&star[..n]),
                "{n}"
            );
        }
        assert!(first_crossing(&star).is_some());
        let m = 100_000;
        let at = |k: usize| Vec2::new(k as f64 * 1e-3, 0.01 * (k % 2) as f64);
        let mut zigzag: Vec<(Vec2, Vec2)> = (0..m).map(|k| (at(k), at(k + 1))).collect();
        let start = std::time::Instant::now();
        assert_eq!(first_crossing(&zigzag), None);
        zigzag.push((Vec2::new(50.0005, -1.0), Vec2::new(50.0005, 1.0)));
        assert_eq!(first_crossing(&zigzag), Some((50_000, m)));
        assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    }

    /// Markers on a polyline of 1e5 points (a straight floor 100 long, edges of 1e-3): its 2e5
    /// piece ends were grouped by comparing every pair, and that hung.
    #[test]
    fn a_polyline_of_many_points_is_placed_at_once() {
        use crate::boundary::markers::place;
        use crate::geometry::region::{Operation, Region};
        use crate::geometry::shapes::Shape;
        use crate::geometry::walls::{Wall, WallCondition, WallMotion, WallShape};
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(100.0, 1.0),
            periodic: [false, false],
        };
        let region = Region {
            parts: vec![(
                Shape::Rectangle {
                    lo: Vec2::new(0.0, 0.0),
                    hi: Vec2::new(100.0, 1.0),
                },
                Operation::Add,
            )],
        };
        let points = (0..=100_000)
            .map(|i| Vec2::new(i as f64 * 1e-3, 0.0))
            .collect();
        let walls = [Wall {
            name: "floor".into(),
            shape: WallShape::Polyline {
                points,
                closed: false,
            },
            condition: WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
        }];
        let start = std::time::Instant::now();
        let markers = place(&walls, &region, &domain, 0.025).unwrap();
        assert_eq!(markers.markers.len(), 100_001);
        let chords: Vec<(Vec2, Vec2)> = markers
            .chords
            .iter()
            .map(|c| markers.chord_ends(c, &domain))
            .collect();
        assert_eq!(first_crossing(&chords), None);
        assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    }

    #[test]
    fn near_points_are_found_across_periodic_sides() {
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 2.0),
            periodic: [true, false],
        };
        let pts = [
            Vec2::new(1e-9, 0.5),
            Vec2::new(1.0 - 1e-9, 0.5),
            Vec2::new(0.5, 0.5),
            Vec2::new(0.5, 0.5 + 5e-7),
        ];
        let grid = PointGrid::new(&pts, &domain, 1e-6);
        assert_eq!(grid.near(pts[0], &domain), vec![0, 1]);
        assert_eq!(grid.near(pts[2], &domain), vec![2, 3]);
    }
}
