//! Global row numbers (feature `mpi`): the owned particles of the ranks, in rank order, are
//! the rows `0..n` of the distributed systems; a rank's local points are its owned particles
//! (rows `lo..hi`) then its ghosts, whose rows come from their owners. A rank's systems are
//! assembled by the serial code on its configuration ([`Neighbourhood::build_owned`]) and
//! their columns mapped to global rows ([`Numbering::row_block`]).
//!
//! Owned particles are in (cell key, id) order after `migrate`, so the global rows follow the
//! Morton order of the whole domain, whatever the partition: the serial systems of the
//! particles in that order are the distributed ones, row for row and bit for bit.

use crate::error::Result;
use crate::linalg::csr::Csr;
use crate::linalg::hypre::{agree_or, RowBlock};
use crate::parallel::distributed::Ghosts;
use crate::sph::neighbourhood::{Neighbourhood, OwnedRows};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The global rows of a rank's local points.
#[derive(Debug, Clone, PartialEq)]
pub struct Numbering {
    /// Every rank's first row, then the number of rows `n` (ranks + 1 entries).
    starts: Vec<u64>,
    /// The global row of every local point: the owned particles `lo..hi`, then the ghosts.
    order: Vec<u64>,
    /// This rank.
    rank: usize,
}

impl Numbering {
    /// The rows of `n_own` owned particles and of the ghosts `ghosts`: one `MPI_Allgather` of
    /// the owned counts (every rank's first row, which also gives the owner of any row), one
    /// exchange of the owned rows along the ghost lists. Collective.
    pub fn new(comm: &SimpleCommunicator, n_own: usize, ghosts: &Ghosts) -> Result<Self> {
        let mut counts = vec![0u64; comm.size() as usize];
        comm.all_gather_into(&(n_own as u64), &mut counts[..]);
        let starts: Vec<u64> = std::iter::once(0)
            .chain(counts.iter().scan(0, |at, &c| {
                *at += c;
                Some(*at)
            }))
            .collect();
        let rank = comm.rank() as usize;
        let n = *starts.last().expect("one rank at least");
        let problem = (n > 1 << 53).then(|| format!("{n} rows exceed 2^53"));
        agree_or(comm, problem, "failed")?;
        let lo = starts[rank];
        let owned: Vec<f64> = (0..n_own as u64).map(|k| (lo + k) as f64).collect();
        let ghost_rows = ghosts.values(comm, &owned)?;
        let order = (lo..lo + n_own as u64)
            .chain(ghost_rows.iter().map(|&g| g as u64))
            .collect();
        Ok(Self {
            starts,
            order,
            rank,
        })
    }

    /// The number of global rows.
    pub fn n(&self) -> usize {
        *self.starts.last().expect("one rank at least") as usize
    }

    /// This rank's first row.
    pub fn lo(&self) -> usize {
        self.starts[self.rank] as usize
    }

    /// One past this rank's last row.
    pub fn hi(&self) -> usize {
        self.starts[self.rank + 1] as usize
    }

    /// The number of owned particles (rows of this rank).
    pub fn owned(&self) -> usize {
        self.hi() - self.lo()
    }

    /// The global row of every local point (owned, then ghosts).
    pub fn order(&self) -> &[u64] {
        &self.order
    }

    /// The rank owning global row `row`.
    pub fn owner(&self, row: usize) -> usize {
        self.starts.partition_point(|&s| s <= row as u64) - 1
    }

    /// The rows of this rank's configuration, for [`Neighbourhood::build_owned`].
    pub fn rows(&self) -> OwnedRows<'_> {
        OwnedRows {
            n: self.owned(),
            order: &self.order,
        }
    }

    /// The owned rows of `local` (a matrix of this rank's configuration: rows the owned
    /// particles, columns the local points) with global columns.
    pub fn row_block(&self, local: &Csr) -> RowBlock {
        debug_assert_eq!(local.n(), self.owned(), "a row per owned particle");
        RowBlock {
            n: self.n(),
            lo: self.lo(),
            offsets: local.offsets.clone(),
            cols: (local.cols.iter())
                .map(|&c| self.order[c as usize] as usize)
                .collect(),
            vals: local.vals.clone(),
        }
    }

    /// `alpha I + gamma` times the Laplacian on `conf` (a configuration built with
    /// [`Numbering::rows`]), images folded, as [`crate::sph::assembly::Pattern::assemble`]:
    /// this rank's rows with global columns, and their right-side shifts.
    pub fn assemble(
        &self,
        conf: &Neighbourhood,
        values: &crate::boundary::images::ImageValues,
        alpha: f64,
        gamma: f64,
        coefficients: Option<&[f64]>,
    ) -> (RowBlock, Vec<f64>) {
        let system = conf
            .pattern()
            .assemble(&conf.list, values, alpha, gamma, coefficients);
        (self.row_block(&system.matrix), system.rhs_shift)
    }
}
