//! Runs over several processes: with the feature `mpi`, the MPI environment and its
//! reductions (`comm`). The domain decomposition of issue 21 (partition, ghost exchange,
//! migration, distributed assembly) builds on these.

#[cfg(feature = "mpi")]
pub mod comm;
