//! The checks that need no MPI: one rank's rows, the tiling of the ranks' ranges, and how a
//! solve's outcome is judged. The collective paths run under `mpirun` in
//! `examples/mpi_selftest.rs`.

use super::*;

/// Rows 2..4 of a 5 x 5 matrix.
fn block() -> RowBlock {
    RowBlock {
        n: 5,
        lo: 2,
        offsets: vec![0, 2, 3],
        cols: vec![1, 2, 4],
        vals: vec![-1.0, 2.0, 1.0],
    }
}

#[test]
fn a_consistent_block_has_no_problem() {
    assert_eq!(block().hi(), 4);
    assert_eq!(block().local_problem(), None);
    let empty = RowBlock {
        n: 5,
        lo: 5,
        offsets: vec![0],
        ..Default::default()
    };
    assert_eq!(empty.local_problem(), None);
}

/// A change that makes a block inconsistent.
type Spoil = fn(&mut RowBlock);

#[test]
fn each_inconsistency_of_a_block_is_named() {
    let cases: [(Spoil, &str); 6] = [
        (|b| b.offsets.clear(), "start at 0"),
        (|b| b.offsets = vec![0, 3, 2], "increase"),
        (
            |b| b.vals.pop().map(drop).unwrap_or(()),
            "3 columns and 2 values",
        ),
        (|b| b.cols[1] = 5, "column 5 is not below n = 5"),
        (|b| b.lo = 4, "rows 4..6 exceed n = 5"),
        (|b| b.n = 1 << 31, "exceed hypre's 32-bit ids"),
    ];
    for (spoil, expected) in cases {
        let mut b = block();
        spoil(&mut b);
        let problem = b.local_problem().expect("a problem");
        assert!(problem.contains(expected), "{problem}");
    }
}

/// hypre keeps repeated columns of one call apart: they are summed before, columns sorted.
#[test]
fn repeated_columns_are_summed_before_hypre_sees_them() {
    let b = RowBlock {
        n: 5,
        lo: 2,
        offsets: vec![0, 4, 4, 6],
        cols: vec![3, 1, 3, 2, 0, 0],
        vals: vec![1.0, 2.0, 0.5, 4.0, 1.0, -1.0],
    };
    let (sizes, cols, vals) = b.merged();
    assert_eq!(sizes, [3, 0, 1]);
    assert_eq!(cols, [1, 2, 3, 0]);
    assert_eq!(vals, [2.0, 4.0, 1.5, 0.0]);
}

#[test]
fn ranges_must_tile_the_rows_in_rank_order() {
    assert_eq!(tiling_problem(&[[0, 3, 7], [3, 3, 7], [3, 7, 7]]), None);
    let cases: [(&[[u64; 3]], &str); 4] = [
        (&[[0, 3, 7], [3, 7, 8]], "rank 1 has n = 8"),
        (&[[0, 3, 7], [4, 7, 7]], "rank 1 starts at row 4, not 3"),
        (&[[1, 7, 7]], "rank 0 starts at row 1"),
        (&[[0, 3, 7], [3, 6, 7]], "ends at row 6, not n = 7"),
    ];
    for (ranges, expected) in cases {
        let problem = tiling_problem(ranges).expect("a problem");
        assert!(problem.contains(expected), "{problem}");
    }
}

#[test]
fn an_empty_range_sits_at_its_first_row() {
    assert_eq!(range(&[], 4), (4, 3));
    assert_eq!(range(&[4, 5, 6], 4), (4, 6));
}

#[test]
fn the_outcome_is_judged_on_the_true_residual() {
    let params = SolveParams {
        tolerance: 1e-8,
        max_iterations: 10,
    };
    let reason = |iterations, residual| {
        outcome(Method::Pcg, iterations, residual, params)
            .err()
            .map(|e| e.reason)
    };
    assert_eq!(reason(4, 1e-9), None);
    assert_eq!(reason(10, 1e-6), Some(StopReason::IterationLimit));
    assert_eq!(reason(4, 1e-6), Some(StopReason::Breakdown));
    assert_eq!(reason(4, f64::NAN), Some(StopReason::NotFinite));
}
