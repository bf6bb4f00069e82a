//! MPI on this process (feature `mpi`): initialised once, finalised when dropped, with the
//! world communicator, the reductions the runs need (sums, maxima), the agreement on errors, the
//! all-to-all exchange of numbers, and hypre started inside it.

use crate::error::{Error, Result};
use crate::linalg::hypre::{agree_or, Hypre};
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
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

    /// The ranks sharing this rank's node (`MPI_Comm_split_type` with
    /// `MPI_COMM_TYPE_SHARED`; collective).
    pub fn ranks_on_this_node(&self) -> usize {
        self.world.split_shared(self.world.rank()).size() as usize
    }

    /// The threads of this rank's parallel loops for `solver.threads = threads`: as given, or
    /// for 0 (all cores) this node's cores shared among its ranks, at least one (collective).
    pub fn threads_per_rank(&self, threads: usize) -> usize {
        let local = self.ranks_on_this_node().max(1);
        match threads {
            0 => {
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                (cores / local).max(1)
            }
            t => t,
        }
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

/// Rank 0's `bytes` on every rank (the others pass `None`; collective).
pub fn broadcast_bytes(comm: &SimpleCommunicator, bytes: Option<Vec<u8>>) -> Vec<u8> {
    let root = comm.process_at_rank(0);
    let mut bytes = bytes.unwrap_or_default();
    let mut len = bytes.len() as u64;
    root.broadcast_into(&mut len);
    bytes.resize(len as usize, 0);
    if len > 0 {
        root.broadcast_into(&mut bytes[..]);
    }
    bytes
}

/// `u64` sum over the ranks (particle and row counts; collective).
pub fn sum_count(comm: &SimpleCommunicator, x: u64) -> u64 {
    let mut total = 0;
    comm.all_reduce_into(&x, &mut total, SystemOperation::sum());
    total
}

/// Every rank learns whether any rank has a problem: `Err` on all of them (the reason on the
/// first offender, a pointer to it on the others), so that none goes on into a collective
/// call alone (collective; [`agree_or`] with `failed`).
pub fn agree(comm: &SimpleCommunicator, problem: Option<String>) -> Result<()> {
    agree_or(comm, problem, "failed")
}

/// Sends `send[q]` to rank `q`, for every `q` (one `MPI_Alltoall` of the counts, one
/// `MPI_Alltoallv` of the numbers); returns what arrived, in rank order, with how many numbers
/// came from each rank (collective; an error on every rank if a message is too long for MPI's
/// counts).
pub fn exchange(comm: &SimpleCommunicator, send: &[Vec<f64>]) -> Result<(Vec<f64>, Vec<usize>)> {
    let size = comm.size() as usize;
    let sent: usize = send.iter().map(Vec::len).sum();
    let problem = if send.len() != size {
        Some(format!("{} messages for {size} ranks", send.len()))
    } else {
        (sent > i32::MAX as usize).then(|| format!("{sent} numbers to send exceed MPI's counts"))
    };
    agree(comm, problem)?;
    let counts: Vec<i32> = send.iter().map(|s| s.len() as i32).collect();
    let mut arriving = vec![0i32; size];
    comm.all_to_all_into(&counts[..], &mut arriving[..]);
    let total: usize = arriving.iter().map(|&c| c as usize).sum();
    agree(
        comm,
        (total > i32::MAX as usize)
            .then(|| format!("{total} numbers arriving exceed MPI's counts")),
    )?;
    let flat: Vec<f64> = send.concat();
    let mut received = vec![0.0; total];
    {
        let out = Partition::new(&flat[..], &counts[..], displacements(&counts));
        let mut into =
            PartitionMut::new(&mut received[..], &arriving[..], displacements(&arriving));
        comm.all_to_all_varcount_into(&out, &mut into);
    }
    Ok((received, arriving.iter().map(|&c| c as usize).collect()))
}

/// The offsets of consecutive blocks of `counts`.
fn displacements(counts: &[i32]) -> Vec<i32> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let d = *at;
            *at += c;
            Some(d)
        })
        .collect()
}
