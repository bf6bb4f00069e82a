//! hypre (feature `mpi`): distributed sparse systems solved by BoomerAMG-preconditioned PCG,
//! GMRES or BiCGSTAB over MPI. Each rank gives its rows of a global square matrix with global
//! column ids ([`RowBlock`]); [`DistributedMatrix::solve`] answers with the [`SolveInfo`] /
//! [`SolveError`] of every other solve of `linalg`.
//!
//! `ffi` holds the hand-written declarations; `objects` and `solvers` the RAII handles that destroy
//! hypre's objects when dropped; `system` the checked row blocks and the solve. The lifetimes tie every
//! hypre object to the [`Hypre`] token and the token to MPI's `Universe`, so nothing outlives
//! `HYPRE_Finalize` or `MPI_Finalize`.
//!
//! [`SolveInfo`]: crate::linalg::solve::SolveInfo
//! [`SolveError`]: crate::linalg::solve::SolveError

pub mod ffi;
mod objects;
mod solvers;
mod system;

pub use system::{DistributedMatrix, RowBlock, SolveOutcome};

use crate::error::{Error, Result};
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether a [`Hypre`] token is alive in this process.
static ACTIVE: AtomicBool = AtomicBool::new(false);

/// hypre initialised on this rank (`HYPRE_Init`), finalised when dropped; borrows the MPI
/// universe it runs in, which therefore outlives it.
pub struct Hypre<'u> {
    _universe: PhantomData<&'u mpi::environment::Universe>,
}

impl<'u> Hypre<'u> {
    /// Initialises hypre inside an initialised MPI `universe`; an error while another token
    /// is alive (its drop would finalise hypre under the other's objects).
    pub fn init(_universe: &'u mpi::environment::Universe) -> Result<Self> {
        if ACTIVE.swap(true, Ordering::SeqCst) {
            return Err(Error::Hypre {
                call: "HYPRE_Init".into(),
                code: 0,
                description: "hypre is already initialised in this process".into(),
            });
        }
        // SAFETY: MPI is initialised (the universe exists); HYPRE_Init takes no arguments
        if let Err(e) = check("HYPRE_Init", unsafe { ffi::HYPRE_Init() }) {
            ACTIVE.store(false, Ordering::SeqCst);
            return Err(e);
        }
        Ok(Self {
            _universe: PhantomData,
        })
    }
}

impl Drop for Hypre<'_> {
    fn drop(&mut self) {
        // SAFETY: every hypre object borrows this token, so all are destroyed by now
        unsafe {
            ffi::HYPRE_Finalize();
        }
        ACTIVE.store(false, Ordering::SeqCst);
    }
}

/// Every rank learns whether any rank has a problem: `Err` on all of them (the reason on the
/// first offender, `rank R {elsewhere} (see its error)` on the others), so that none goes on
/// into a collective call alone (collective). `parallel::comm::agree` is this one.
pub fn agree_or(comm: &SimpleCommunicator, problem: Option<String>, elsewhere: &str) -> Result<()> {
    let size = comm.size();
    let mine = if problem.is_some() { comm.rank() } else { size };
    let mut first = size;
    comm.all_reduce_into(&mine, &mut first, SystemOperation::min());
    match (first == size, problem) {
        (true, _) => Ok(()),
        (false, Some(p)) if first == comm.rank() => Err(Error::Distributed {
            message: format!("rank {first}: {p}"),
        }),
        (false, _) => Err(Error::Distributed {
            message: format!("rank {first} {elsewhere} (see its error)"),
        }),
    }
}

/// `Ok` for a zero return code; otherwise hypre's error flag is cleared and the call named.
pub(crate) fn check(call: &str, code: ffi::HypreInt) -> Result<()> {
    if code == 0 {
        return Ok(());
    }
    // SAFETY: reading and clearing hypre's global error flag
    let argument = unsafe {
        let argument = ffi::HYPRE_GetErrorArg();
        ffi::HYPRE_ClearAllErrors();
        argument
    };
    Err(Error::Hypre {
        call: call.to_string(),
        code,
        description: describe(code, argument),
    })
}

/// The bits of a hypre error code in words.
fn describe(code: ffi::HypreInt, argument: ffi::HypreInt) -> String {
    let bits = [
        (ffi::HYPRE_ERROR_GENERIC, "generic error".to_string()),
        (ffi::HYPRE_ERROR_MEMORY, "out of memory".to_string()),
        (ffi::HYPRE_ERROR_ARG, format!("bad argument {argument}")),
        (ffi::HYPRE_ERROR_CONV, "did not converge".to_string()),
    ];
    let words: Vec<String> = bits
        .into_iter()
        .filter(|(bit, _)| code & bit != 0)
        .map(|(_, word)| word)
        .collect();
    if words.is_empty() {
        format!("unknown error {code}")
    } else {
        words.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_codes_are_described_bit_by_bit() {
        assert_eq!(describe(1 | 4, 3), "generic error, bad argument 3");
        assert_eq!(describe(256, 0), "did not converge");
        assert_eq!(describe(64, 0), "unknown error 64");
    }
}
