//! The decomposition (serial logic): the grid's cells cut into ranks' key ranges, the owner of
//! any position, and which of a rank's particles are ghosts of which other rank.
//!
//! A rank's region is the union of the cells it owns (every cell, with particles or not). A
//! particle is a ghost of rank `q` when it is within the ghost radius (support plus Verlet
//! skin) of `q`'s region, through the periodic wrap: then every particle within the support
//! of one of `q`'s particles, under any periodic copy, is on `q`, owned or ghost, and stays so
//! while no particle moves more than half the skin. The test is against the cells' boxes, so
//! it needs no message: the splitters are all a rank needs to know of the others.

use crate::geometry::vec2::Vec2;
use crate::parallel::grid::Grid;

/// The relative slack of the ghost test: a cell's box is computed from its index, the cell of
/// a point from its coordinate, and the two may disagree by a rounding.
const SLACK: f64 = 1e-9;

/// The grid's cells shared among `splitters.len() + 1` ranks.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    /// The cells.
    pub grid: Grid,
    /// Rank `r >= 1` owns the keys from `splitters[r - 1]` on (non-decreasing; as
    /// [`crate::parallel::partition::Partition::splitters`]).
    pub splitters: Vec<u64>,
}

impl Decomposition {
    /// The number of ranks.
    pub fn parts(&self) -> usize {
        self.splitters.len() + 1
    }

    /// The rank owning the cell of Morton key `key`.
    pub fn owner_of_key(&self, key: u64) -> usize {
        self.splitters.partition_point(|&s| s <= key)
    }

    /// The rank owning the position `p`.
    pub fn owner(&self, p: Vec2) -> usize {
        self.owner_of_key(self.grid.key(p))
    }

    /// For each rank, the indices (ascending) of the points of `pos`, held by rank `me`, that
    /// are ghosts of that rank: within `radius` of its region (none for `me` itself).
    pub fn ghost_lists(&self, me: usize, pos: &[Vec2], radius: f64) -> Vec<Vec<u32>> {
        let mut lists = vec![Vec::new(); self.parts()];
        let reach = radius * (1.0 + SLACK);
        let mut near: Vec<usize> = Vec::with_capacity(8);
        for (k, &p) in pos.iter().enumerate() {
            near.clear();
            self.grid.for_each_cell_near(p, reach, |key| {
                let q = self.owner_of_key(key);
                if q != me && !near.contains(&q) {
                    near.push(q);
                }
            });
            for &q in &near {
                lists[q].push(k as u32);
            }
        }
        lists
    }
}

#[cfg(test)]
mod tests;
