//! MPI on this process (feature `mpi`): initialised once, finalised when dropped, with the
//! world communicator, the reductions the runs need (sums, maxima) and hypre started inside it.

use crate::error::{Error, Result};
use crate::linalg::hypre::Hypre;
use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// MPI initialised on this process (`MPI_Init`); `MPI_Finalize` when dropped.
pub struct Mpi {
    // the communicator is a handle into the universe: dropped first
    world: SimpleCommunicator,
    universe: Universe,
}

impl Mpi {
    /// Initialises MPI; an error if it already was (only one `Mpi` per process).
    pub fn init() -> Result<Self> {
        let universe = mpi::initialize().ok_or_else(|| Error::Mpi {
            message: "MPI is already initialised in this process".into(),
        })?;
        Ok(Self {
            world: universe.world(),
            universe,
        })
    }

    /// hypre started inside this MPI (`HYPRE_Init`), finalised when the token is dropped.
    pub fn hypre(&self) -> Result<Hypre<'_>> {
        Hypre::init(&self.universe)
    }

    /// `MPI_COMM_WORLD`.
    pub fn world(&self) -> &SimpleCommunicator {
        &self.world
    }

    /// This process's rank in the world.
    pub fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    /// The number of ranks.
    pub fn size(&self) -> usize {
        self.world.size() as usize
    }
}

/// `sum_r x_r` over the ranks of `comm`, on every rank (collective).
pub fn sum(comm: &SimpleCommunicator, x: f64) -> f64 {
    let mut total = 0.0;
    comm.all_reduce_into(&x, &mut total, SystemOperation::sum());
    total
}

/// `max_r x_r` over the ranks of `comm`, on every rank (collective; a NaN on any rank is not
/// guaranteed to come through: check finiteness before reducing).
pub fn max(comm: &SimpleCommunicator, x: f64) -> f64 {
    let mut top = 0.0;
    comm.all_reduce_into(&x, &mut top, SystemOperation::max());
    top
}

/// Entry-wise sums of `x` over the ranks (every rank gives as many entries; collective).
pub fn sum_each(comm: &SimpleCommunicator, x: &[f64]) -> Vec<f64> {
    let mut total = vec![0.0; x.len()];
    comm.all_reduce_into(x, &mut total[..], SystemOperation::sum());
    total
}

/// `u64` sum over the ranks (particle and row counts; collective).
pub fn sum_count(comm: &SimpleCommunicator, x: u64) -> u64 {
    let mut total = 0;
    comm.all_reduce_into(&x, &mut total, SystemOperation::sum());
    total
}
