//! Ownership against the serial partition, and the ghost lists against every pair by brute
//! force (every periodic copy).

use super::*;
use crate::geometry::domain::Domain;
use crate::parallel::partition::Partition;
use proptest::prelude::*;

/// Whether some periodic copy of `q` is within `radius` of `p`.
fn near(domain: &Domain, p: Vec2, q: Vec2, radius: f64) -> bool {
    let copies = |a: usize| if domain.periodic[a] { -2..=2 } else { 0..=0 };
    copies(0).any(|sx| {
        copies(1).any(|sy| {
            let s = Vec2::new(sx as f64 * domain.length(0), sy as f64 * domain.length(1));
            (p - (q + s)).norm() < radius
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The owner of each point is its part in the serial partition of the points' cells; every
    /// point within `radius` of a point of rank `q` (not owned by `q`) is in some rank's ghost
    /// list for `q`, and no rank lists its own points.
    #[test]
    fn every_neighbour_of_a_rank_is_its_ghost(
        raw in proptest::collection::vec((-0.1f64..1.1, -0.1f64..0.9), 1..80),
        cell in 0.1f64..0.4,
        radius in 0.02f64..0.3,
        parts in 1usize..5,
        px in any::<bool>(),
        py in any::<bool>(),
    ) {
        let domain = Domain { lo: Vec2::new(0.0, 0.0), hi: Vec2::new(1.0, 0.8), periodic: [px, py] };
        prop_assume!(2.0 * radius <= 0.8);
        let grid = Grid::new(&domain, cell).unwrap();
        let pos: Vec<Vec2> = raw.iter().map(|&(x, y)| domain.wrap(Vec2::new(x, y))).collect();
        let cells: Vec<[u32; 2]> = pos.iter().map(|&p| grid.cell(p)).collect();
        let partition = Partition::morton(&cells, &vec![1.0; pos.len()], parts).unwrap();
        let d = Decomposition { grid, splitters: partition.splitters.clone() };
        let owners = partition.owners();
        for (k, &p) in pos.iter().enumerate() {
            prop_assert_eq!(d.owner(p), owners[k]);
        }
        // each rank's points (global index), and what it sends to each rank
        let held: Vec<Vec<usize>> = (0..parts)
            .map(|r| (0..pos.len()).filter(|&k| owners[k] == r).collect())
            .collect();
        let mut ghosts: Vec<Vec<usize>> = vec![Vec::new(); parts];
        for (r, mine) in held.iter().enumerate() {
            let p: Vec<Vec2> = mine.iter().map(|&k| pos[k]).collect();
            let lists = d.ghost_lists(r, &p, radius);
            prop_assert!(lists[r].is_empty());
            for (q, list) in lists.iter().enumerate() {
                ghosts[q].extend(list.iter().map(|&i| mine[i as usize]));
            }
        }
        for q in 0..parts {
            for &i in &held[q] {
                for j in (0..pos.len()).filter(|&j| owners[j] != q) {
                    if near(&domain, pos[i], pos[j], radius) {
                        prop_assert!(ghosts[q].contains(&j), "{} of rank {} misses {}", i, q, j);
                    }
                }
            }
        }
    }
}
