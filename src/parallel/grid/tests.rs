//! The cells near a point against every periodic copy of every cell's points.

use super::*;
use proptest::prelude::*;

/// Whether some periodic copy of `q` is within `radius` of `p` (copies up to two periods away).
fn near(domain: &Domain, p: Vec2, q: Vec2, radius: f64) -> bool {
    let copies = |a: usize| if domain.periodic[a] { -2..=2 } else { 0..=0 };
    copies(0).any(|sx| {
        copies(1).any(|sy| {
            let shift = Vec2::new(sx as f64 * domain.length(0), sy as f64 * domain.length(1));
            (p - (q + shift)).norm() < radius
        })
    })
}

#[test]
fn periodic_axes_hold_whole_cells_and_open_axes_reach_out() {
    let domain = Domain {
        lo: Vec2::new(0.0, 0.0),
        hi: Vec2::new(1.0, 0.5),
        periodic: [true, false],
    };
    let g = Grid::new(&domain, 0.3).unwrap();
    assert_eq!(g.n, [3, 2]);
    assert!((g.width.x - 1.0 / 3.0).abs() < 1e-15 && g.width.y == 0.3);
    // wrapped along x, clamped along y (below and above the box)
    assert_eq!(g.cell(Vec2::new(1.05, -7.0)), [0, 0]);
    assert_eq!(g.cell(Vec2::new(-0.05, 9.0)), [2, 1]);
    // the far side of the period is near, the open ends are near everything beyond them
    let mut keys = Vec::new();
    g.for_each_cell_near(Vec2::new(0.01, 10.0), 0.05, |k| keys.push(k));
    keys.sort_unstable();
    assert_eq!(keys, [morton(0, 1), morton(2, 1)]);
}

#[test]
fn bad_cells_are_refused() {
    let domain = Domain {
        lo: Vec2::new(0.0, 0.0),
        hi: Vec2::new(1.0, 1.0),
        periodic: [false, false],
    };
    for cell in [0.0, -1.0, f64::NAN, 1e-12] {
        let e = Grid::new(&domain, cell).unwrap_err().to_string();
        assert!(e.contains("decomposition grid"), "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Every cell holding a point within the radius of `p` (through any periodic copy) is
    /// visited; points outside the box on the open axes included.
    #[test]
    fn the_cells_near_a_point_hold_every_point_near_it(
        raw in proptest::collection::vec((-0.2f64..1.2, -0.2f64..1.2), 1..60),
        cell in 0.05f64..0.6,
        radius in 0.01f64..0.5,
        px in any::<bool>(),
        py in any::<bool>(),
    ) {
        let domain = Domain { lo: Vec2::new(0.0, 0.0), hi: Vec2::new(1.0, 0.8), periodic: [px, py] };
        prop_assume!(!(px || py) || 2.0 * radius <= 0.8);
        let g = Grid::new(&domain, cell).unwrap();
        let points: Vec<Vec2> = raw.iter().map(|&(x, y)| domain.wrap(Vec2::new(x, y))).collect();
        for &p in &points {
            let mut keys = Vec::new();
            g.for_each_cell_near(p, radius, |k| keys.push(k));
            prop_assert!(keys.contains(&g.key(p)));
            for &q in &points {
                if near(&domain, p, q, radius) {
                    prop_assert!(keys.contains(&g.key(q)), "{:?} near {:?}", q, p);
                }
            }
        }
    }
}
