//! Sparse linear algebra: CSR matrices, incomplete Cholesky and ILU(0), preconditioned CG and
//! BiCGSTAB. Knows nothing of SPH.

pub mod amg;
pub mod bicgstab;
pub mod csr;
pub mod ic0;
pub mod ilu0;
pub mod krylov;
pub mod pcg;
