//! Uniform cell list over points in the box, with periodic wrap: O(1) lookup of the points
//! within a radius, any number of cells per period.

use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;

/// The copies a scan around a point may visit, kept for
/// [`CellList::for_each_below_within_cached`]: point index and periodic shift, in scan order.
#[derive(Debug, Clone, Default)]
pub struct Candidates {
    /// The scan's cell, radius, margin and bound; `None` before the first scan.
    key: Option<([isize; 2], f64, f64, usize)>,
    at: Vec2,
    items: Vec<(u32, [i8; 2])>,
}

impl Candidates {
    /// Forgets the kept copies (the next visit scans).
    pub fn forget(&mut self) {
        self.key = None;
    }
}

/// `z - (p + shift * period)`: the offset from a periodic copy of `p`, the arithmetic of every
/// offset a scan visits (a neighbour list recomputes its offsets with it, bit for bit).
#[inline]
pub fn copy_offset(z: Vec2, p: Vec2, shift: [i8; 2], period: Vec2) -> Vec2 {
    // written by component: `z - (p + Vec2::from_fn(..))` ran 6% more instructions in the
    // interpolation of §6 (callgrind)
    let (sx, sy) = (f64::from(shift[0]), f64::from(shift[1]));
    Vec2::new(z.x - (p.x + sx * period.x), z.y - (p.y + sy * period.y))
}

/// Points binned into square cells of side at least the kernel support.
#[derive(Debug, Clone)]
pub struct CellList {
    lo: Vec2,
    width: Vec2,
    n: [usize; 2],
    periodic: [bool; 2],
    period: Vec2,
    start: Vec<usize>,
    sorted: Vec<u32>,
    points: Vec<Vec2>,
}

impl CellList {
    /// Bins `points` into cells no smaller than `radius`. Periodic axes of `domain` are split
    /// into whole cells of the period; other axes span the points' bounding box.
    pub fn new(points: Vec<Vec2>, domain: &Domain, radius: f64) -> Self {
        let mut lo = Vec2::ZERO;
        let mut width = Vec2::ZERO;
        let mut n = [0usize; 2];
        let mut period = Vec2::ZERO;
        for a in 0..2 {
            if domain.periodic[a] {
                period[a] = domain.length(a);
                n[a] = ((period[a] / radius).floor() as usize).max(1);
                lo[a] = domain.lo[a];
                width[a] = period[a] / n[a] as f64;
            } else {
                let (mn, mx) = points.iter().fold((f64::MAX, f64::MIN), |(mn, mx), p| {
                    (mn.min(p[a]), mx.max(p[a]))
                });
                let (mn, mx) = if points.is_empty() {
                    (0.0, 0.0)
                } else {
                    (mn, mx)
                };
                lo[a] = mn;
                width[a] = radius;
                n[a] = ((mx - mn) / radius).floor() as usize + 1;
            }
        }
        let mut list = Self {
            lo,
            width,
            n,
            periodic: domain.periodic,
            period,
            start: Vec::new(),
            sorted: Vec::new(),
            points,
        };
        list.bin();
        list
    }

    fn cell_coord(&self, p: Vec2, a: usize) -> isize {
        let c = ((p[a] - self.lo[a]) / self.width[a]).floor() as isize;
        if self.periodic[a] {
            c.rem_euclid(self.n[a] as isize)
        } else {
            c
        }
    }

    /// Counting sort of the points by cell.
    fn bin(&mut self) {
        let ncell = self.n[0] * self.n[1];
        let cell_of: Vec<usize> = self
            .points
            .iter()
            .map(|&p| {
                let cx = self.cell_coord(p, 0).clamp(0, self.n[0] as isize - 1) as usize;
                let cy = self.cell_coord(p, 1).clamp(0, self.n[1] as isize - 1) as usize;
                cx + self.n[0] * cy
            })
            .collect();
        let mut start = vec![0usize; ncell + 1];
        for &c in &cell_of {
            start[c + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![0u32; self.points.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            sorted[fill[c]] = i as u32;
            fill[c] += 1;
        }
        self.start = start;
        self.sorted = sorted;
    }

    /// The binned points.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Calls `visit(j, z - x_j)` for every point copy `j` within `radius` of `z` (`r < radius`).
    pub fn for_each_within(&self, z: Vec2, radius: f64, mut visit: impl FnMut(usize, Vec2)) {
        self.for_each_copy_within(z, radius, |j, d, _| visit(j, d));
    }

    /// As [`CellList::for_each_within`], for the points `j < below` only (the fluid particles
    /// of a list of particles then images), visited in the same order: each cell holds its
    /// points in index order, so the scan of a cell stops at its first point `>= below`.
    pub fn for_each_below_within(
        &self,
        z: Vec2,
        radius: f64,
        below: usize,
        mut visit: impl FnMut(usize, Vec2),
    ) {
        self.scan(z, radius, below, |j, d, _| visit(j, d));
    }

    /// As [`CellList::for_each_within`], with the periodic copy of each point: `visit(j, d,
    /// shift)` where the copy is `x_j + shift * period` ([`CellList::offset`] recomputes `d`).
    pub fn for_each_copy_within(
        &self,
        z: Vec2,
        radius: f64,
        visit: impl FnMut(usize, Vec2, [i8; 2]),
    ) {
        self.scan(z, radius, usize::MAX, visit);
    }

    /// As [`CellList::for_each_below_within`], the same copies visited in the same order (so
    /// sums over them are bit for bit the same), from `cache` while `z` stays in the cell of
    /// the scan that filled it and within `margin / 2` of its point; otherwise a scan that
    /// visits and refills `cache` with the copies within `radius + margin`, in its order.
    /// For the repeated visits around one moving point (the Broyden iterations of §6).
    pub fn for_each_below_within_cached(
        &self,
        z: Vec2,
        (radius, margin): (f64, f64),
        below: usize,
        cache: &mut Candidates,
        mut visit: impl FnMut(usize, Vec2),
    ) {
        let r2 = radius * radius;
        let c = [self.cell_coord(z, 0), self.cell_coord(z, 1)];
        let key = (c, radius, margin, below);
        if cache.key == Some(key) && (z - cache.at).norm() <= 0.5 * margin {
            for &(j, shift) in &cache.items {
                let d = self.offset(z, j as usize, shift);
                if d.norm_squared() < r2 {
                    visit(j as usize, d);
                }
            }
            return;
        }
        cache.items.clear();
        let wide = (radius + margin) * (radius + margin);
        self.scan_accepting(z, radius, wide, below, |j, d, shift| {
            cache.items.push((j as u32, shift));
            if d.norm_squared() < r2 {
                visit(j, d);
            }
        });
        (cache.key, cache.at) = (Some(key), z);
    }

    /// The cell scan of the visits: the copies within `radius` of `z` of the points `j < below`.
    fn scan(&self, z: Vec2, radius: f64, below: usize, visit: impl FnMut(usize, Vec2, [i8; 2])) {
        self.scan_accepting(z, radius, radius * radius, below, visit);
    }

    /// The cells of [`CellList::scan`] for `radius`, visiting the copies at squared distance
    /// below `r2`.
    fn scan_accepting(
        &self,
        z: Vec2,
        radius: f64,
        r2: f64,
        below: usize,
        mut visit: impl FnMut(usize, Vec2, [i8; 2]),
    ) {
        let c = [self.cell_coord(z, 0), self.cell_coord(z, 1)];
        // cells are at least the binning radius wide: one ring, more for a larger radius
        let reach = |a: usize| ((radius / self.width[a]).ceil() as isize).max(1);
        let (rx, ry) = (reach(0), reach(1));
        for oy in -ry..=ry {
            let Some((cy, ky)) = self.neighbour_cell(c[1] + oy, 1) else {
                continue;
            };
            for ox in -rx..=rx {
                let Some((cx, kx)) = self.neighbour_cell(c[0] + ox, 0) else {
                    continue;
                };
                let cell = cx + self.n[0] * cy;
                for &j in &self.sorted[self.start[cell]..self.start[cell + 1]] {
                    if j as usize >= below {
                        break;
                    }
                    let d = self.offset(z, j as usize, [kx, ky]);
                    if d.norm_squared() < r2 {
                        visit(j as usize, d, [kx, ky]);
                    }
                }
            }
        }
    }

    /// `z - (x_j + shift * period)`: the offset from the copy `shift` of point `j`.
    pub fn offset(&self, z: Vec2, j: usize, shift: [i8; 2]) -> Vec2 {
        copy_offset(z, self.points[j], shift, self.period)
    }

    /// The periods of the periodic axes (0 on the others).
    pub fn period(&self) -> Vec2 {
        self.period
    }

    /// Maps a cell coordinate to a stored cell and the periods to shift its points by.
    fn neighbour_cell(&self, c: isize, a: usize) -> Option<(usize, i8)> {
        let n = self.n[a] as isize;
        if self.periodic[a] {
            let wrapped = c.rem_euclid(n);
            let shift = (c - wrapped) / n;
            Some((wrapped as usize, shift as i8))
        } else if (0..n).contains(&c) {
            Some((c as usize, 0))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cached visits of a point walking across cells and the periodic edge are those of
    /// a fresh scan, in the same order, with the same offsets, bit for bit.
    #[test]
    fn cached_visits_are_the_scan_s() {
        let domain = Domain {
            lo: Vec2::ZERO,
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, false],
        };
        let points: Vec<Vec2> = (0..400u32)
            .map(|k| {
                let (a, b) = (f64::from(k * 37 % 400), f64::from(k * 91 % 400));
                Vec2::new(a / 400.0, b / 400.0)
            })
            .collect();
        let cells = CellList::new(points, &domain, 0.15);
        let mut cache = Candidates::default();
        let (mut reused, mut z) = (0, Vec2::new(0.93, 0.4));
        for step in 0..200 {
            let below = if step < 100 { usize::MAX } else { 300 };
            z = domain.wrap(z + Vec2::new(0.0031, 0.0017 * (f64::from(step) * 0.3).sin()));
            let mut fresh = Vec::new();
            cells.for_each_below_within(z, 0.15, below, |j, d| fresh.push((j, d)));
            let kept = cache.key.is_some_and(|k| k.3 == below);
            let mut cached = Vec::new();
            let reach = (0.15, 0.04);
            cells.for_each_below_within_cached(z, reach, below, &mut cache, |j, d| {
                cached.push((j, d))
            });
            reused += usize::from(kept && cache.at != z);
            assert!(!fresh.is_empty());
            assert_eq!(fresh.len(), cached.len());
            for ((j, d), (k, e)) in fresh.iter().zip(&cached) {
                assert_eq!(
                    (j, d.x.to_bits(), d.y.to_bits()),
                    (k, e.x.to_bits(), e.y.to_bits())
                );
            }
        }
        assert!(reused > 100, "{reused} visits from the cache");
    }
}
