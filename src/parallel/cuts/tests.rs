//! The cuts from per-rank sums against the serial partition of the gathered items.

use super::*;
use crate::parallel::partition::Partition;
use crate::sph::particles::morton;
use proptest::prelude::*;

/// The splitters of items spread over `ranks` ranks by `rank_of`, counted when nothing weighs.
fn spread_splitters(
    cells: &[[u32; 2]],
    weights: &[u64],
    rank_of: &[usize],
    ranks: usize,
    parts: usize,
) -> Vec<u64> {
    let mut locals: Vec<LocalKeys> = (0..ranks)
        .map(|r| {
            let mine: Vec<usize> = (0..cells.len()).filter(|&k| rank_of[k] == r).collect();
            let keys: Vec<u64> = mine
                .iter()
                .map(|&k| morton(cells[k][0], cells[k][1]))
                .collect();
            let w: Vec<u64> = mine.iter().map(|&k| weights[k]).collect();
            LocalKeys::new(&keys, &w)
        })
        .collect();
    if locals[..].totals().0 == 0 {
        locals = locals.iter().map(LocalKeys::counted).collect();
    }
    splitters(&locals[..], parts)
}

#[test]
fn four_quadrants_from_two_ranks() {
    let cells: Vec<[u32; 2]> = (0..16).map(|k| [k % 4, k / 4]).collect();
    let rank_of: Vec<usize> = (0..16).map(|k| k % 2).collect();
    let s = spread_splitters(&cells, &[1; 16], &rank_of, 2, 4);
    assert_eq!(s, [morton(2, 0), morton(0, 2), morton(2, 2)]);
}

#[test]
fn no_items_and_one_part() {
    let s = spread_splitters(&[], &[], &[], 2, 3);
    assert_eq!(s, [u64::MAX; 2]);
    let s = spread_splitters(&[[1, 1]], &[1], &[0], 1, 1);
    assert!(s.is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Weights with zeros and repeats (ties of running weights), cells with repeats (ties of
    /// keys), items spread over up to four ranks at random.
    #[test]
    fn the_cuts_are_those_of_the_serial_partition(
        items in proptest::collection::vec(((0u32..9, 0u32..9), 0u64..4, 0usize..4), 0..60),
        ranks in 1usize..5,
        parts in 1usize..7,
    ) {
        let cells: Vec<[u32; 2]> = items.iter().map(|&((x, y), _, _)| [x, y]).collect();
        let weights: Vec<u64> = items.iter().map(|&(_, w, _)| w).collect();
        let rank_of: Vec<usize> = items.iter().map(|&(_, _, r)| r % ranks).collect();
        let as_f64: Vec<f64> = weights.iter().map(|&w| w as f64).collect();
        let serial = Partition::morton(&cells, &as_f64, parts).unwrap();
        let ours = spread_splitters(&cells, &weights, &rank_of, ranks, parts);
        prop_assert_eq!(ours, serial.splitters);
    }
}
