//! Wall-clock split of the time step, for benchmarks and the run summary.

use std::time::{Duration, Instant};

/// Accumulated time in each phase of the step.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// Image generation and neighbour search.
    pub neighbours: f64,
    /// Sparse assembly and explicit operators.
    pub assembly: f64,
    /// Preconditioner setup: incomplete factorisations, multigrid hierarchies.
    pub setup: f64,
    /// PCG on the two viscous systems.
    pub viscous_solve: f64,
    /// PCG on the pressure system.
    pub pressure_solve: f64,
    /// Broyden position update (ALE particles: their explicit positions).
    pub position_update: f64,
    /// On several ranks: the ghosts' values sent along the ghost lists and the fields gathered
    /// to rank 0 (0 in one process).
    pub exchange: f64,
}

/// Which phase a piece of work belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// See [`Timings::neighbours`].
    Neighbours,
    /// See [`Timings::assembly`].
    Assembly,
    /// See [`Timings::setup`].
    Setup,
    /// See [`Timings::viscous_solve`].
    ViscousSolve,
    /// See [`Timings::pressure_solve`].
    PressureSolve,
    /// See [`Timings::position_update`].
    PositionUpdate,
    /// See [`Timings::exchange`].
    Exchange,
}

impl Timings {
    /// Runs `work`, charging its duration to `phase`.
    pub fn time<T>(&mut self, phase: Phase, work: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = work();
        self.add(phase, start.elapsed());
        out
    }

    /// Charges `d` to `phase`.
    pub fn add(&mut self, phase: Phase, d: Duration) {
        let s = d.as_secs_f64();
        match phase {
            Phase::Neighbours => self.neighbours += s,
            Phase::Assembly => self.assembly += s,
            Phase::Setup => self.setup += s,
            Phase::ViscousSolve => self.viscous_solve += s,
            Phase::PressureSolve => self.pressure_solve += s,
            Phase::PositionUpdate => self.position_update += s,
            Phase::Exchange => self.exchange += s,
        }
    }

    /// Sum of all phases.
    pub fn total(&self) -> f64 {
        self.neighbours
            + self.assembly
            + self.setup
            + self.viscous_solve
            + self.pressure_solve
            + self.position_update
            + self.exchange
    }

    /// Each phase's largest value over the ranks (collective; feature `mpi`).
    #[cfg(feature = "mpi")]
    pub fn max_over(self, comm: &mpi::topology::SimpleCommunicator) -> Self {
        let all = [
            self.neighbours,
            self.assembly,
            self.setup,
            self.viscous_solve,
            self.pressure_solve,
            self.position_update,
            self.exchange,
        ];
        let m = all.map(|v| crate::parallel::comm::max(comm, v));
        Self {
            neighbours: m[0],
            assembly: m[1],
            setup: m[2],
            viscous_solve: m[3],
            pressure_solve: m[4],
            position_update: m[5],
            exchange: m[6],
        }
    }
}

/// The peak resident memory of this process in MB (`VmHWM` of `/proc/self/status`; `None`
/// where that is not available).
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
