//! The distributed systems of a rank's step (feature `mpi`): the viscous matrices of (5.1)
//! and the pinned pressure matrix of (5.2), assembled once per configuration (fixed
//! particles: once for the run; ALE particles: every step) and kept with what does not change
//! with it (symmetry, the pressure's left null vector, the solvers' BoomerAMG set-ups).

use crate::boundary::images::ImageValues;
use crate::error::{Error, Result};
use crate::linalg::hypre::{DistributedMatrix, Hypre, RowBlock};
use crate::linalg::solve::{Method, SolveParams};
use crate::parallel::comm;
use crate::parallel::compatibility::{make_compatible, relative_asymmetry, transpose};
use crate::parallel::compatibility::{subtract_mean, Compatible, NullSolve};
use crate::parallel::numbering::Numbering;
use crate::sph::neighbourhood::Neighbourhood;
use crate::time::compatibility::pin_of_entries;
use crate::time::linear_solves::SYMMETRIC;
use mpi::topology::SimpleCommunicator;

/// One assembled distributed system and the Krylov method its symmetry calls for.
pub struct KeptSystem<'h> {
    /// The matrix in hypre.
    pub matrix: DistributedMatrix<'h>,
    /// PCG when the matrix is symmetric to `time::linear_solves::SYMMETRIC`, GMRES otherwise
    /// (BoomerAMG preconditions both).
    pub method: Method,
    /// The scale `gamma` it was assembled with (`dt / Re` for the viscous systems).
    pub gamma: f64,
}

/// The pressure system: the pinned matrix and how a right side is made compatible.
pub struct PressureSystem<'h> {
    /// The pinned matrix (or the plain one when a boundary fixes `phi`).
    pub system: KeptSystem<'h>,
    /// The left null vector `l` of a singular matrix whose columns do not sum to zero (this
    /// rank's entries); `None`: the mean is removed (or nothing, when not singular).
    left_null: Option<Vec<f64>>,
    /// Whether the matrix was pinned (no boundary fixes `phi`).
    singular: bool,
}

/// The collective context of the distributed solves.
#[derive(Clone, Copy)]
pub struct Ranks<'h> {
    /// hypre, started inside MPI.
    pub hypre: &'h Hypre<'h>,
    /// The world communicator.
    pub comm: &'h SimpleCommunicator,
}

impl<'h> Ranks<'h> {
    /// `rows` assembled in hypre with the method its symmetry calls for. Collective.
    pub fn keep(
        &self,
        numbering: &Numbering,
        rows: &RowBlock,
        gamma: f64,
    ) -> Result<KeptSystem<'h>> {
        let at = transpose(self.comm, numbering, rows)?;
        let symmetric = relative_asymmetry(self.comm, rows, &at) <= SYMMETRIC;
        Ok(KeptSystem {
            matrix: DistributedMatrix::assemble(self.hypre, self.comm, rows)?,
            method: if symmetric {
                Method::Pcg
            } else {
                Method::Gmres
            },
            gamma,
        })
    }

    /// The pressure matrix of (5.2) (`-[lap]` with `phi`'s images `values`), pinned in global
    /// row 0 by `time::compatibility`'s rule (the row's off-diagonal sum) when no boundary
    /// fixes `phi` (`singular`), with its compatibility: the mean, or the left null vector from one
    /// transposed solve, computed once. Collective.
    pub fn pressure(
        &self,
        numbering: &Numbering,
        conf: &Neighbourhood,
        values: &ImageValues,
        (coefficients, singular): (Option<&[f64]>, bool),
        params: SolveParams,
    ) -> Result<PressureSystem<'h>> {
        let (mut rows, _) = numbering.assemble(conf, values, 0.0, 2.0, coefficients);
        let mut left_null = None;
        if singular {
            let pin = pin_value_of_row_zero(self.comm, &rows)?;
            rows.add_to_diagonal(0, pin);
            // a right side of zeros: only the left null vector is wanted here
            let mut probe = vec![0.0; rows.hi() - rows.lo];
            let solve = NullSolve {
                threshold: SYMMETRIC,
                method: Method::Gmres,
                params,
            };
            let how = make_compatible(
                self.hypre,
                self.comm,
                numbering,
                &rows,
                (0, pin),
                &mut probe,
                solve,
            )?;
            if let Compatible::LeftNull { l, .. } = how {
                left_null = Some(l);
            }
        }
        Ok(PressureSystem {
            system: self.keep(numbering, &rows, 2.0)?,
            left_null,
            singular,
        })
    }

    /// Solves `system x = b` from the guess in `x`; a solve that does not converge is the
    /// step's error, naming `name`. Returns the iterations. Collective.
    pub fn solve(
        &self,
        system: &KeptSystem<'h>,
        b: &[f64],
        x: &mut [f64],
        (params, step, name): (SolveParams, usize, &str),
    ) -> Result<usize> {
        match system.matrix.solve_kept(system.method, b, x, params)? {
            Ok(info) => Ok(info.iterations),
            Err(e) => Err(Error::SolverDiverged {
                step,
                system: name.into(),
                iterations: e.info.iterations,
                residual: e.info.residual,
                tolerance: params.tolerance,
                reason: format!("{} stopped: {}", e.method, e.reason),
            }),
        }
    }
}

impl PressureSystem<'_> {
    /// Makes this rank's entries of `rhs` compatible with the singular matrix: the component
    /// along the left null vector removed (its mean when the columns sum to zero). Collective.
    pub fn make_compatible(&self, comm: &SimpleCommunicator, n: usize, rhs: &mut [f64]) {
        if !self.singular {
            return;
        }
        let Some(l) = &self.left_null else {
            return subtract_mean(comm, n, rhs);
        };
        let dot = |x: &[f64], y: &[f64]| comm::sum(comm, x.iter().zip(y).map(|(a, b)| a * b).sum());
        let removed = dot(l, rhs) / dot(l, l);
        rhs.iter_mut().zip(l).for_each(|(b, li)| *b -= removed * li);
    }

    /// Whether the matrix was pinned.
    pub fn singular(&self) -> bool {
        self.singular
    }
}

/// `time::compatibility::pin_value` of global row 0, from its owner to every rank.
/// Collective.
fn pin_value_of_row_zero(comm: &SimpleCommunicator, rows: &RowBlock) -> Result<f64> {
    let mine = (rows.lo == 0 && rows.hi() > 0).then(|| {
        let (cols, vals) = rows.row(0);
        pin_of_entries(cols.iter().copied().zip(vals.iter().copied()), 0)
    });
    // the owner's value, 0 elsewhere: the maximum is the owner's
    Ok(comm::max(comm, mine.unwrap_or(0.0)))
}
