//! Uniform cell-list neighbour search with periodic wrap, O(N) per build.
//!
//! The searched points are the fluid particles followed by their boundary images; rows are built
//! for the fluid particles only. A pair stores everything the operators need: the neighbour's
//! index, `x_ij = x_i - x_j` (periodic copies resolved), `F_ij` and the neighbour's volume.

use crate::geometry::domain::Domain;
use crate::sph::kernel::CubicSpline;
use rayon::prelude::*;

/// One neighbour `j` of a particle `i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Index of `j` among the searched points (fluid particles first, then images).
    pub j: u32,
    /// `x_i - x_j`, using the periodic copy of `j` that is inside the support.
    pub xij: [f64; 2],
    /// `F_ij = W'(r_ij) / r_ij`.
    pub f: f64,
    /// The volume `V_j` the neighbour carries (image weights enter here).
    pub v: f64,
}

/// Points binned into square cells of side at least the kernel support.
#[derive(Debug, Clone)]
pub struct CellList {
    lo: [f64; 2],
    width: [f64; 2],
    n: [usize; 2],
    periodic: [bool; 2],
    period: [f64; 2],
    start: Vec<usize>,
    sorted: Vec<u32>,
    points: Vec<[f64; 2]>,
}

impl CellList {
    /// Bins `points` into cells no smaller than `radius`. Periodic axes of `domain` are split
    /// into whole cells of the period; other axes span the points' bounding box.
    pub fn new(points: Vec<[f64; 2]>, domain: &Domain, radius: f64) -> Self {
        let mut lo = [0.0; 2];
        let mut width = [0.0; 2];
        let mut n = [0usize; 2];
        let mut period = [0.0; 2];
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

    fn cell_coord(&self, p: [f64; 2], a: usize) -> isize {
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
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Calls `visit(j, z - x_j)` for every point copy `j` within `radius` of `z` (`r < radius`).
    pub fn for_each_within(
        &self,
        z: [f64; 2],
        radius: f64,
        mut visit: impl FnMut(usize, [f64; 2]),
    ) {
        let r2 = radius * radius;
        let c = [self.cell_coord(z, 0), self.cell_coord(z, 1)];
        for oy in -1..=1isize {
            let Some((cy, sy)) = self.neighbour_cell(c[1] + oy, 1) else {
                continue;
            };
            for ox in -1..=1isize {
                let Some((cx, sx)) = self.neighbour_cell(c[0] + ox, 0) else {
                    continue;
                };
                let cell = cx + self.n[0] * cy;
                for &j in &self.sorted[self.start[cell]..self.start[cell + 1]] {
                    let p = self.points[j as usize];
                    let d = [z[0] - (p[0] + sx), z[1] - (p[1] + sy)];
                    if d[0] * d[0] + d[1] * d[1] < r2 {
                        visit(j as usize, d);
                    }
                }
            }
        }
    }

    /// Maps a cell coordinate to a stored cell and the shift to apply to its points.
    fn neighbour_cell(&self, c: isize, a: usize) -> Option<(usize, f64)> {
        let n = self.n[a] as isize;
        if self.periodic[a] {
            let wrapped = c.rem_euclid(n);
            let shift = (c - wrapped) / n;
            Some((wrapped as usize, shift as f64 * self.period[a]))
        } else if (0..n).contains(&c) {
            Some((c as usize, 0.0))
        } else {
            None
        }
    }
}

/// The neighbours of each fluid particle, stored row by row.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    offsets: Vec<usize>,
    pairs: Vec<Pair>,
}

impl NeighbourList {
    /// Neighbours within the support of `kernel` of the first `n_rows` points of `cells`.
    /// `volume(j)` gives the volume each point carries.
    pub fn build(
        cells: &CellList,
        n_rows: usize,
        kernel: &CubicSpline,
        volume: impl Fn(usize) -> f64 + Sync,
    ) -> Self {
        const CHUNK: usize = 256;
        let radius = kernel.support();
        // rows in parallel chunks: one allocation per chunk, not per particle
        let starts: Vec<usize> = (0..n_rows).step_by(CHUNK).collect();
        let chunks: Vec<(Vec<usize>, Vec<Pair>)> = starts
            .par_iter()
            .map(|&s| {
                let rows = s..(s + CHUNK).min(n_rows);
                let mut lens = Vec::with_capacity(rows.len());
                let mut pairs = Vec::with_capacity(rows.len() * 48);
                for i in rows {
                    let before = pairs.len();
                    cells.for_each_within(cells.points()[i], radius, |j, d| {
                        let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                        if j != i || r != 0.0 {
                            let (f, v) = (kernel.f(r), volume(j));
                            pairs.push(Pair {
                                j: j as u32,
                                xij: d,
                                f,
                                v,
                            });
                        }
                    });
                    lens.push(pairs.len() - before);
                }
                (lens, pairs)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n_rows + 1);
        offsets.push(0);
        let mut pairs = Vec::with_capacity(chunks.iter().map(|c| c.1.len()).sum());
        for (lens, chunk) in chunks {
            for l in lens {
                offsets.push(offsets.last().unwrap() + l);
            }
            pairs.extend_from_slice(&chunk);
        }
        Self { offsets, pairs }
    }

    /// Number of rows (fluid particles).
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of particle `i`.
    pub fn row(&self, i: usize) -> &[Pair] {
        &self.pairs[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Index of the first pair of row `i` among all stored pairs.
    pub fn row_start(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// Total number of stored pairs.
    pub fn n_pairs(&self) -> usize {
        self.pairs.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The test oracle: every periodic copy of every point, checked one by one.
    fn brute_force(
        points: &[[f64; 2]],
        i: usize,
        domain: &Domain,
        radius: f64,
    ) -> Vec<(usize, [i64; 2])> {
        let mut out = Vec::new();
        let copies = |a: usize| if domain.periodic[a] { -2..=2i64 } else { 0..=0 };
        for (j, p) in points.iter().enumerate() {
            for sx in copies(0) {
                for sy in copies(1) {
                    let q = [
                        p[0] + sx as f64 * domain.length(0),
                        p[1] + sy as f64 * domain.length(1),
                    ];
                    let d = [points[i][0] - q[0], points[i][1] - q[1]];
                    let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                    if r < radius && !(j == i && r == 0.0) {
                        out.push((
                            j,
                            [(d[0] * 1e9).round() as i64, (d[1] * 1e9).round() as i64],
                        ));
                    }
                }
            }
        }
        out.sort();
        out
    }

    fn check(points: Vec<[f64; 2]>, domain: Domain, h: f64) {
        let kernel = CubicSpline::new(h);
        let cells = CellList::new(points.clone(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, points.len(), &kernel, |_| 1.0);
        for i in 0..points.len() {
            let mut got: Vec<_> = list
                .row(i)
                .iter()
                .map(|p| {
                    (
                        p.j as usize,
                        [
                            (p.xij[0] * 1e9).round() as i64,
                            (p.xij[1] * 1e9).round() as i64,
                        ],
                    )
                })
                .collect();
            got.sort();
            assert_eq!(
                got,
                brute_force(&points, i, &domain, kernel.support()),
                "particle {i}"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn matches_brute_force(
            raw in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..120),
            h in 0.02f64..0.3,
            px in any::<bool>(),
            py in any::<bool>(),
        ) {
            let domain = Domain { lo: [-0.5, 0.0], hi: [0.5, 0.7], periodic: [px, py] };
            let points = raw.iter().map(|&(a, b)| [-0.5 + a, 0.7 * b]).collect();
            // the support must not exceed a period
            prop_assume!(2.0 * h <= 0.7);
            check(points, domain, h);
        }
    }

    #[test]
    fn periodic_faces_and_few_cells() {
        // one and two cells across the period, where several copies of a point are neighbours
        for h in [0.3, 0.2, 0.11] {
            let domain = Domain {
                lo: [0.0, 0.0],
                hi: [1.0, 1.0],
                periodic: [true, false],
            };
            let points = vec![[0.02, 0.5], [0.97, 0.5], [0.5, 0.52], [0.02, 0.9]];
            check(points, domain, h);
        }
    }
}
