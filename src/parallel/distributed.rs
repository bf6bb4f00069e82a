//! The decomposition over MPI (feature `mpi`): balanced cuts from the particles each rank
//! holds, particles migrated to their owners, and the ghost layer.
//!
//! Every call here is collective on its communicator; a problem on one rank is an error on
//! all of them (`comm::agree`).

use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::parallel::comm::{agree, exchange};
use crate::parallel::cuts::{splitters, GlobalKeys, LocalKeys};
use crate::parallel::decomposition::Decomposition;
use crate::parallel::grid::Grid;
use crate::parallel::records::{pack, unpack, Layout};
use crate::sph::particles::Particles;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// This rank's keys, asked about together with every other rank's.
struct MpiKeys<'a> {
    comm: &'a SimpleCommunicator,
    local: LocalKeys,
}

impl MpiKeys<'_> {
    fn reduce(&self, local: Vec<u64>, op: SystemOperation) -> Vec<u64> {
        let mut all = vec![0u64; local.len()];
        self.comm.all_reduce_into(&local[..], &mut all[..], op);
        all
    }
}

impl GlobalKeys for MpiKeys<'_> {
    fn below(&self, keys: &[u64]) -> Vec<u64> {
        let local = keys.iter().map(|&k| self.local.below(k)).collect();
        self.reduce(local, SystemOperation::sum())
    }

    fn first_at_or_above(&self, keys: &[u64]) -> Vec<u64> {
        let local = keys
            .iter()
            .map(|&k| self.local.first_at_or_above(k))
            .collect();
        self.reduce(local, SystemOperation::min())
    }

    fn totals(&self) -> (u64, Option<u64>) {
        let total = self.reduce(vec![self.local.total()], SystemOperation::sum())[0];
        // the largest key plus one, 0 for a rank without items
        let top = self.local.top().map_or(0, |k| k + 1);
        let top = self.reduce(vec![top], SystemOperation::max())[0];
        (total, top.checked_sub(1))
    }
}

impl Decomposition {
    /// The cuts of `grid`'s cells among the ranks of `comm` that balance the weights
    /// (`weights[k]` for the particle at `pos[k]`, or one each): the splitters
    /// [`crate::parallel::partition::Partition::morton`] gives on every rank's particles
    /// gathered, found by bisection (`parallel::cuts`). Collective.
    pub fn balance(
        comm: &SimpleCommunicator,
        grid: Grid,
        pos: &[Vec2],
        weights: Option<&[u64]>,
    ) -> Result<Self> {
        let problem = weights
            .filter(|w| w.len() != pos.len())
            .map(|w| format!("{} weights for {} particles", w.len(), pos.len()));
        agree(comm, problem)?;
        let keys: Vec<u64> = pos.iter().map(|&p| grid.key(p)).collect();
        let ones = vec![1; pos.len()];
        let mut global = MpiKeys {
            comm,
            local: LocalKeys::new(&keys, weights.unwrap_or(&ones)),
        };
        if global.totals().0 == 0 {
            // nothing weighs: equal counts, as the serial rule
            global.local = global.local.counted();
        }
        let splitters = splitters(&global, comm.size() as usize);
        Ok(Self { grid, splitters })
    }
}

/// The layout every rank's particles share and their volume (ranks without particles take
/// them from the others); the same error on every rank if two ranks with particles disagree.
fn agreed_layout(comm: &SimpleCommunicator, p: &Particles) -> Result<(Layout, f64)> {
    let held = !p.is_empty();
    let bits = Layout::of(p).bits();
    let (mut any, mut every) = (0u32, 0u32);
    comm.all_reduce_into(
        &(if held { bits } else { 0 }),
        &mut any,
        SystemOperation::bitwise_or(),
    );
    let mine = if held { bits } else { u32::MAX };
    comm.all_reduce_into(&mine, &mut every, SystemOperation::bitwise_and());
    let (mut top, mut bottom) = (0.0f64, 0.0f64);
    let v = if held { p.volume } else { f64::NEG_INFINITY };
    comm.all_reduce_into(&v, &mut top, SystemOperation::max());
    let v = if held { p.volume } else { f64::INFINITY };
    comm.all_reduce_into(&v, &mut bottom, SystemOperation::min());
    // every rank decides from the same reduced numbers: no agreement needed
    let message = if top.is_finite() && any != every {
        format!(
            "the particles' fields differ between ranks: {:?} on some, only {:?} on all",
            Layout::from_bits(any),
            Layout::from_bits(every)
        )
    } else if top != bottom && top.is_finite() {
        format!("the particle volume differs between ranks: {bottom} to {top}")
    } else {
        let volume = if top.is_finite() { top } else { p.volume };
        return Ok((Layout::from_bits(any), volume));
    };
    Err(Error::Distributed { message })
}

/// Sends particles `lists[q]` of `p` to rank `q` (every field, with the ids); the particles
/// received, in rank order, and how many came from each rank. Collective.
fn send_particles(
    comm: &SimpleCommunicator,
    p: &Particles,
    lists: &[Vec<u32>],
) -> Result<(Particles, Vec<usize>)> {
    let (layout, volume) = agreed_layout(comm, p)?;
    let send: Vec<Vec<f64>> = lists
        .iter()
        .map(|list| {
            let mut out = Vec::new();
            pack(p, layout, list, &mut out);
            out
        })
        .collect();
    let (records, counts) = exchange(comm, &send)?;
    let mut received = Particles {
        volume,
        ..Default::default()
    };
    unpack(&records, layout, &mut received)?;
    let width = layout.width();
    Ok((received, counts.iter().map(|c| c / width).collect()))
}

/// Every particle sent to the rank owning its position under `d`, those it keeps with those
/// it receives sorted by (cell key, id): the owned particles, in the same order whatever rank
/// held them before. Collective.
pub fn migrate(comm: &SimpleCommunicator, d: &Decomposition, p: &Particles) -> Result<Particles> {
    let problem = (d.parts() != comm.size() as usize).then(|| {
        format!(
            "a decomposition into {} parts on {} ranks",
            d.parts(),
            comm.size()
        )
    });
    agree(comm, problem)?;
    let mut lists = vec![Vec::new(); d.parts()];
    for (k, &x) in p.pos.iter().enumerate() {
        lists[d.owner(x)].push(k as u32);
    }
    let (mut owned, _) = send_particles(comm, p, &lists)?;
    let keys: Vec<(u64, u32)> = owned
        .pos
        .iter()
        .zip(&owned.id)
        .map(|(&x, &id)| (d.grid.key(x), id))
        .collect();
    let mut order: Vec<u32> = (0..owned.len() as u32).collect();
    order.sort_unstable_by_key(|&k| keys[k as usize]);
    owned.permute(&order);
    Ok(owned)
}

/// The ghost layer of a rank: the other ranks' particles within the ghost radius of its
/// region, with the lists of its own particles it sends to each rank.
#[derive(Debug, Clone)]
pub struct Ghosts {
    /// The ghosts, in rank order (each rank's in its own order), every field with its id.
    pub particles: Particles,
    /// How many ghosts came from each rank.
    pub from: Vec<usize>,
    /// The owned particles sent to each rank, by local index.
    send: Vec<Vec<u32>>,
}

impl Ghosts {
    /// The ghosts of `owned` (this rank's particles, all owned under `d`) within `radius` of
    /// the regions (support plus skin). Collective.
    pub fn build(
        comm: &SimpleCommunicator,
        d: &Decomposition,
        owned: &Particles,
        radius: f64,
    ) -> Result<Self> {
        let me = comm.rank() as usize;
        let stray = owned.pos.iter().position(|&x| d.owner(x) != me);
        let problem = if d.parts() != comm.size() as usize {
            Some(format!("{} parts on {} ranks", d.parts(), comm.size()))
        } else {
            stray.map(|k| format!("particle {} is not its own (migrate first)", owned.id[k]))
        };
        agree(comm, problem)?;
        let send = d.ghost_lists(me, &owned.pos, radius);
        let (particles, from) = send_particles(comm, owned, &send)?;
        Ok(Self {
            particles,
            from,
            send,
        })
    }

    /// The ghosts' state again from the same owned particles (moved, new fields), along the
    /// same lists: valid while no particle has moved more than half the skin since
    /// [`Ghosts::build`]. Collective.
    pub fn refresh(&mut self, comm: &SimpleCommunicator, owned: &Particles) -> Result<()> {
        let short = self
            .send
            .iter()
            .flatten()
            .find(|&&k| k as usize >= owned.len());
        let problem = short.map(|k| format!("ghost {k} of {} particles", owned.len()));
        agree(comm, problem)?;
        let (particles, from) = send_particles(comm, owned, &self.send)?;
        // the same lists on every rank: the same counts arrive
        debug_assert_eq!(from, self.from);
        self.particles = particles;
        Ok(())
    }

    /// The ghosts' values of a per-particle quantity, from `owned[k]` of each owned particle
    /// `k` (a field, a global row number below 2^53), sent along the lists: in the ghosts'
    /// order. Collective.
    pub fn values(&self, comm: &SimpleCommunicator, owned: &[f64]) -> Result<Vec<f64>> {
        let short = self
            .send
            .iter()
            .flatten()
            .any(|&k| k as usize >= owned.len());
        let problem = short.then(|| format!("ghost values from {} values", owned.len()));
        agree(comm, problem)?;
        let send: Vec<Vec<f64>> = (self.send.iter())
            .map(|list| list.iter().map(|&k| owned[k as usize]).collect())
            .collect();
        let (values, from) = exchange(comm, &send)?;
        debug_assert_eq!(from, self.from);
        Ok(values)
    }

    /// How many particles this rank sends as ghosts (counted once per rank they go to).
    pub fn sent(&self) -> usize {
        self.send.iter().map(Vec::len).sum()
    }
}
