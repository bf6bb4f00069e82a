//! hypre's ParCSR Krylov methods preconditioned by one BoomerAMG V-cycle, as one RAII solver
//! that destroys both when dropped.

use super::ffi::{self, HypreInt, HypreReal, HypreSolver};
use super::objects::{IjMatrix, IjVector};
use super::{check, Hypre};
use crate::error::Result;
use crate::linalg::fallback::GMRES_RESTART;
use crate::linalg::solve::{Method, SolveParams};
use mpi::ffi::MPI_Comm;
use std::marker::PhantomData;
use std::ptr::null_mut;

type Handle = HypreSolver;
type Setter<T> = unsafe extern "C" fn(Handle, T) -> HypreInt;
type Getter<T> = unsafe extern "C" fn(Handle, *mut T) -> HypreInt;

/// One Krylov method's functions: hypre gives PCG, GMRES and BiCGSTAB the same signatures.
struct KrylovFns {
    name: &'static str,
    create: unsafe extern "C" fn(MPI_Comm, *mut Handle) -> HypreInt,
    destroy: unsafe extern "C" fn(Handle) -> HypreInt,
    tol: Setter<HypreReal>,
    max_iter: Setter<HypreInt>,
    print_level: Setter<HypreInt>,
    logging: Setter<HypreInt>,
    precond: unsafe extern "C" fn(Handle, ffi::ParSolverFn, ffi::ParSolverFn, Handle) -> HypreInt,
    setup: ffi::ParSolverFn,
    solve: ffi::ParSolverFn,
    iterations: Getter<HypreInt>,
    residual: Getter<HypreReal>,
}

/// The function table of `method`.
fn table(method: Method) -> &'static KrylovFns {
    use ffi::*;
    static PCG: KrylovFns = KrylovFns {
        name: "HYPRE_ParCSRPCG",
        create: HYPRE_ParCSRPCGCreate,
        destroy: HYPRE_ParCSRPCGDestroy,
        tol: HYPRE_ParCSRPCGSetTol,
        max_iter: HYPRE_ParCSRPCGSetMaxIter,
        print_level: HYPRE_ParCSRPCGSetPrintLevel,
        logging: HYPRE_ParCSRPCGSetLogging,
        precond: HYPRE_ParCSRPCGSetPrecond,
        setup: HYPRE_ParCSRPCGSetup,
        solve: HYPRE_ParCSRPCGSolve,
        iterations: HYPRE_ParCSRPCGGetNumIterations,
        residual: HYPRE_ParCSRPCGGetFinalRelativeResidualNorm,
    };
    static GMRES: KrylovFns = KrylovFns {
        name: "HYPRE_ParCSRGMRES",
        create: HYPRE_ParCSRGMRESCreate,
        destroy: HYPRE_ParCSRGMRESDestroy,
        tol: HYPRE_ParCSRGMRESSetTol,
        max_iter: HYPRE_ParCSRGMRESSetMaxIter,
        print_level: HYPRE_ParCSRGMRESSetPrintLevel,
        logging: HYPRE_ParCSRGMRESSetLogging,
        precond: HYPRE_ParCSRGMRESSetPrecond,
        setup: HYPRE_ParCSRGMRESSetup,
        solve: HYPRE_ParCSRGMRESSolve,
        iterations: HYPRE_ParCSRGMRESGetNumIterations,
        residual: HYPRE_ParCSRGMRESGetFinalRelativeResidualNorm,
    };
    static BICGSTAB: KrylovFns = KrylovFns {
        name: "HYPRE_ParCSRBiCGSTAB",
        create: HYPRE_ParCSRBiCGSTABCreate,
        destroy: HYPRE_ParCSRBiCGSTABDestroy,
        tol: HYPRE_ParCSRBiCGSTABSetTol,
        max_iter: HYPRE_ParCSRBiCGSTABSetMaxIter,
        print_level: HYPRE_ParCSRBiCGSTABSetPrintLevel,
        logging: HYPRE_ParCSRBiCGSTABSetLogging,
        precond: HYPRE_ParCSRBiCGSTABSetPrecond,
        setup: HYPRE_ParCSRBiCGSTABSetup,
        solve: HYPRE_ParCSRBiCGSTABSolve,
        iterations: HYPRE_ParCSRBiCGSTABGetNumIterations,
        residual: HYPRE_ParCSRBiCGSTABGetFinalRelativeResidualNorm,
    };
    match method {
        Method::Pcg => &PCG,
        Method::Gmres => &GMRES,
        Method::Bicgstab => &BICGSTAB,
    }
}

/// A Krylov solver with a BoomerAMG preconditioner; dropped, the solver goes first, then the
/// preconditioner it points at.
pub(super) struct Solver<'h> {
    fns: &'static KrylovFns,
    krylov: Owned<'h>,
    // declared after `krylov`: dropped after it
    _amg: Owned<'h>,
}

/// A solver handle and the function that destroys it.
struct Owned<'h> {
    handle: Handle,
    destroy: unsafe extern "C" fn(Handle) -> HypreInt,
    _hypre: PhantomData<&'h ()>,
}

impl Drop for Owned<'_> {
    fn drop(&mut self) {
        // SAFETY: created by the matching Create, destroyed once
        unsafe {
            (self.destroy)(self.handle);
        }
    }
}

/// What a solve reported: iterations and hypre's own relative residual.
pub(super) struct Report {
    pub iterations: usize,
    pub hypre_residual: f64,
}

impl<'h> Solver<'h> {
    /// `method` to `params`, preconditioned by one BoomerAMG V-cycle (tolerance 0, one
    /// iteration: a fixed linear operator, symmetric for PCG), nothing printed. PCG stops on
    /// the two-norm `|r| / |b|` as the serial solves do; GMRES restarts every
    /// [`GMRES_RESTART`] iterations.
    pub(super) fn new(
        _hypre: &'h Hypre<'_>,
        comm: MPI_Comm,
        method: Method,
        params: SolveParams,
    ) -> Result<Self> {
        let amg = boomer_amg()?;
        let f = table(method);
        let mut handle = null_mut();
        // SAFETY: a valid communicator; `handle` is written by hypre
        check(&format!("{}Create", f.name), unsafe {
            (f.create)(comm, &mut handle)
        })?;
        let krylov = Owned {
            handle,
            destroy: f.destroy,
            _hypre: PhantomData,
        };
        let max_iter = HypreInt::try_from(params.max_iterations).unwrap_or(HypreInt::MAX);
        let h = krylov.handle;
        // SAFETY: a created solver; the preconditioner outlives it (field order of `Solver`)
        unsafe {
            check(&format!("{}SetTol", f.name), (f.tol)(h, params.tolerance))?;
            check(&format!("{}SetMaxIter", f.name), (f.max_iter)(h, max_iter))?;
            check(&format!("{}SetPrintLevel", f.name), (f.print_level)(h, 0))?;
            // logging 1 keeps the residual norms that GetFinalRelativeResidualNorm reads
            check(&format!("{}SetLogging", f.name), (f.logging)(h, 1))?;
            match method {
                Method::Pcg => check(
                    "HYPRE_ParCSRPCGSetTwoNorm",
                    ffi::HYPRE_ParCSRPCGSetTwoNorm(h, 1),
                )?,
                Method::Gmres => check(
                    "HYPRE_ParCSRGMRESSetKDim",
                    ffi::HYPRE_ParCSRGMRESSetKDim(h, GMRES_RESTART as HypreInt),
                )?,
                Method::Bicgstab => {}
            }
            check(
                &format!("{}SetPrecond", f.name),
                (f.precond)(
                    h,
                    ffi::HYPRE_BoomerAMGSolve,
                    ffi::HYPRE_BoomerAMGSetup,
                    amg.handle,
                ),
            )?;
        }
        Ok(Self {
            fns: f,
            krylov,
            _amg: amg,
        })
    }

    /// Sets up the preconditioner on `a` (`setup`; otherwise the set-up of an earlier solve
    /// with the same `a` serves) and solves `a x = b` from the guess in `x` (collective). Not
    /// converging is no error here: the caller judges the residual.
    pub(super) fn solve(
        &self,
        a: &IjMatrix<'_>,
        b: &IjVector<'_>,
        x: &IjVector<'_>,
        setup: bool,
    ) -> Result<Report> {
        let (f, h) = (self.fns, self.krylov.handle);
        let (a, b, x) = (a.par()?, b.par()?, x.par()?);
        let (mut iterations, mut hypre_residual) = (0, 0.0);
        // SAFETY: a configured solver on assembled objects of one communicator and partition
        unsafe {
            ffi::HYPRE_ClearAllErrors();
            if setup {
                check(&format!("{}Setup", f.name), (f.setup)(h, a, b, x))?;
            }
            let code = (f.solve)(h, a, b, x);
            check(&format!("{}Solve", f.name), code & !ffi::HYPRE_ERROR_CONV)?;
            ffi::HYPRE_ClearAllErrors();
            check(
                &format!("{}GetNumIterations", f.name),
                (f.iterations)(h, &mut iterations),
            )?;
            check(
                &format!("{}GetFinalRelativeResidualNorm", f.name),
                (f.residual)(h, &mut hypre_residual),
            )?;
        }
        Ok(Report {
            iterations: usize::try_from(iterations).unwrap_or(0),
            hypre_residual,
        })
    }
}

/// A BoomerAMG object set up as a preconditioner.
fn boomer_amg<'h>() -> Result<Owned<'h>> {
    let mut handle = null_mut();
    // SAFETY: `handle` is written by hypre
    check("HYPRE_BoomerAMGCreate", unsafe {
        ffi::HYPRE_BoomerAMGCreate(&mut handle)
    })?;
    let amg = Owned {
        handle,
        destroy: ffi::HYPRE_BoomerAMGDestroy,
        _hypre: PhantomData,
    };
    // SAFETY: a created BoomerAMG object
    unsafe {
        check(
            "HYPRE_BoomerAMGSetTol",
            ffi::HYPRE_BoomerAMGSetTol(handle, 0.0),
        )?;
        check(
            "HYPRE_BoomerAMGSetMaxIter",
            ffi::HYPRE_BoomerAMGSetMaxIter(handle, 1),
        )?;
        check(
            "HYPRE_BoomerAMGSetPrintLevel",
            ffi::HYPRE_BoomerAMGSetPrintLevel(handle, 0),
        )?;
    }
    Ok(amg)
}
