//! Sparse linear algebra: CSR matrices, incomplete Cholesky and ILU(0), sparse direct Cholesky
//! (nested dissection), preconditioned CG, BiCGSTAB and GMRES, and the fallbacks of a
//! failed solve; with the feature `mpi`, hypre's distributed solvers. Knows nothing of SPH.

pub mod amg;
pub mod bicgstab;
pub mod cholesky;
pub mod csr;
pub mod fallback;
pub mod gmres;
#[cfg(feature = "mpi")]
pub mod hypre;
pub mod ic0;
pub mod ilu0;
pub mod krylov;
pub mod ordering;
pub mod pcg;
pub mod solve;
