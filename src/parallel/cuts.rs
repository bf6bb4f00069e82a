//! The cuts of the Morton partition found from per-rank sums (serial logic, the collective
//! part behind [`GlobalKeys`]): each rank keeps its own items' keys; a bisection on the key
//! space asks, each round, for the total weight below one candidate key per cut (one
//! reduction of `parts - 1` numbers), and the cuts land where the serial rule of
//! [`crate::parallel::partition::Partition::morton`] puts them on the gathered keys.
//!
//! Why a bisection rather than gathering a histogram of the keys: a histogram over the cells
//! is one reduction of as many numbers as there are cells (1.5e6 for 1e7 particles, 12 MB on
//! every rank at each rebalance), the bisection `2 log2(cells per axis)` reductions of
//! `parts - 1` numbers (about 40 rounds of a few bytes for 1e7 particles) and no memory but
//! the rank's own keys. Integer weights (particle or neighbour counts) make the sums exact, so
//! the cuts do not depend on how the items are spread over the ranks.

/// One rank's items: their keys sorted, and the running weight below each.
#[derive(Debug, Clone, Default)]
pub struct LocalKeys {
    keys: Vec<u64>,
    /// `prefix[i]`: the weight of `keys[..i]`.
    prefix: Vec<u64>,
}

impl LocalKeys {
    /// The items of key `keys[k]` and weight `weights[k]` (the same length).
    pub fn new(keys: &[u64], weights: &[u64]) -> Self {
        let mut items: Vec<(u64, u64)> =
            keys.iter().copied().zip(weights.iter().copied()).collect();
        items.sort_unstable();
        let mut prefix = Vec::with_capacity(items.len() + 1);
        prefix.push(0);
        for &(_, w) in &items {
            prefix.push(prefix[prefix.len() - 1] + w);
        }
        Self {
            keys: items.into_iter().map(|(k, _)| k).collect(),
            prefix,
        }
    }

    /// The same keys with unit weights (equal counts).
    pub fn counted(&self) -> Self {
        Self {
            keys: self.keys.clone(),
            prefix: (0..=self.keys.len() as u64).collect(),
        }
    }

    /// The weight of the items whose key is below `key`.
    pub fn below(&self, key: u64) -> u64 {
        self.prefix[self.keys.partition_point(|&k| k < key)]
    }

    /// The smallest key at or above `key` (`u64::MAX` if none).
    pub fn first_at_or_above(&self, key: u64) -> u64 {
        let i = self.keys.partition_point(|&k| k < key);
        self.keys.get(i).copied().unwrap_or(u64::MAX)
    }

    /// The total weight.
    pub fn total(&self) -> u64 {
        self.prefix[self.keys.len()]
    }

    /// The largest key, if any.
    pub fn top(&self) -> Option<u64> {
        self.keys.last().copied()
    }
}

/// The items of every rank seen together (collective under MPI: every rank asks the same
/// questions in the same order, and all get the same answers).
pub trait GlobalKeys {
    /// For each key, the weight of every rank's items below it.
    fn below(&self, keys: &[u64]) -> Vec<u64>;
    /// For each key, the smallest item key at or above it over all ranks (`u64::MAX` if none).
    fn first_at_or_above(&self, keys: &[u64]) -> Vec<u64>;
    /// The total weight and the largest key (`None` without items).
    fn totals(&self) -> (u64, Option<u64>);
}

/// The ranks' items held in one process (the test oracle's view, and one rank alone).
impl GlobalKeys for [LocalKeys] {
    fn below(&self, keys: &[u64]) -> Vec<u64> {
        keys.iter()
            .map(|&k| self.iter().map(|l| l.below(k)).sum())
            .collect()
    }

    fn first_at_or_above(&self, keys: &[u64]) -> Vec<u64> {
        keys.iter()
            .map(|&k| self.iter().map(|l| l.first_at_or_above(k)).min())
            .map(|k| k.unwrap_or(u64::MAX))
            .collect()
    }

    fn totals(&self) -> (u64, Option<u64>) {
        let total = self.iter().map(LocalKeys::total).sum();
        (total, self.iter().filter_map(LocalKeys::top).max())
    }
}

/// The `parts - 1` splitters of the partition of all ranks' items (keys below `u64::MAX`)
/// into `parts` ranges: [`crate::parallel::partition::Partition::splitters`] of the gathered
/// items. The caller gives counted keys when the total weight is zero, as the serial rule.
pub fn splitters(global: &(impl GlobalKeys + ?Sized), parts: usize) -> Vec<u64> {
    let (total, top) = global.totals();
    let Some(top) = top.filter(|_| parts > 1) else {
        return vec![u64::MAX; parts.saturating_sub(1)];
    };
    let targets: Vec<f64> = (1..parts)
        .map(|r| total as f64 * r as f64 / parts as f64)
        .collect();
    // the first place at or past each target, and the running weights there and one before
    let above = first_reaching(global, &targets, top + 1);
    let before: Vec<u64> = above.iter().map(|&k| k.saturating_sub(1)).collect();
    let sums = global.below(&[above.clone(), before].concat());
    let (at_above, at_before) = sums.split_at(above.len());
    // the place before, if it is as near (its first place, zero weights giving equal sums)
    let below_targets: Vec<f64> = at_before.iter().map(|&w| w as f64).collect();
    let below = first_reaching(global, &below_targets, top + 1);
    let nearest: Vec<u64> = (0..parts - 1)
        .map(|r| {
            let (t, a, b) = (targets[r], at_above[r] as f64, at_before[r] as f64);
            if t - b <= a - t {
                below[r]
            } else {
                above[r]
            }
        })
        .collect();
    let mut cuts = global.first_at_or_above(&nearest);
    // cuts never go back
    for r in 1..cuts.len() {
        cuts[r] = cuts[r].max(cuts[r - 1]);
    }
    cuts
}

/// For each target, the smallest key `k <= hi` whose weight below reaches it (`0` for a
/// target `<= 0`; the weight below `hi` reaches every target), by bisection: one
/// [`GlobalKeys::below`] per round for all targets.
fn first_reaching(global: &(impl GlobalKeys + ?Sized), targets: &[f64], hi: u64) -> Vec<u64> {
    // below[r] does not reach target r (or the answer is 0), above[r] does
    let mut lo = vec![0u64; targets.len()];
    let mut up = vec![hi; targets.len()];
    let mut done: Vec<bool> = targets.iter().map(|&t| t <= 0.0).collect();
    for (r, d) in done.iter().enumerate() {
        if *d {
            up[r] = 0;
        }
    }
    while done.iter().any(|d| !d) {
        let mids: Vec<u64> = (0..targets.len())
            .map(|r| lo[r] + (up[r] - lo[r]) / 2)
            .collect();
        let sums = global.below(&mids);
        for r in 0..targets.len() {
            if done[r] {
                continue;
            }
            if sums[r] as f64 >= targets[r] {
                up[r] = mids[r];
            } else {
                lo[r] = mids[r];
            }
            done[r] = up[r] - lo[r] <= 1;
        }
    }
    up
}

#[cfg(test)]
mod tests;
