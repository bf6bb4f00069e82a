//! The nearest wall marker of a point, for checking restored particles against the walls: the
//! box cut into at most 64 x 64 cells, each with the markers that can be nearest to a point in
//! it (those within the nearest distance from its centre plus a cell diagonal), so a lookup
//! reads a few markers instead of all of them.

use crate::boundary::markers::Marker;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;

/// Cells along the longer side of the box.
const CELLS: usize = 64;

/// The markers by cell.
pub struct NearestMarker<'a> {
    markers: &'a [Marker],
    lo: Vec2,
    cell: f64,
    n: [usize; 2],
    candidates: Vec<Vec<u32>>,
}

impl<'a> NearestMarker<'a> {
    /// The lookup of `markers` in `domain`.
    pub fn new(markers: &'a [Marker], domain: &Domain) -> Self {
        let cell = domain.length(0).max(domain.length(1)) / CELLS as f64;
        let n = [0, 1].map(|a| ((domain.length(a) / cell).ceil() as usize).clamp(1, CELLS));
        let reach = cell * std::f64::consts::SQRT_2;
        let candidates = (0..n[0] * n[1])
            .map(|k| {
                let c = Vec2::new(
                    domain.lo.x + (k % n[0]) as f64 * cell + 0.5 * cell,
                    domain.lo.y + (k / n[0]) as f64 * cell + 0.5 * cell,
                );
                let d: Vec<f64> = markers.iter().map(|m| (m.pos - c).norm()).collect();
                let near = d.iter().copied().fold(f64::INFINITY, f64::min) + reach;
                (0..markers.len() as u32)
                    .filter(|&j| d[j as usize] <= near)
                    .collect()
            })
            .collect();
        Self {
            markers,
            lo: domain.lo,
            cell,
            n,
            candidates,
        }
    }

    /// The marker nearest to `p` (a point in the box); none without markers.
    pub fn nearest(&self, p: Vec2) -> Option<&'a Marker> {
        let index = |a: usize, x: f64| {
            let i = ((x - self.lo[a]) / self.cell).floor().max(0.0) as usize;
            i.min(self.n[a] - 1)
        };
        let k = index(0, p.x) + self.n[0] * index(1, p.y);
        self.candidates[k]
            .iter()
            .map(|&j| &self.markers[j as usize])
            .min_by(|a, b| (a.pos - p).norm().total_cmp(&(b.pos - p).norm()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::walls::WallCondition;

    /// The lookup finds the marker brute force finds, for points all over a box with two
    /// circles of markers.
    #[test]
    fn the_nearest_marker_is_the_brute_force_one() {
        let marker = |c: f64, r: f64, k: usize| {
            let a = k as f64 * 0.0123;
            Marker {
                pos: Vec2::new(c + r * a.cos(), c + r * a.sin()),
                normal: Vec2::new(a.cos(), a.sin()),
                wall: 0,
                condition: WallCondition::Symmetry,
                split: false,
                face: 0,
            }
        };
        let markers: Vec<Marker> = (0..511)
            .map(|k| marker(2.0, 1.0, k))
            .chain((0..300).map(|k| marker(2.0, 1.9, k)))
            .collect();
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(4.0, 3.0),
            periodic: [false, false],
        };
        let lookup = NearestMarker::new(&markers, &domain);
        for i in 0..97 {
            for j in 0..61 {
                let p = Vec2::new(4.0 * i as f64 / 96.0, 3.0 * j as f64 / 60.0);
                let d = |m: &Marker| (m.pos - p).norm();
                let brute = markers.iter().map(d).fold(f64::INFINITY, f64::min);
                assert_eq!(lookup.nearest(p).map(d), Some(brute), "{p:?}");
            }
        }
    }
}
