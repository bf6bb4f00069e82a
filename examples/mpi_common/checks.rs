//! The check reporting shared by the MPI examples (included with `#[path]`): a check passes
//! when it passed on every rank; rank 0 prints one line per check and the tally; the exit
//! code is 1 on a failure or an error.

use isph::parallel::comm;
use mpi::topology::SimpleCommunicator;
use mpi::traits::Communicator;
use std::process::ExitCode;

/// The exit code of an example whose `run` gave the number of failed checks (or an error,
/// printed with the example's `name`).
pub fn exit_code(name: &str, run: isph::Result<usize>) -> ExitCode {
    match run {
        Ok(0) => ExitCode::SUCCESS,
        Ok(_) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("{name}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Results agreed over the ranks: a check passes when it passed on every rank.
pub struct Checks<'a> {
    pub comm: &'a SimpleCommunicator,
    pub passed: usize,
    pub failed: usize,
}

impl<'a> Checks<'a> {
    pub fn new(comm: &'a SimpleCommunicator) -> Self {
        Self {
            comm,
            passed: 0,
            failed: 0,
        }
    }

    pub fn check(&mut self, name: &str, ok: bool, detail: &str) {
        let ok = comm::max(self.comm, if ok { 0.0 } else { 1.0 }) == 0.0;
        if ok {
            self.passed += 1;
        } else {
            self.failed += 1;
        }
        if self.rank() == 0 {
            let verdict = if ok { "ok  " } else { "FAIL" };
            println!("{verdict} {name} (P = {}): {detail}", self.size());
        }
    }

    /// Prints `{label}: N passed, M failed` on rank 0; the number failed.
    pub fn finish(&self, label: &str) -> usize {
        if self.rank() == 0 {
            println!("{label}: {} passed, {} failed", self.passed, self.failed);
        }
        self.failed
    }

    pub fn rank(&self) -> usize {
        self.comm.rank() as usize
    }

    pub fn size(&self) -> usize {
        self.comm.size() as usize
    }
}

/// Whether `error` is a `Distributed` error that says `expected`; where one rank is at fault
/// (`offender`: `Some(true)` on it), the others' message points at it instead.
#[allow(dead_code, reason = "not every example checks refusals")]
pub fn refused(error: &Option<isph::Error>, offender: Option<bool>, expected: &str) -> bool {
    let Some(isph::Error::Distributed { message }) = error else {
        return false;
    };
    match offender {
        Some(false) => message.contains("see its error"),
        _ => message.contains(expected),
    }
}
