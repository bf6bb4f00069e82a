//! RAII handles over hypre's objects: each is destroyed when dropped, and borrows the
//! [`Hypre`] token so that none outlives `HYPRE_Finalize`.

use super::ffi::{self, HypreBigInt, HypreInt, HypreReal};
use super::{check, Hypre};
use crate::error::Result;
use mpi::ffi::MPI_Comm;
use std::ffi::c_void;
use std::marker::PhantomData;
use std::ptr::null_mut;

/// An assembled or assembling IJ matrix in ParCSR form.
pub(super) struct IjMatrix<'h> {
    handle: ffi::HypreIjMatrix,
    _hypre: PhantomData<&'h ()>,
}

impl<'h> IjMatrix<'h> {
    /// Rows and columns `lo..=hi` of this rank (an empty range is `hi = lo - 1`), initialised
    /// for `row_sizes[i]` entries in row `lo + i`.
    pub(super) fn new(
        _hypre: &'h Hypre<'_>,
        comm: MPI_Comm,
        (lo, hi): (HypreBigInt, HypreBigInt),
        row_sizes: &[HypreInt],
    ) -> Result<Self> {
        let mut handle = null_mut();
        // SAFETY: a valid communicator; `handle` is written by hypre
        check("HYPRE_IJMatrixCreate", unsafe {
            ffi::HYPRE_IJMatrixCreate(comm, lo, hi, lo, hi, &mut handle)
        })?;
        let m = Self {
            handle,
            _hypre: PhantomData,
        };
        // SAFETY: a created matrix; `row_sizes` has one entry per local row (checked by the
        // caller)
        unsafe {
            check(
                "HYPRE_IJMatrixSetObjectType",
                ffi::HYPRE_IJMatrixSetObjectType(m.handle, ffi::HYPRE_PARCSR),
            )?;
            check(
                "HYPRE_IJMatrixSetRowSizes",
                ffi::HYPRE_IJMatrixSetRowSizes(m.handle, row_sizes.as_ptr()),
            )?;
            check(
                "HYPRE_IJMatrixInitialize",
                ffi::HYPRE_IJMatrixInitialize(m.handle),
            )?;
        }
        Ok(m)
    }

    /// Adds the rows `rows` (`ncols[k]` entries each, in `cols`/`values` one row after the
    /// other, no column twice in a row: hypre would keep both) to the zero matrix and
    /// assembles it.
    pub(super) fn add_and_assemble(
        &self,
        rows: &[HypreBigInt],
        ncols: &mut [HypreInt],
        cols: &[HypreBigInt],
        values: &[HypreReal],
    ) -> Result<()> {
        debug_assert_eq!(rows.len(), ncols.len());
        debug_assert_eq!(cols.len(), values.len());
        let nrows = HypreInt::try_from(rows.len()).unwrap_or(HypreInt::MAX);
        // SAFETY: the slices have the lengths hypre reads (the caller checked their sums)
        unsafe {
            check(
                "HYPRE_IJMatrixAddToValues",
                ffi::HYPRE_IJMatrixAddToValues(
                    self.handle,
                    nrows,
                    ncols.as_mut_ptr(),
                    rows.as_ptr(),
                    cols.as_ptr(),
                    values.as_ptr(),
                ),
            )?;
            check(
                "HYPRE_IJMatrixAssemble",
                ffi::HYPRE_IJMatrixAssemble(self.handle),
            )
        }
    }

    /// The assembled ParCSR matrix (owned by this handle).
    pub(super) fn par(&self) -> Result<ffi::HypreParCsrMatrix> {
        let mut object: *mut c_void = null_mut();
        // SAFETY: an assembled matrix
        check("HYPRE_IJMatrixGetObject", unsafe {
            ffi::HYPRE_IJMatrixGetObject(self.handle, &mut object)
        })?;
        Ok(object.cast())
    }
}

impl Drop for IjMatrix<'_> {
    fn drop(&mut self) {
        // SAFETY: created by HYPRE_IJMatrixCreate, destroyed once
        unsafe {
            ffi::HYPRE_IJMatrixDestroy(self.handle);
        }
    }
}

/// An assembled IJ vector in ParVector form: this rank's entries `indices`.
pub(super) struct IjVector<'h> {
    handle: ffi::HypreIjVector,
    _hypre: PhantomData<&'h ()>,
}

impl<'h> IjVector<'h> {
    /// The entries `lo..=hi` (`indices`) set to `values` and assembled.
    pub(super) fn new(
        _hypre: &'h Hypre<'_>,
        comm: MPI_Comm,
        (lo, hi): (HypreBigInt, HypreBigInt),
        indices: &[HypreBigInt],
        values: &[HypreReal],
    ) -> Result<Self> {
        debug_assert_eq!(indices.len(), values.len());
        let mut handle = null_mut();
        // SAFETY: a valid communicator; `handle` is written by hypre
        check("HYPRE_IJVectorCreate", unsafe {
            ffi::HYPRE_IJVectorCreate(comm, lo, hi, &mut handle)
        })?;
        let v = Self {
            handle,
            _hypre: PhantomData,
        };
        let n = HypreInt::try_from(indices.len()).unwrap_or(HypreInt::MAX);
        // SAFETY: a created vector; `indices` and `values` have `n` entries
        unsafe {
            check(
                "HYPRE_IJVectorSetObjectType",
                ffi::HYPRE_IJVectorSetObjectType(v.handle, ffi::HYPRE_PARCSR),
            )?;
            check(
                "HYPRE_IJVectorInitialize",
                ffi::HYPRE_IJVectorInitialize(v.handle),
            )?;
            check(
                "HYPRE_IJVectorSetValues",
                ffi::HYPRE_IJVectorSetValues(v.handle, n, indices.as_ptr(), values.as_ptr()),
            )?;
            check(
                "HYPRE_IJVectorAssemble",
                ffi::HYPRE_IJVectorAssemble(v.handle),
            )?;
        }
        Ok(v)
    }

    /// The entries `indices` (this rank's) into `values`.
    pub(super) fn get(&self, indices: &[HypreBigInt], values: &mut [HypreReal]) -> Result<()> {
        debug_assert_eq!(indices.len(), values.len());
        let n = HypreInt::try_from(indices.len()).unwrap_or(HypreInt::MAX);
        // SAFETY: `indices` and `values` have `n` entries
        check("HYPRE_IJVectorGetValues", unsafe {
            ffi::HYPRE_IJVectorGetValues(self.handle, n, indices.as_ptr(), values.as_mut_ptr())
        })
    }

    /// The assembled ParVector (owned by this handle).
    pub(super) fn par(&self) -> Result<ffi::HypreParVector> {
        let mut object: *mut c_void = null_mut();
        // SAFETY: an assembled vector
        check("HYPRE_IJVectorGetObject", unsafe {
            ffi::HYPRE_IJVectorGetObject(self.handle, &mut object)
        })?;
        Ok(object.cast())
    }
}

impl Drop for IjVector<'_> {
    fn drop(&mut self) {
        // SAFETY: created by HYPRE_IJVectorCreate, destroyed once
        unsafe {
            ffi::HYPRE_IJVectorDestroy(self.handle);
        }
    }
}

/// `y = alpha A x + beta y` (collective).
pub(super) fn matvec(
    alpha: f64,
    a: &IjMatrix<'_>,
    x: &IjVector<'_>,
    beta: f64,
    y: &IjVector<'_>,
) -> Result<()> {
    let (a, x, y) = (a.par()?, x.par()?, y.par()?);
    // SAFETY: assembled objects of one communicator and one row partition
    check("HYPRE_ParCSRMatrixMatvec", unsafe {
        ffi::HYPRE_ParCSRMatrixMatvec(alpha, a, x, beta, y)
    })
}

/// `x . y` over all ranks (collective).
pub(super) fn inner(x: &IjVector<'_>, y: &IjVector<'_>) -> Result<f64> {
    let (x, y) = (x.par()?, y.par()?);
    let mut product = 0.0;
    // SAFETY: assembled vectors of one partition
    check("HYPRE_ParVectorInnerProd", unsafe {
        ffi::HYPRE_ParVectorInnerProd(x, y, &mut product)
    })?;
    Ok(product)
}
