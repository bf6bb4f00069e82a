//! Uniform cell-list neighbour search with periodic wrap, O(N) per build.
//!
//! The searched points are the fluid particles followed by their boundary images; rows are built
//! for the fluid particles only. A row yields, for each neighbour, everything the operators need
//! ([`Pair`]): the neighbour's index, `x_ij = x_i - x_j` (periodic copies resolved), `F_ij` and
//! the neighbour's volume. The list keeps 24 bytes a pair (index, periodic copy, `F_ij`, volume,
//! not the 40 of a [`Pair`]) and recomputes `x_ij` from its copy of the points as a row is read,
//! with the scan's own arithmetic ([`copy_offset`]): the bits the search found.

use crate::geometry::cells::copy_offset;
pub use crate::geometry::cells::CellList;
use crate::geometry::vec2::Vec2;
use crate::sph::kernel::CubicSpline;
use rayon::prelude::*;

/// One neighbour `j` of a particle `i`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pair {
    /// Index of `j` among the searched points (fluid particles first, then images).
    pub j: u32,
    /// The periodic copy of `j` inside the support: `x_j + shift * period`.
    pub shift: [i8; 2],
    /// `x_i - x_j`, using the periodic copy of `j` that is inside the support.
    pub xij: Vec2,
    /// `F_ij = W'(r_ij) / r_ij`.
    pub f: f64,
    /// The volume `V_j` the neighbour carries (image weights enter here).
    pub v: f64,
}

/// A pair as the list keeps it: `x_ij` is recomputed from the points when the row is read.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stored {
    j: u32,
    shift: [i8; 2],
    f: f64,
    v: f64,
}

impl From<&Pair> for Stored {
    fn from(p: &Pair) -> Self {
        let Pair { j, shift, f, v, .. } = *p;
        Self { j, shift, f, v }
    }
}

/// Rows per chunk of a list: rows are built in parallel chunks and each chunk keeps its own pair
/// buffer (no concatenation into one array, which cost a copy and a second list's memory).
const CHUNK: usize = 256;

/// The neighbours of each fluid particle, stored row by row in chunks of `CHUNK` rows.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    /// Index of each row's first pair among all pairs (`len + 1` entries).
    offsets: Vec<usize>,
    /// The pairs of rows `c CHUNK ..= (c + 1) CHUNK - 1`, for each chunk `c`.
    chunks: Vec<Vec<Stored>>,
    /// The searched points (row `i`'s own point is `points[i]`), for the offsets.
    points: Vec<Vec2>,
    /// The periods of the periodic axes (0 on the others).
    period: Vec2,
}

/// What a search visits: the point, its offset `x_i - x_j` and its periodic copy.
pub type Visit<'a> = dyn FnMut(usize, Vec2, [i8; 2]) + 'a;

impl NeighbourList {
    /// Neighbours within the support of `kernel` of the first `n_rows` points of `cells`.
    /// `volume(j)` gives the volume each point carries. Rows are sorted by neighbour (then by
    /// offset), so that a list built from candidates (`sph::skin`) is the same list.
    pub fn build(
        cells: &CellList,
        n_rows: usize,
        kernel: &CubicSpline,
        volume: impl Fn(usize) -> f64 + Sync,
    ) -> Self {
        Self::build_edited(cells, n_rows, kernel, volume, &|_, _| {})
    }

    /// As [`NeighbourList::build`], each row then edited by `edit(i, row)` (the image filters).
    pub fn build_edited(
        cells: &CellList,
        n_rows: usize,
        kernel: &CubicSpline,
        volume: impl Fn(usize) -> f64 + Sync,
        edit: &RowEdit,
    ) -> Self {
        let radius = kernel.support();
        let search = |i: usize, visit: &mut Visit| {
            cells.for_each_copy_within(cells.points()[i], radius, &mut *visit)
        };
        Self::from_rows(cells, n_rows, search, true, kernel, volume, edit)
    }

    /// The list whose row `i` holds what `search(i, visit)` visits among the points of `cells`
    /// (point, offset `x_i - x_j` from `x_i = cells.points()[i]`, as `CellList::offset` gives
    /// it, and periodic copy), kept within the support (and without the particle itself), sorted
    /// if `sort` (a search that visits in neighbour order need not), then edited by `edit(i,
    /// row)`.
    pub fn from_rows(
        cells: &CellList,
        n_rows: usize,
        search: impl Fn(usize, &mut Visit) + Sync,
        sort: bool,
        kernel: &CubicSpline,
        volume: impl Fn(usize) -> f64 + Sync,
        edit: &RowEdit,
    ) -> Self {
        let r2 = kernel.support() * kernel.support();
        // rows in parallel chunks: one allocation per chunk, not per particle
        let starts: Vec<usize> = (0..n_rows).step_by(CHUNK).collect();
        let chunks: Vec<(Vec<usize>, Vec<Stored>)> = starts
            .par_iter()
            .map(|&s| {
                let rows = s..(s + CHUNK).min(n_rows);
                let mut lens = Vec::with_capacity(rows.len());
                let (mut pairs, n_rows) = (Vec::new(), rows.len());
                let mut row: Vec<Pair> = Vec::with_capacity(64);
                for i in rows {
                    row.clear();
                    search(i, &mut |j, d, shift| {
                        let rr = d.norm_squared();
                        if rr < r2 && (j != i || rr != 0.0) {
                            let r = rr.sqrt();
                            let (f, v) = (kernel.f(r), volume(j));
                            let j = j as u32;
                            row.push(Pair {
                                j,
                                shift,
                                xij: d,
                                f,
                                v,
                            });
                        }
                    });
                    if sort {
                        sort_row(&mut row);
                    }
                    edit(i, &mut row);
                    if lens.is_empty() {
                        // sized from the chunk's first row, an eighth over: the chunk's pairs
                        // are not copied again as they grow (a Vec doubling from a guess did)
                        pairs.reserve((row.len() + row.len() / 8 + 2) * n_rows);
                    }
                    lens.push(row.len());
                    pairs.extend(row.iter().map(Stored::from));
                }
                // the eighth over, given back (in place: the allocator shrinks the block)
                pairs.shrink_to_fit();
                (lens, pairs)
            })
            .collect();
        Self::from_chunks(n_rows, chunks, cells)
    }

    /// The list of the chunks' rows (their lengths and pairs), kept as they are.
    fn from_chunks(
        n_rows: usize,
        chunks: Vec<(Vec<usize>, Vec<Stored>)>,
        cells: &CellList,
    ) -> Self {
        let mut offsets = Vec::with_capacity(n_rows + 1);
        offsets.push(0);
        for (lens, _) in &chunks {
            for l in lens {
                offsets.push(offsets.last().unwrap() + l);
            }
        }
        let chunks = chunks.into_iter().map(|(_, pairs)| pairs).collect();
        let (points, period) = (cells.points().to_vec(), cells.period());
        Self {
            offsets,
            chunks,
            points,
            period,
        }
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
    pub fn row(&self, i: usize) -> Row<'_> {
        let c = i / CHUNK;
        let base = self.offsets[c * CHUNK];
        let pairs = &self.chunks[c][self.offsets[i] - base..self.offsets[i + 1] - base];
        Row {
            z: self.points[i],
            pairs,
            points: &self.points,
            period: self.period,
        }
    }

    /// Index of the first pair of row `i` among all stored pairs.
    pub fn row_start(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// Total number of stored pairs.
    pub fn n_pairs(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Every pair's volume multiplied by `ratio(j)` of its neighbour `j`.
    pub fn scale_volumes(&mut self, ratio: &(dyn Fn(usize) -> f64 + Sync)) {
        self.chunks.par_iter_mut().for_each(|pairs| {
            for p in pairs {
                p.v *= ratio(p.j as usize);
            }
        });
    }
}

/// The neighbours of one particle, read as [`Pair`]s (their offsets recomputed).
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    z: Vec2,
    pairs: &'a [Stored],
    points: &'a [Vec2],
    period: Vec2,
}

impl<'a> Row<'a> {
    /// Number of neighbours.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when the row has no neighbour.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The neighbours in the row's order.
    pub fn iter(&self) -> RowIter<'a> {
        RowIter {
            row: *self,
            pairs: self.pairs.iter(),
        }
    }

    /// The row's suffix of neighbours `j >= n` (the images, for `n` fluid particles: rows are
    /// sorted by neighbour).
    pub fn from_point(&self, n: usize) -> Row<'a> {
        let first = self.pairs.partition_point(|p| (p.j as usize) < n);
        Row {
            pairs: &self.pairs[first..],
            ..*self
        }
    }

    /// The neighbours, collected.
    pub fn to_vec(&self) -> Vec<Pair> {
        self.iter().collect()
    }

    fn pair(&self, s: &Stored) -> Pair {
        let Stored { j, shift, f, v } = *s;
        let xij = copy_offset(self.z, self.points[j as usize], shift, self.period);
        Pair {
            j,
            shift,
            xij,
            f,
            v,
        }
    }
}

/// The iterator of a [`Row`].
#[derive(Debug, Clone)]
pub struct RowIter<'a> {
    row: Row<'a>,
    pairs: std::slice::Iter<'a, Stored>,
}

impl Iterator for RowIter<'_> {
    type Item = Pair;

    #[inline]
    fn next(&mut self) -> Option<Pair> {
        self.pairs.next().map(|s| self.row.pair(s))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.pairs.size_hint()
    }
}

impl ExactSizeIterator for RowIter<'_> {}

impl DoubleEndedIterator for RowIter<'_> {
    fn next_back(&mut self) -> Option<Pair> {
        self.pairs.next_back().map(|s| self.row.pair(s))
    }
}

impl<'a> IntoIterator for Row<'a> {
    type Item = Pair;
    type IntoIter = RowIter<'a>;

    fn into_iter(self) -> RowIter<'a> {
        self.iter()
    }
}

/// An edit of row `i` after its search (the tangent filters of §7).
pub type RowEdit<'a> = dyn Fn(usize, &mut Vec<Pair>) + Sync + 'a;

/// Orders a row by neighbour index, then by periodic copy: the copy shifted by fewer periods
/// first, which is the one with the larger offset (`x_i - x_j - k L`), so that the order is that of
/// `sph::skin`'s candidates sorted by `(j, shift)`.
fn sort_row(row: &mut [Pair]) {
    row.sort_unstable_by(|a, b| {
        a.j.cmp(&b.j)
            .then(b.xij.x.total_cmp(&a.xij.x))
            .then(b.xij.y.total_cmp(&a.xij.y))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::domain::Domain;
    use proptest::prelude::*;

    /// The test oracle: every periodic copy of every point, checked one by one.
    fn brute_force(
        points: &[Vec2],
        i: usize,
        domain: &Domain,
        radius: f64,
    ) -> Vec<(usize, [i64; 2])> {
        let mut out = Vec::new();
        let copies = |a: usize| if domain.periodic[a] { -2..=2i64 } else { 0..=0 };
        for (j, p) in points.iter().enumerate() {
            for sx in copies(0) {
                for sy in copies(1) {
                    let q = Vec2::new(
                        p.x + sx as f64 * domain.length(0),
                        p.y + sy as f64 * domain.length(1),
                    );
                    let d = points[i] - q;
                    let r = d.norm();
                    if r < radius && !(j == i && r == 0.0) {
                        out.push((j, [(d.x * 1e9).round() as i64, (d.y * 1e9).round() as i64]));
                    }
                }
            }
        }
        out.sort();
        out
    }

    fn check(points: Vec<Vec2>, domain: Domain, h: f64) {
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
                            (p.xij.x * 1e9).round() as i64,
                            (p.xij.y * 1e9).round() as i64,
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
            let domain = Domain { lo: Vec2::new(-0.5, 0.0), hi: Vec2::new(0.5, 0.7), periodic: [px, py] };
            let points = raw.iter().map(|&(a, b)| Vec2::new(-0.5 + a, 0.7 * b)).collect();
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
                lo: Vec2::new(0.0, 0.0),
                hi: Vec2::new(1.0, 1.0),
                periodic: [true, false],
            };
            let points = [[0.02, 0.5], [0.97, 0.5], [0.5, 0.52], [0.02, 0.9]].map(Vec2::from);
            let points = points.to_vec();
            check(points, domain, h);
        }
    }
}
