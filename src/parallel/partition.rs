//! The Morton partition: items (particles) in cells, with weights (one per particle, or a
//! measured cost), sorted along the Morton curve of their cells and cut into `parts`
//! contiguous ranges of as equal weight as the items allow. Serial; the distributed version
//! (docs/parallel.md) finds the same cuts from per-rank sums.

use crate::error::{Error, Result};
use crate::sph::particles::morton;

/// Items in Morton order, where each part's range starts, and the keys that start them.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// Item indices sorted by the Morton key of their cell (equal keys in input order).
    pub order: Vec<u32>,
    /// Part `r` is `order[bounds[r]..bounds[r + 1]]`; `parts + 1` entries.
    pub bounds: Vec<usize>,
    /// Part `r >= 1` owns the keys from `splitters[r - 1]` up to the next splitter (part 0
    /// those below the first): the key of its first item, or `u64::MAX` for an empty part at
    /// the end; `parts - 1` entries, non-decreasing.
    pub splitters: Vec<u64>,
}

impl Partition {
    /// Sorts the items by the Morton key of `cells[k]` and cuts the weights `weights[k]`
    /// (finite, `>= 0`) into `parts` ranges. Cuts fall between cells, never inside one (a
    /// particle's owner is a function of its cell: [`Partition::owner_of_key`]); cut `r` sits
    /// where the running weight is nearest `r W / parts` (`W` the total; the first such place
    /// on a tie), so that each part's weight is within the heaviest cell's of `W / parts` (all
    /// weights zero: equal counts). Give the items in global-id order and the partition does
    /// not depend on where they were before.
    pub fn morton(cells: &[[u32; 2]], weights: &[f64], parts: usize) -> Result<Self> {
        check(cells.len(), weights, parts)?;
        let keys: Vec<u64> = cells.iter().map(|&[x, y]| morton(x, y)).collect();
        let mut order: Vec<u32> = (0..cells.len() as u32).collect();
        order.sort_by_key(|&k| keys[k as usize]);
        let key = |i: usize| keys[order[i] as usize];
        // the places between cells: 0, every change of key, n
        let n = order.len();
        let places: Vec<usize> = (0..=n)
            .filter(|&i| i == 0 || i == n || key(i - 1) != key(i))
            .collect();
        let mut running = vec![0.0; n + 1];
        for (i, &k) in order.iter().enumerate() {
            running[i + 1] = running[i] + weights[k as usize];
        }
        if running[n] == 0.0 {
            // nothing weighs: equal counts
            running
                .iter_mut()
                .enumerate()
                .for_each(|(i, w)| *w = i as f64);
        }
        let at_places: Vec<f64> = places.iter().map(|&i| running[i]).collect();
        let bounds: Vec<usize> = cuts(&at_places, parts).iter().map(|&c| places[c]).collect();
        let splitters = bounds[1..parts]
            .iter()
            .map(|&b| if b < n { key(b) } else { u64::MAX })
            .collect();
        Ok(Self {
            order,
            bounds,
            splitters,
        })
    }

    /// The number of parts.
    pub fn parts(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The part of each item, by item index.
    pub fn owners(&self) -> Vec<usize> {
        let mut owner = vec![0; self.order.len()];
        for r in 0..self.parts() {
            for &k in &self.order[self.bounds[r]..self.bounds[r + 1]] {
                owner[k as usize] = r;
            }
        }
        owner
    }

    /// The part that owns Morton key `key` (of any cell, with items or not): the number of
    /// splitters at or below it.
    pub fn owner_of_key(&self, key: u64) -> usize {
        self.splitters.partition_point(|&s| s <= key)
    }
}

/// The cuts into the running weights `prefix` at the places a cut may fall (non-decreasing,
/// from 0 to the total `W`): the first place, the one nearest `r W / parts` for each `r`, the
/// last (as indices into `prefix`).
fn cuts(prefix: &[f64], parts: usize) -> Vec<usize> {
    let n = prefix.len() - 1;
    let total = prefix[n];
    let mut bounds = vec![0; parts + 1];
    if n == 0 {
        return bounds;
    }
    bounds[parts] = n;
    for r in 1..parts {
        let target = total * r as f64 / parts as f64;
        // the first place at or past the target (`1..=n`: the target is in `(0, W)`), or the
        // first place of the running weight before it if that is as near
        let above = prefix.partition_point(|&w| w < target).clamp(1, n);
        let below = prefix[above - 1];
        let nearest = if target - below <= prefix[above] - target {
            prefix.partition_point(|&w| w < below)
        } else {
            above
        };
        // cuts never go back (equal running weights give the first place)
        bounds[r] = nearest.max(bounds[r - 1]);
    }
    bounds
}

fn check(n: usize, weights: &[f64], parts: usize) -> Result<()> {
    let message = if weights.len() != n {
        format!("{} weights for {n} items", weights.len())
    } else if parts == 0 {
        "no parts".to_string()
    } else if n >= u32::MAX as usize {
        format!("{n} items exceed the 32-bit indices")
    } else if let Some(k) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
        format!(
            "item {k} has weight {}: weights are finite and >= 0",
            weights[k]
        )
    } else {
        return Ok(());
    };
    Err(Error::Distributed {
        message: format!("Morton partition: {message}"),
    })
}

#[cfg(test)]
mod tests;
