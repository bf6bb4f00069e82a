//! Runs over several processes. Serial logic, always built: the Morton partition of particle
//! cells into ranges of equal weight (`partition`), the cells of the decomposition (`grid`),
//! its cuts from per-rank sums (`cuts`), ownership and ghost lists (`decomposition`), and
//! particles as flat records (`records`). With the feature `mpi`: the MPI environment and its
//! reductions (`comm`), the distributed decomposition (`distributed`: balanced cuts,
//! migration, the ghost layer), the global rows of the distributed systems and their assembly
//! (`numbering`), the pinned pressure problem's compatibility (`compatibility`), and a
//! simulation stepped on several ranks (`simulation`: fixed and ALE particles; its step's
//! start and motion in `rank_start`, its projection in `rank_projection`, its distributed
//! systems in `systems`).
//! docs/parallel.md is the design.

#[cfg(feature = "mpi")]
pub mod comm;
#[cfg(feature = "mpi")]
pub mod compatibility;
pub mod cuts;
pub mod decomposition;
#[cfg(feature = "mpi")]
pub mod distributed;
pub mod grid;
#[cfg(feature = "mpi")]
pub mod numbering;
pub mod partition;
#[cfg(feature = "mpi")]
mod rank_projection;
#[cfg(feature = "mpi")]
mod rank_start;
pub mod records;
#[cfg(feature = "mpi")]
pub mod simulation;
#[cfg(feature = "mpi")]
pub mod systems;
