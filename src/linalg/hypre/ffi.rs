//! Hand-written declarations of the part of hypre 2.26 that isph calls: the IJ matrix and
//! vector interface, the ParCSR Krylov solvers (PCG, GMRES, BiCGSTAB), BoomerAMG and the error
//! flag. Types follow Debian's `libhypre-dev` (`HYPRE_Int` and `HYPRE_BigInt` are 32-bit: no
//! `--enable-bigint`); `build.rs` measures them from the headers and a test compares.
//!
//! Nothing here calls back into Rust: the preconditioner hooks are hypre's own BoomerAMG
//! functions, so no Rust panic can unwind through C.

#![allow(non_snake_case)]

use mpi::ffi::MPI_Comm;

/// `HYPRE_Int`.
pub type HypreInt = i32;
/// `HYPRE_BigInt` (global row and column numbers).
pub type HypreBigInt = i32;
/// `HYPRE_Real` and `HYPRE_Complex` (double precision, real).
pub type HypreReal = f64;

/// `HYPRE_PARCSR`: the object type of IJ matrices and vectors.
pub const HYPRE_PARCSR: HypreInt = 5555;
/// Error flag bits (`HYPRE_utilities.h`).
pub const HYPRE_ERROR_GENERIC: HypreInt = 1;
/// Memory could not be allocated.
pub const HYPRE_ERROR_MEMORY: HypreInt = 2;
/// A bad argument (`HYPRE_GetErrorArg` says which).
pub const HYPRE_ERROR_ARG: HypreInt = 4;
/// A solver did not converge.
pub const HYPRE_ERROR_CONV: HypreInt = 256;

macro_rules! opaque {
    ($($name:ident => $handle:ident),* $(,)?) => {$(
        /// An opaque hypre struct.
        #[repr(C)]
        pub struct $name {
            _private: [u8; 0],
        }
        /// A handle to it.
        pub type $handle = *mut $name;
    )*};
}

opaque!(
    IjMatrixStruct => HypreIjMatrix,
    IjVectorStruct => HypreIjVector,
    ParCsrMatrixStruct => HypreParCsrMatrix,
    ParVectorStruct => HypreParVector,
    SolverStruct => HypreSolver,
);

/// `HYPRE_PtrToParSolverFcn`: a preconditioner's setup or solve.
pub type ParSolverFn = unsafe extern "C" fn(
    HypreSolver,
    HypreParCsrMatrix,
    HypreParVector,
    HypreParVector,
) -> HypreInt;

#[link(name = "HYPRE")]
extern "C" {
    pub fn HYPRE_Init() -> HypreInt;
    pub fn HYPRE_Finalize() -> HypreInt;
    pub fn HYPRE_GetError() -> HypreInt;
    pub fn HYPRE_GetErrorArg() -> HypreInt;
    pub fn HYPRE_ClearAllErrors() -> HypreInt;

    pub fn HYPRE_IJMatrixCreate(
        comm: MPI_Comm,
        ilower: HypreBigInt,
        iupper: HypreBigInt,
        jlower: HypreBigInt,
        jupper: HypreBigInt,
        matrix: *mut HypreIjMatrix,
    ) -> HypreInt;
    pub fn HYPRE_IJMatrixSetObjectType(matrix: HypreIjMatrix, kind: HypreInt) -> HypreInt;
    pub fn HYPRE_IJMatrixSetRowSizes(matrix: HypreIjMatrix, sizes: *const HypreInt) -> HypreInt;
    pub fn HYPRE_IJMatrixInitialize(matrix: HypreIjMatrix) -> HypreInt;
    pub fn HYPRE_IJMatrixAddToValues(
        matrix: HypreIjMatrix,
        nrows: HypreInt,
        ncols: *mut HypreInt,
        rows: *const HypreBigInt,
        cols: *const HypreBigInt,
        values: *const HypreReal,
    ) -> HypreInt;
    pub fn HYPRE_IJMatrixAssemble(matrix: HypreIjMatrix) -> HypreInt;
    pub fn HYPRE_IJMatrixGetObject(
        matrix: HypreIjMatrix,
        object: *mut *mut std::ffi::c_void,
    ) -> HypreInt;
    pub fn HYPRE_IJMatrixDestroy(matrix: HypreIjMatrix) -> HypreInt;

    pub fn HYPRE_IJVectorCreate(
        comm: MPI_Comm,
        jlower: HypreBigInt,
        jupper: HypreBigInt,
        vector: *mut HypreIjVector,
    ) -> HypreInt;
    pub fn HYPRE_IJVectorSetObjectType(vector: HypreIjVector, kind: HypreInt) -> HypreInt;
    pub fn HYPRE_IJVectorInitialize(vector: HypreIjVector) -> HypreInt;
    pub fn HYPRE_IJVectorSetValues(
        vector: HypreIjVector,
        nvalues: HypreInt,
        indices: *const HypreBigInt,
        values: *const HypreReal,
    ) -> HypreInt;
    pub fn HYPRE_IJVectorGetValues(
        vector: HypreIjVector,
        nvalues: HypreInt,
        indices: *const HypreBigInt,
        values: *mut HypreReal,
    ) -> HypreInt;
    pub fn HYPRE_IJVectorAssemble(vector: HypreIjVector) -> HypreInt;
    pub fn HYPRE_IJVectorGetObject(
        vector: HypreIjVector,
        object: *mut *mut std::ffi::c_void,
    ) -> HypreInt;
    pub fn HYPRE_IJVectorDestroy(vector: HypreIjVector) -> HypreInt;

    pub fn HYPRE_ParCSRMatrixMatvec(
        alpha: HypreReal,
        a: HypreParCsrMatrix,
        x: HypreParVector,
        beta: HypreReal,
        y: HypreParVector,
    ) -> HypreInt;
    pub fn HYPRE_ParVectorInnerProd(
        x: HypreParVector,
        y: HypreParVector,
        prod: *mut HypreReal,
    ) -> HypreInt;

    pub fn HYPRE_BoomerAMGCreate(solver: *mut HypreSolver) -> HypreInt;
    pub fn HYPRE_BoomerAMGSetTol(solver: HypreSolver, tol: HypreReal) -> HypreInt;
    pub fn HYPRE_BoomerAMGSetMaxIter(solver: HypreSolver, max_iter: HypreInt) -> HypreInt;
    pub fn HYPRE_BoomerAMGSetPrintLevel(solver: HypreSolver, level: HypreInt) -> HypreInt;
    pub fn HYPRE_BoomerAMGSetup(
        solver: HypreSolver,
        a: HypreParCsrMatrix,
        b: HypreParVector,
        x: HypreParVector,
    ) -> HypreInt;
    pub fn HYPRE_BoomerAMGSolve(
        solver: HypreSolver,
        a: HypreParCsrMatrix,
        b: HypreParVector,
        x: HypreParVector,
    ) -> HypreInt;
    pub fn HYPRE_BoomerAMGDestroy(solver: HypreSolver) -> HypreInt;
}

/// Declares one ParCSR Krylov method's functions (hypre gives PCG, GMRES and BiCGSTAB the same
/// signatures).
macro_rules! krylov {
    ($($create:ident, $destroy:ident, $tol:ident, $max_iter:ident, $precond:ident,
       $print:ident, $logging:ident, $setup:ident, $solve:ident, $iterations:ident,
       $residual:ident;)*) => {
        #[link(name = "HYPRE")]
        extern "C" {$(
            pub fn $create(comm: MPI_Comm, solver: *mut HypreSolver) -> HypreInt;
            pub fn $destroy(solver: HypreSolver) -> HypreInt;
            pub fn $tol(solver: HypreSolver, tol: HypreReal) -> HypreInt;
            pub fn $max_iter(solver: HypreSolver, max_iter: HypreInt) -> HypreInt;
            pub fn $precond(
                solver: HypreSolver,
                precond: ParSolverFn,
                precond_setup: ParSolverFn,
                precond_solver: HypreSolver,
            ) -> HypreInt;
            pub fn $print(solver: HypreSolver, level: HypreInt) -> HypreInt;
            pub fn $logging(solver: HypreSolver, level: HypreInt) -> HypreInt;
            pub fn $setup(
                solver: HypreSolver,
                a: HypreParCsrMatrix,
                b: HypreParVector,
                x: HypreParVector,
            ) -> HypreInt;
            pub fn $solve(
                solver: HypreSolver,
                a: HypreParCsrMatrix,
                b: HypreParVector,
                x: HypreParVector,
            ) -> HypreInt;
            pub fn $iterations(solver: HypreSolver, iterations: *mut HypreInt) -> HypreInt;
            pub fn $residual(solver: HypreSolver, norm: *mut HypreReal) -> HypreInt;
        )*}
    };
}

krylov!(
    HYPRE_ParCSRPCGCreate, HYPRE_ParCSRPCGDestroy, HYPRE_ParCSRPCGSetTol,
    HYPRE_ParCSRPCGSetMaxIter, HYPRE_ParCSRPCGSetPrecond, HYPRE_ParCSRPCGSetPrintLevel,
    HYPRE_ParCSRPCGSetLogging, HYPRE_ParCSRPCGSetup, HYPRE_ParCSRPCGSolve,
    HYPRE_ParCSRPCGGetNumIterations, HYPRE_ParCSRPCGGetFinalRelativeResidualNorm;
    HYPRE_ParCSRGMRESCreate, HYPRE_ParCSRGMRESDestroy, HYPRE_ParCSRGMRESSetTol,
    HYPRE_ParCSRGMRESSetMaxIter, HYPRE_ParCSRGMRESSetPrecond, HYPRE_ParCSRGMRESSetPrintLevel,
    HYPRE_ParCSRGMRESSetLogging, HYPRE_ParCSRGMRESSetup, HYPRE_ParCSRGMRESSolve,
    HYPRE_ParCSRGMRESGetNumIterations, HYPRE_ParCSRGMRESGetFinalRelativeResidualNorm;
    HYPRE_ParCSRBiCGSTABCreate, HYPRE_ParCSRBiCGSTABDestroy, HYPRE_ParCSRBiCGSTABSetTol,
    HYPRE_ParCSRBiCGSTABSetMaxIter, HYPRE_ParCSRBiCGSTABSetPrecond,
    HYPRE_ParCSRBiCGSTABSetPrintLevel, HYPRE_ParCSRBiCGSTABSetLogging,
    HYPRE_ParCSRBiCGSTABSetup, HYPRE_ParCSRBiCGSTABSolve,
    HYPRE_ParCSRBiCGSTABGetNumIterations, HYPRE_ParCSRBiCGSTABGetFinalRelativeResidualNorm;
);

#[link(name = "HYPRE")]
extern "C" {
    pub fn HYPRE_ParCSRPCGSetTwoNorm(solver: HypreSolver, two_norm: HypreInt) -> HypreInt;
    pub fn HYPRE_ParCSRGMRESSetKDim(solver: HypreSolver, k_dim: HypreInt) -> HypreInt;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sizes `build.rs` read from hypre's headers are those declared here: a hypre built
    /// with `--enable-bigint` or `--enable-mixedint` (64-bit ids) fails this test instead of
    /// corrupting every call.
    #[test]
    fn the_declared_types_have_the_sizes_of_the_installed_headers() {
        let bytes = |s: &str| s.parse::<usize>().expect("a size");
        assert_eq!(bytes(env!("ISPH_HYPRE_INT_BYTES")), size_of::<HypreInt>());
        assert_eq!(
            bytes(env!("ISPH_HYPRE_BIGINT_BYTES")),
            size_of::<HypreBigInt>()
        );
        assert_eq!(bytes(env!("ISPH_HYPRE_REAL_BYTES")), size_of::<HypreReal>());
        assert!(env!("ISPH_HYPRE_RELEASE").starts_with("2."));
    }

    /// The error flag is hypre's: cleared, it reads zero.
    #[test]
    fn the_error_flag_links_and_clears() {
        // SAFETY: the error flag is a plain global in hypre; neither call needs MPI
        unsafe {
            HYPRE_ClearAllErrors();
            assert_eq!(HYPRE_GetError(), 0);
        }
    }
}
