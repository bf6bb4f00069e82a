//! Verlet lists: the candidates of every row within `support + skin` on a reference
//! configuration, searched again (in `O(candidates)`, no cell search) for every configuration
//! whose points have all moved less than `skin / 2` from the reference and whose images are the
//! same ones. The lists are exactly those of a fresh search: the same pairs, in the same order
//! (rows sorted by neighbour), with the same arithmetic for every offset.

use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::linalg::csr::ROWS_PER_TASK;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{NeighbourList, RowEdit};
use rayon::prelude::*;

/// A point copy near a row's particle, packed in 32 bits: point `j` (below `2^26`) in the
/// high bits, then each of its period shifts (in `-4..=3`) in three bits, so that the packed
/// order is the order of `(j, shift)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Candidate(u32);

/// Bits of each packed period shift.
const SHIFT_BITS: u32 = 3;
/// The packed shift of no period.
const NO_SHIFT: i8 = 1 << (SHIFT_BITS - 1);

impl Candidate {
    /// Point `j` shifted by `shift` periods; `None` beyond the packed ranges.
    fn pack(j: usize, shift: [i8; 2]) -> Option<Self> {
        let fits = |s: i8| (-NO_SHIFT..NO_SHIFT).contains(&s);
        (j < 1 << (32 - 2 * SHIFT_BITS) && fits(shift[0]) && fits(shift[1])).then(|| {
            let s = |a: usize| (shift[a] + NO_SHIFT) as u32;
            Self((j as u32) << (2 * SHIFT_BITS) | s(0) << SHIFT_BITS | s(1))
        })
    }

    fn j(self) -> usize {
        (self.0 >> (2 * SHIFT_BITS)) as usize
    }

    fn shift(self) -> [i8; 2] {
        let mask = (1 << SHIFT_BITS) - 1;
        let s = |bits: u32| (bits & mask) as i8 - NO_SHIFT;
        [s(self.0 >> SHIFT_BITS), s(self.0)]
    }
}

/// The candidates of a reference configuration and how often they served.
#[derive(Debug, Clone)]
pub struct SkinList {
    /// Extra search radius (dimensionless length).
    skin: f64,
    /// The box, for the periodic jumps.
    domain: Domain,
    /// Searched points (particles, then images) of the reference configuration.
    reference: Vec<Vec2>,
    /// What identifies each image (parent and reflection lines) in the reference.
    image_key: Vec<[usize; 3]>,
    offsets: Vec<usize>,
    candidates: Vec<Candidate>,
    /// A copy did not fit [`Candidate`]'s packing: lists are searched afresh.
    unpacked: bool,
    /// Candidate searches done (reference configurations).
    pub searches: usize,
    /// Lists built from the candidates without a search.
    pub reuses: usize,
}

impl SkinList {
    /// Empty, with skin `skin`, for points in `domain`.
    pub fn new(skin: f64, domain: Domain) -> Self {
        Self {
            skin,
            domain,
            reference: Vec::new(),
            image_key: Vec::new(),
            offsets: Vec::new(),
            candidates: Vec::new(),
            unpacked: false,
            searches: 0,
            reuses: 0,
        }
    }

    /// Drops the candidates (the particles were renumbered).
    pub fn forget(&mut self) {
        self.offsets.clear();
    }

    /// The periodic jumps of every point since the reference (`x_now + jump * period` continues
    /// `x_ref`), when the candidates still hold every neighbour of `points` (images keyed `key`):
    /// no point has moved more than half the skin.
    fn jumps(&self, points: &[Vec2], key: &[[usize; 3]]) -> Option<Vec<[i8; 2]>> {
        let domain = &self.domain;
        if self.offsets.is_empty()
            || points.len() != self.reference.len()
            || key != self.image_key.as_slice()
        {
            return None;
        }
        let limit = 0.25 * self.skin * self.skin;
        let period = [0, 1].map(|a| domain.periodic[a].then(|| domain.length(a)));
        points
            .par_iter()
            .with_min_len(ROWS_PER_TASK)
            .zip(&self.reference)
            .map(|(p, q)| {
                let d = domain.min_image(*p, *q);
                let jump = |a: usize| period[a].map_or(0, |l| ((q[a] - p[a]) / l).round() as i8);
                (d.norm_squared() < limit).then(|| [jump(0), jump(1)])
            })
            .collect()
    }

    /// The neighbour list of the first `n_rows` points of `cells`, from the candidates when
    /// they are valid, after a new candidate search otherwise.
    pub fn list(
        &mut self,
        cells: &CellList,
        n_rows: usize,
        kernel: &CubicSpline,
        volume: impl Fn(usize) -> f64 + Sync,
        key: Vec<[usize; 3]>,
        edit: &RowEdit,
    ) -> NeighbourList {
        let jumps = match self.jumps(cells.points(), &key) {
            Some(j) => {
                self.reuses += 1;
                j
            }
            None => {
                self.search(cells, n_rows, kernel.support() + self.skin);
                self.image_key = key;
                self.searches += 1;
                if self.unpacked {
                    return NeighbourList::build_edited(cells, n_rows, kernel, volume, edit);
                }
                vec![[0, 0]; cells.points().len()]
            }
        };
        let (offsets, candidates) = (&self.offsets, &self.candidates);
        NeighbourList::from_rows(
            cells,
            n_rows,
            |i, visit| {
                let z = cells.points()[i];
                let ji = jumps[i];
                for c in &candidates[offsets[i]..offsets[i + 1]] {
                    let (j, reference_shift) = (c.j(), c.shift());
                    // the copy that continues the reference's copy across periodic jumps
                    let shift = [0, 1].map(|a| reference_shift[a] + jumps[j][a] - ji[a]);
                    visit(j, cells.offset(z, j, shift), shift);
                }
            },
            false,
            kernel,
            volume,
            edit,
        )
    }

    /// The candidates of every row, in parallel chunks of rows (one buffer per chunk); when a
    /// copy does not fit the packing the candidates are dropped and `unpacked` set.
    fn search(&mut self, cells: &CellList, n_rows: usize, radius: f64) {
        const CHUNK: usize = 256;
        (self.candidates, self.offsets) = (Vec::new(), Vec::new());
        let starts: Vec<usize> = (0..n_rows).step_by(CHUNK).collect();
        let chunks: Vec<Option<(Vec<usize>, Vec<Candidate>)>> = starts
            .par_iter()
            .map(|&s| {
                let (mut lens, mut found) = (Vec::new(), Vec::new());
                let mut fits = true;
                for i in s..(s + CHUNK).min(n_rows) {
                    let first = found.len();
                    cells.for_each_copy_within(cells.points()[i], radius, |j, _, shift| {
                        match Candidate::pack(j, shift) {
                            Some(c) => found.push(c),
                            None => fits = false,
                        }
                    });
                    // neighbour order, as the rows of a fresh search (`NeighbourList::build`)
                    found[first..].sort_unstable();
                    lens.push(found.len() - first);
                }
                fits.then_some((lens, found))
            })
            .collect();
        self.offsets.reserve_exact(n_rows + 1);
        self.offsets.push(0);
        self.unpacked = chunks.iter().any(Option::is_none);
        if self.unpacked {
            self.offsets.clear();
            return;
        }
        let total = chunks.iter().flatten().map(|c| c.1.len()).sum();
        self.candidates.reserve_exact(total);
        for (lens, found) in chunks.into_iter().flatten() {
            for l in lens {
                self.offsets.push(self.offsets.last().unwrap() + l);
            }
            self.candidates.extend_from_slice(&found);
        }
        self.reference = cells.points().to_vec();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain() -> Domain {
        Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(1.0, 0.6),
            periodic: [true, false],
        }
    }

    /// A jittered lattice, moved by `step` along a swirl.
    fn points(step: f64) -> Vec<Vec2> {
        (0..400)
            .map(|k| {
                let (i, j) = ((k % 25) as f64, (k / 25) as f64);
                let (x, y) = ((i + 0.5) / 25.0, (j + 0.5) / 27.0);
                let jitter = 0.01 * ((k * 7919) % 13) as f64 / 13.0;
                let p = Vec2::new(
                    x + jitter + step * (6.0 * y).sin(),
                    y + step * (6.0 * x).cos(),
                );
                Vec2::new(p.x.rem_euclid(1.0), p.y)
            })
            .collect()
    }

    fn assert_same_lists(a: &NeighbourList, b: &NeighbourList) {
        assert_eq!(a.len(), b.len());
        for i in 0..a.len() {
            assert_eq!(a.row(i).to_vec(), b.row(i).to_vec(), "row {i}");
        }
    }

    /// Lists from the candidates are the fresh search's, pair for pair and bit for bit, while the
    /// points stay within half the skin; beyond it the candidates are searched again.
    #[test]
    fn candidate_lists_equal_fresh_searches() {
        let kernel = CubicSpline::new(0.04);
        let dx = 0.04;
        let mut skin = SkinList::new(0.3 * dx, domain());
        // displacements up to sqrt(2) step: 0.14 dx < 0.15 dx for step 0.1 dx
        for (k, step) in [0.0, 0.02 * dx, 0.06 * dx, 0.1 * dx, 0.4 * dx]
            .iter()
            .enumerate()
        {
            let cells = CellList::new(points(*step), &domain(), kernel.support());
            let fresh = NeighbourList::build(&cells, 400, &kernel, |_| 1.0);
            let reused = skin.list(&cells, 400, &kernel, |_| 1.0, Vec::new(), &|_, _| {});
            assert_same_lists(&fresh, &reused);
            // a search at the start and again once the swirl moved a point past 0.15 dx
            let searches = if k < 4 { 1 } else { 2 };
            assert_eq!(skin.searches, searches, "configuration {k}");
        }
        assert_eq!(skin.reuses, 3);
    }

    /// Packing keeps the point, the shifts and the order of `(j, shift)`; copies beyond it are
    /// refused.
    #[test]
    fn candidates_pack_points_and_shifts_in_order() {
        let mut all = Vec::new();
        for j in [0, 1, 7, (1 << 26) - 1] {
            for sx in -4..=3 {
                for sy in -4..=3 {
                    let c = Candidate::pack(j, [sx, sy]).expect("fits");
                    assert_eq!((c.j(), c.shift()), (j, [sx, sy]));
                    all.push(((j, [sx, sy]), c));
                }
            }
        }
        let mut sorted = all.clone();
        sorted.sort_by_key(|e| e.1);
        all.sort_by_key(|e| e.0);
        assert_eq!(all, sorted);
        assert_eq!(Candidate::pack(1 << 26, [0, 0]), None);
        assert_eq!(Candidate::pack(0, [4, 0]), None);
        assert_eq!(Candidate::pack(0, [0, -5]), None);
    }

    /// A support wider than many periods (shifts beyond the packing): the lists are fresh
    /// searches.
    #[test]
    fn copies_beyond_the_packing_are_searched_afresh() {
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(0.05, 1.0),
            periodic: [true, false],
        };
        let pts: Vec<Vec2> = (0..40)
            .map(|k| Vec2::new(0.0125 * (k % 4) as f64, 0.1 * (k / 4) as f64 + 0.05))
            .collect();
        let kernel = CubicSpline::new(0.2);
        let mut skin = SkinList::new(0.02, domain);
        for _ in 0..2 {
            let cells = CellList::new(pts.clone(), &domain, kernel.support());
            let fresh = NeighbourList::build(&cells, 40, &kernel, |_| 1.0);
            let reused = skin.list(&cells, 40, &kernel, |_| 1.0, Vec::new(), &|_, _| {});
            assert!(skin.unpacked);
            assert_same_lists(&fresh, &reused);
        }
    }
}
