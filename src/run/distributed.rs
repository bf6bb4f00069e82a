//! `isph run` on several ranks (feature `mpi`, issue 21): the case stepped by
//! `parallel::simulation::RankSimulation` on every rank, its fields gathered after each step
//! into rank 0's serial view of all particles, from which rank 0 records the run as a serial
//! run does (frames, per-step tables, errors, checkpoints, summary.json) and the other ranks
//! write nothing but their pieces of the ParaView frames. An adaptive step is rank 0's, from
//! its gathered view by the serial rule, taken by every rank. Checkpoints hold the gathered
//! state: a run restarts from one on any number of ranks, or serially, and a serial
//! checkpoint restarts on several ranks.

use super::run_loop::RunLoop;
use super::{finished, next_step_size, RanksReport, RunOptions, Summary};
use crate::case::settings::CaseSettings;
use crate::case::setup::setup;
use crate::error::Result;
use crate::geometry::vec2::Vec2;
use crate::io::checkpoint::Checkpoint;
use crate::io::pieces::write_piece;
use crate::io::units::Scales;
use crate::parallel::comm;
use crate::parallel::simulation::RankSimulation;
use crate::parallel::systems::Ranks;
use crate::time::model::StepStats;
use crate::time::step::Simulation;
use crate::time::step_size::check_resolved;
use crate::timings::Phase;
use mpi::traits::Communicator;
use std::collections::HashMap;
use std::time::Instant;

/// Numbers per particle gathered to rank 0: id, `x`, `u`, `p^{n+1/2}`, `phi`, `N^n` and the
/// ALE transport velocity `v^n`.
const RECORD: usize = 11;

/// Runs `cfg` on the ranks of `ranks` (collective); rank 0 returns the summary.
pub fn run_distributed(
    cfg: &CaseSettings,
    opts: &RunOptions,
    ranks: Ranks,
) -> Result<Option<Summary>> {
    let clock = Instant::now();
    let comm = ranks.comm;
    let s = setup(cfg);
    let mut whole = Simulation::new(s.model, s.particles);
    // a restart: every rank reads the checkpoint (the gathered state of a run on any number
    // of ranks, or a serial run's)
    if let Some(path) = &opts.restart {
        let restored = Checkpoint::read(path).and_then(|c| c.restore(cfg, &mut whole, path));
        comm::agree(comm, restored.as_ref().err().map(ToString::to_string))?;
        restored?;
    }
    let mut mine = RankSimulation::new(ranks, whole.model.clone(), &whole.particles, &cfg.name)?;
    mine.resume(whole.t, whole.steps, whole.last_dt);
    drop(whole);
    let pieces = comm.size() as usize;
    let started = match comm.rank() {
        0 => RunLoop::start_with_pieces(cfg, opts, pieces).map(Some),
        _ => Ok(None),
    };
    comm::agree(comm, started.as_ref().err().map(ToString::to_string))?;
    let mut run = started?;
    write_pieces(cfg, &mine, run.as_mut())?;
    let mut step = mine.steps + 1;
    while !finished(cfg, mine.t, step) {
        // an adaptive step: rank 0's from its gathered view (the serial rule on the serial
        // state), on every rank
        if let Some(rule) = &cfg.adaptive {
            let dt = run.as_ref().map(|r| next_step_size(rule, cfg, &r.solver));
            mine.dt = comm::sum(comm, dt.unwrap_or(0.0));
        }
        let outcome = match run.as_mut() {
            // the serial loop's step: its own check of an adaptive step, the tables written
            // when it fails
            Some(run) => run.advance_with(step, |solver| {
                let stats = mine.step()?;
                gather(&mine, Some(solver))?;
                Ok(stats)
            }),
            // the same check on the same numbers: every rank stops before the step, or none
            None => resolved(cfg, step, &mine)
                .and_then(|()| mine.step())
                .and_then(|_: StepStats| gather(&mine, None)),
        };
        let agreed = comm::agree(comm, outcome.as_ref().err().map(ToString::to_string));
        outcome?;
        agreed?;
        write_pieces(cfg, &mine, run.as_mut())?;
        let steady = run.as_ref().is_some_and(|r| r.steady_at.is_some());
        if comm::max(comm, f64::from(u8::from(steady))) > 0.0 {
            break;
        }
        step += 1;
    }
    let timings = mine.timings().max_over(comm);
    let report = spread(&mine);
    let Some(mut run) = run else {
        return Ok(None);
    };
    run.solver.timings = timings;
    let wall = clock.elapsed().as_secs_f64();
    run.finish_with(wall, |s| s.ranks = Some(report)).map(Some)
}

/// When rank 0 has just written a frame's `.pvtu` index, every rank writes its piece (its own
/// particles in output units), then rank 0 lists the frame in the `.pvd` (collective).
fn write_pieces(
    cfg: &CaseSettings,
    mine: &RankSimulation,
    run: Option<&mut RunLoop>,
) -> Result<()> {
    let comm = mine.communicator();
    let due = run.as_ref().map(|r| match r.pending_frame() {
        Some(dir) => dir.to_string_lossy().into_owned().into_bytes(),
        None => Vec::new(),
    });
    let dir = comm::broadcast_bytes(comm, due);
    if dir.is_empty() {
        return Ok(());
    }
    let dir = std::path::PathBuf::from(String::from_utf8_lossy(&dir).into_owned());
    let scaled = Scales::of(cfg).particles(&mine.owned);
    let rank = comm.rank() as usize;
    let written = write_piece(
        &dir,
        (&cfg.name, cfg.vtk_format),
        (mine.steps, rank),
        &scaled,
    );
    comm::agree(comm, written.err().map(|e| e.to_string()))?;
    let committed = run.map_or(Ok(()), RunLoop::commit_frame);
    comm::agree(comm, committed.as_ref().err().map(ToString::to_string))?;
    committed
}

/// `time::step_size::check_resolved` of an adaptive step, as rank 0's `RunLoop` checks it.
fn resolved(cfg: &CaseSettings, step: usize, mine: &RankSimulation) -> Result<()> {
    match cfg.adaptive {
        Some(_) => check_resolved(step, mine.t, mine.dt, cfg.t_end),
        None => Ok(()),
    }
}

/// How the run is spread over the ranks at the end (collective).
fn spread(mine: &RankSimulation) -> RanksReport {
    let comm = mine.communicator();
    let size = comm.size() as usize;
    let imbalance = mine.imbalance();
    let memory = crate::timings::peak_memory_mb();
    let peak = comm::max(comm, memory.unwrap_or(f64::NAN));
    let ghosts = mine.ghost_count() as f64 / (mine.owned.len() as f64).max(1.0);
    RanksReport {
        ranks: size,
        imbalance,
        rebalances: mine.rebalances,
        peak_memory_mb_per_rank: memory.map(|_| peak),
        ghost_fraction: comm::max(comm, ghosts),
    }
}

/// Every rank's particles to rank 0, written into `solver` (rank 0's view) by id, with the
/// time reached. Collective.
fn gather(mine: &RankSimulation, solver: Option<&mut Simulation>) -> Result<()> {
    let comm = mine.communicator();
    let o = &mine.owned;
    let mut record = Vec::with_capacity(RECORD * o.len());
    for k in 0..o.len() {
        let a = o.advection.get(k).copied().unwrap_or_default();
        let w = o.transport.get(k).copied().unwrap_or_default();
        let (x, v, p, phi) = (o.pos[k], o.vel[k], o.pressure[k], o.phi[k]);
        let id = f64::from(o.id[k]);
        record.extend([id, x.x, x.y, v.x, v.y, p, phi, a.x, a.y, w.x, w.y]);
    }
    let mut send = vec![Vec::new(); comm.size() as usize];
    send[0] = record;
    let (all, _) = mine.charge(Phase::Exchange, || comm::exchange(comm, &send))?;
    let Some(solver) = solver else {
        return Ok(());
    };
    let p = &mut solver.particles;
    let at: HashMap<u32, usize> = p.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    let moving = !mine.model.params.motion.is_fixed();
    p.advection.resize(p.len(), Vec2::ZERO);
    if moving {
        p.transport.resize(p.len(), Vec2::ZERO);
    }
    for r in all.chunks_exact(RECORD) {
        let k = at[&(r[0] as u32)];
        p.pos[k] = Vec2::new(r[1], r[2]);
        p.vel[k] = Vec2::new(r[3], r[4]);
        p.pressure[k] = r[5];
        p.phi[k] = r[6];
        p.advection[k] = Vec2::new(r[7], r[8]);
        if moving {
            p.transport[k] = Vec2::new(r[9], r[10]);
        }
    }
    solver.t = mine.t;
    solver.steps = mine.steps;
    solver.last_dt = mine.dt;
    Ok(())
}
