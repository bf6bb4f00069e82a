//! Sparse linear algebra: CSR matrices, incomplete Cholesky, preconditioned CG. Knows nothing of SPH.

pub mod csr;
pub mod ic0;
pub mod pcg;
