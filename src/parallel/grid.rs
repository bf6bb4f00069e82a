//! The cells of the decomposition (serial): the domain box cut into square-ish cells whose
//! Morton keys a partition cuts into ranks' ranges, so that a particle's owner is a function of
//! its position; and the cells near a point, for the ghost layer.
//!
//! Periodic axes hold whole cells of the period (as `geometry::cells`), so that the cells near
//! a point wrap; on the other axes the first and last cells reach out to infinity, so that
//! every point (inside the box or not) lies in the cell that owns it.

use crate::error::{Error, Result};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::particles::morton;

/// Cells per axis above which a grid is refused (Morton keys then stay below `2^62`).
const MAX_CELLS: f64 = (1u64 << 31) as f64;

/// The decomposition cells over a domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    domain: Domain,
    width: Vec2,
    n: [i64; 2],
}

impl Grid {
    /// Cells at least `cell` wide over `domain`: on a periodic axis the largest whole number of
    /// them in the period (at least one), elsewhere `cell` wide from `domain.lo` up to
    /// `domain.hi`, the last ones open outwards.
    pub fn new(domain: &Domain, cell: f64) -> Result<Self> {
        let mut width = Vec2::ZERO;
        let mut n = [0i64; 2];
        for a in 0..2 {
            let length = domain.length(a);
            let count = if domain.periodic[a] {
                (length / cell).floor().max(1.0)
            } else {
                (length / cell).ceil().max(1.0)
            };
            if !(cell > 0.0 && cell.is_finite() && length > 0.0 && count <= MAX_CELLS) {
                return Err(Error::Distributed {
                    message: format!(
                        "decomposition grid: cells of {cell} over a length {length} along axis \
                         {a} (cells are > 0 and at most 2^31 per axis)"
                    ),
                });
            }
            n[a] = count as i64;
            width[a] = if domain.periodic[a] {
                length / count
            } else {
                cell
            };
        }
        Ok(Self {
            domain: *domain,
            width,
            n,
        })
    }

    /// The domain the grid covers.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The cell of `p` (wrapped along the periodic axes; clamped into the grid elsewhere).
    pub fn cell(&self, p: Vec2) -> [u32; 2] {
        let c = self.unwrapped_cell(self.domain.wrap(p));
        [c[0] as u32, c[1] as u32]
    }

    /// The Morton key of the cell of `p`.
    pub fn key(&self, p: Vec2) -> u64 {
        let [x, y] = self.cell(p);
        morton(x, y)
    }

    /// The cell coordinates of a wrapped point, clamped into `0..n`.
    fn unwrapped_cell(&self, p: Vec2) -> [i64; 2] {
        let c = |a: usize| {
            let k = ((p[a] - self.domain.lo[a]) / self.width[a]).floor();
            (k.max(0.0) as i64).min(self.n[a] - 1)
        };
        [c(0), c(1)]
    }

    /// Calls `visit(key)` for every cell whose box (or a periodic copy of it) is within
    /// `radius` of `p` (distance `<= radius`), the cell of `p` included; a cell may be visited
    /// more than once when the period holds few cells.
    pub fn for_each_cell_near(&self, p: Vec2, radius: f64, mut visit: impl FnMut(u64)) {
        let p = self.domain.wrap(p);
        let c = self.unwrapped_cell(p);
        let reach = |a: usize| ((radius / self.width[a]).ceil() as i64).max(1);
        let (rx, ry) = (reach(0), reach(1));
        for ky in c[1] - ry..=c[1] + ry {
            let Some((wy, dy)) = self.axis_distance(p, ky, 1) else {
                continue;
            };
            for kx in c[0] - rx..=c[0] + rx {
                let Some((wx, dx)) = self.axis_distance(p, kx, 0) else {
                    continue;
                };
                if dx * dx + dy * dy <= radius * radius {
                    visit(morton(wx as u32, wy as u32));
                }
            }
        }
    }

    /// The stored cell of the (possibly out of range) cell coordinate `k` on axis `a`, and the
    /// distance along that axis from `p` to the box of cell `k` (`None` past a non-periodic
    /// grid's ends).
    fn axis_distance(&self, p: Vec2, k: i64, a: usize) -> Option<(i64, f64)> {
        let n = self.n[a];
        let lo = self.domain.lo[a] + k as f64 * self.width[a];
        let hi = lo + self.width[a];
        let (stored, lo, hi) = if self.domain.periodic[a] {
            (k.rem_euclid(n), lo, hi)
        } else if (0..n).contains(&k) {
            let lo = if k == 0 { f64::NEG_INFINITY } else { lo };
            let hi = if k == n - 1 { f64::INFINITY } else { hi };
            (k, lo, hi)
        } else {
            return None;
        };
        Some((stored, (lo - p[a]).max(p[a] - hi).max(0.0)))
    }
}

#[cfg(test)]
mod tests;
