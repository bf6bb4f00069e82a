//! The Morton partition against brute force: the curve from its definition (bit by bit), the
//! cuts by scanning every place, and the best contiguous split by trying every one.

use super::*;
use proptest::prelude::*;

/// The Morton key by its definition: bit `b` of `x` to bit `2b`, of `y` to bit `2b + 1`.
fn key_by_bits(x: u32, y: u32) -> u64 {
    (0..32).fold(0, |key, b| {
        key | (((x as u64 >> b) & 1) << (2 * b)) | (((y as u64 >> b) & 1) << (2 * b + 1))
    })
}

/// The key of item `k`.
fn key_of(cells: &[[u32; 2]], k: u32) -> u64 {
    key_by_bits(cells[k as usize][0], cells[k as usize][1])
}

/// The partition by brute force: items ordered by (key, index); each cut at the first place
/// between two cells whose running weight is nearest `r W / parts` (every place scanned).
fn oracle(cells: &[[u32; 2]], weights: &[f64], parts: usize) -> (Vec<u32>, Vec<usize>) {
    let mut order: Vec<u32> = (0..cells.len() as u32).collect();
    order.sort_unstable_by_key(|&k| (key_of(cells, k), k));
    let n = order.len();
    let between =
        |i: usize| i == 0 || i == n || key_of(cells, order[i - 1]) != key_of(cells, order[i]);
    let mut running = vec![0.0];
    for &k in &order {
        running.push(running[running.len() - 1] + weights[k as usize]);
    }
    if running[order.len()] == 0.0 {
        running = (0..=order.len()).map(|i| i as f64).collect();
    }
    let total = running[order.len()];
    let mut bounds = vec![0];
    for r in 1..parts {
        let target = total * r as f64 / parts as f64;
        let mut best = 0;
        for i in (0..running.len()).filter(|&i| between(i)) {
            if (running[i] - target).abs() < (running[best] - target).abs() {
                best = i;
            }
        }
        bounds.push(best);
    }
    bounds.push(order.len());
    (order, bounds)
}

/// The weight of each part.
fn part_weights(p: &Partition, weights: &[f64]) -> Vec<f64> {
    p.bounds
        .windows(2)
        .map(|b| {
            p.order[b[0]..b[1]]
                .iter()
                .map(|&k| weights[k as usize])
                .sum()
        })
        .collect()
}

/// The smallest possible heaviest part over every split of the cells' weights `w` (in curve
/// order) into `parts` ranges.
fn best_bottleneck(w: &[f64], parts: usize) -> f64 {
    if parts == 1 {
        return w.iter().sum();
    }
    (0..=w.len())
        .map(|i| {
            let head: f64 = w[..i].iter().sum();
            head.max(best_bottleneck(&w[i..], parts - 1))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The weight of each cell, in curve order.
fn cell_weights(p: &Partition, cells: &[[u32; 2]], weights: &[f64]) -> Vec<f64> {
    let mut w: Vec<(u64, f64)> = Vec::new();
    for &k in &p.order {
        let key = key_of(cells, k);
        match w.last_mut() {
            Some((last, sum)) if *last == key => *sum += weights[k as usize],
            _ => w.push((key, weights[k as usize])),
        }
    }
    w.into_iter().map(|(_, sum)| sum).collect()
}

#[test]
fn the_code_is_the_bitwise_definition() {
    for (x, y) in [
        (0, 0),
        (1, 0),
        (0, 1),
        (5, 9),
        (u32::MAX, 0),
        (0x1234_5678, 0x9abc_def0),
    ] {
        assert_eq!(morton(x, y), key_by_bits(x, y));
    }
}

/// Unit weights on a 4 x 4 grid in four parts: the four quadrants, the curve's first level.
#[test]
fn four_parts_of_a_square_are_its_quadrants() {
    let cells: Vec<[u32; 2]> = (0..16).map(|k| [k % 4, k / 4]).collect();
    let p = Partition::morton(&cells, &[1.0; 16], 4).unwrap();
    assert_eq!(p.bounds, [0, 4, 8, 12, 16]);
    let owners = p.owners();
    for (k, &[x, y]) in cells.iter().enumerate() {
        assert_eq!(owners[k], (x / 2 + 2 * (y / 2)) as usize, "cell ({x}, {y})");
    }
}

#[test]
fn bad_weights_and_part_counts_are_refused() {
    let cells = [[0, 0], [1, 0]];
    for (weights, parts, expected) in [
        (&[1.0, -1.0][..], 2, "item 1 has weight -1"),
        (&[1.0, f64::NAN][..], 2, "item 1 has weight NaN"),
        (&[1.0][..], 2, "1 weights for 2 items"),
        (&[1.0, 1.0][..], 0, "no parts"),
    ] {
        let error = Partition::morton(&cells, weights, parts)
            .unwrap_err()
            .to_string();
        assert!(error.contains(expected), "{error}");
    }
}

#[test]
fn no_items_and_no_weight() {
    let p = Partition::morton(&[], &[], 3).unwrap();
    assert_eq!(p.bounds, [0, 0, 0, 0]);
    // nothing weighs: equal counts
    let cells: Vec<[u32; 2]> = (0..6).map(|x| [x, 0]).collect();
    let p = Partition::morton(&cells, &[0.0; 6], 3).unwrap();
    assert_eq!(p.bounds, [0, 2, 4, 6]);
}

/// The particles of one cell stay together, whatever the balance.
#[test]
fn a_cell_is_never_split() {
    let p = Partition::morton(&[[3, 5]; 6], &[1.0; 6], 3).unwrap();
    assert_eq!(p.bounds, [0, 0, 6, 6]);
    assert_eq!(p.owners(), [1; 6]);
    assert_eq!(p.owner_of_key(morton(3, 5)), 1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Weights from a set with zeros and repeats (ties of running weights), cells with repeats
    /// (ties of keys).
    #[test]
    fn the_partition_is_the_brute_force_one_and_balanced(
        items in proptest::collection::vec(((0u32..8, 0u32..8), 0usize..5), 0..40),
        parts in 1usize..7,
    ) {
        let cells: Vec<[u32; 2]> = items.iter().map(|&((x, y), _)| [x, y]).collect();
        let weights: Vec<f64> = items.iter().map(|&(_, w)| [0.0, 0.5, 1.0, 2.0, 3.25][w]).collect();
        let p = Partition::morton(&cells, &weights, parts).unwrap();
        let (order, bounds) = oracle(&cells, &weights, parts);
        prop_assert_eq!(&p.order, &order);
        prop_assert_eq!(&p.bounds, &bounds);
        let owners = p.owners();
        for (k, &owner) in owners.iter().enumerate() {
            prop_assert_eq!(p.owner_of_key(key_of(&cells, k as u32)), owner);
        }
        let total: f64 = weights.iter().sum();
        let by_cell = cell_weights(&p, &cells, &weights);
        let heaviest = by_cell.iter().cloned().fold(0.0, f64::max);
        let each = part_weights(&p, &weights);
        for w in &each {
            prop_assert!((w - total / parts as f64).abs() <= heaviest + 1e-12, "{:?}", each);
        }
        if by_cell.len() <= 9 && parts <= 3 {
            let best = best_bottleneck(&by_cell, parts);
            let ours = each.iter().cloned().fold(0.0, f64::max);
            prop_assert!(ours <= best + heaviest + 1e-12, "{} vs best {}", ours, best);
        }
    }
}
