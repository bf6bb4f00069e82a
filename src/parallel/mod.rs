//! Runs over several processes: the Morton partition of particle cells into ranges of equal
//! weight (serial, always built), the cells of the decomposition and its cuts from per-rank
//! sums (serial logic), and, with the feature `mpi`, the MPI environment and its reductions
//! (`comm`). The domain decomposition of issue 21 (ghost exchange, migration, distributed
//! assembly) builds on these; docs/parallel.md is its design.

#[cfg(feature = "mpi")]
pub mod comm;
pub mod cuts;
pub mod grid;
pub mod partition;
