//! One particle configuration: its images, cell list and neighbour list.

use crate::boundary::conditions::{Boundary, FieldSet, ScalarBc};
use crate::boundary::images::{Extended, ImageValues, Images};
use crate::geometry::domain::Domain;
use crate::sph::assembly::Pattern;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{CellList, NeighbourList};
use crate::sph::{corrected, operators};
use std::sync::OnceLock;

/// Which discrete operators the step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Operators {
    /// METHOD.md §4 (symmetric matrices, PCG).
    #[default]
    Standard,
    /// `sph::corrected`: exact for linear (gradient, divergence) and quadratic (Laplacian)
    /// fields on any arrangement (non-symmetric matrices, BiCGSTAB).
    Corrected,
}

/// The corrections of one configuration: `L_i` per particle, Laplacian coefficients per pair.
#[derive(Debug, Clone)]
pub struct Corrections {
    /// Gradient corrections `L_i`.
    pub l: Vec<[[f64; 2]; 2]>,
    /// `lap f_i = sum_j c_ij (f_j - f_i)`, per pair in neighbour-list order.
    pub laplacian: Vec<f64>,
}

/// Everything the operators need about where the particles are.
#[derive(Debug, Clone)]
pub struct Neighbourhood {
    /// Fluid particle positions.
    pub pos: Vec<[f64; 2]>,
    /// Their images across the boundaries.
    pub images: Images,
    /// Fluid particles then images, binned.
    pub cells: CellList,
    /// Neighbours of each fluid particle.
    pub list: NeighbourList,
    volume: f64,
    h: f64,
    pattern: OnceLock<Pattern>,
    corrections: OnceLock<Corrections>,
}

impl Neighbourhood {
    /// Builds images and neighbour lists for `pos`.
    pub fn new(
        pos: Vec<[f64; 2]>,
        domain: &Domain,
        boundaries: &[Boundary],
        kernel: &CubicSpline,
        volume: f64,
    ) -> Self {
        let images = Images::build(&pos, boundaries, kernel.support());
        let mut points = pos.clone();
        points.extend_from_slice(&images.pos);
        let cells = CellList::new(points, domain, kernel.support());
        let list = NeighbourList::build(&cells, pos.len(), kernel, |_| volume);
        Self {
            pos,
            images,
            cells,
            list,
            volume,
            h: kernel.h(),
            pattern: OnceLock::new(),
            corrections: OnceLock::new(),
        }
    }

    /// The sparsity pattern shared by this configuration's systems (built on first use).
    pub fn pattern(&self) -> &Pattern {
        self.pattern
            .get_or_init(|| Pattern::new(&self.list, &self.images))
    }

    /// The consistent-operator corrections (computed on first use).
    pub fn corrections(&self) -> &Corrections {
        self.corrections.get_or_init(|| Corrections {
            l: corrected::gradient_corrections(&self.list),
            laplacian: corrected::laplacian_coefficients(&self.list, self.h),
        })
    }

    /// `grad f` with the chosen operators.
    pub fn gradient(&self, ops: Operators, f: Extended) -> Vec<[f64; 2]> {
        match ops {
            Operators::Standard => operators::gradient(&self.list, f),
            Operators::Corrected => corrected::gradient(&self.list, &self.corrections().l, f),
        }
    }

    /// `div u` with the chosen operators.
    pub fn divergence(&self, ops: Operators, ux: Extended, uy: Extended) -> Vec<f64> {
        match ops {
            Operators::Standard => operators::divergence(&self.list, ux, uy),
            Operators::Corrected => {
                corrected::divergence(&self.list, &self.corrections().l, ux, uy)
            }
        }
    }

    /// `lap f` with the chosen operators.
    pub fn laplacian(&self, ops: Operators, f: Extended) -> Vec<f64> {
        match ops {
            Operators::Standard => operators::laplacian(&self.list, f),
            Operators::Corrected => {
                corrected::laplacian(&self.list, &self.corrections().laplacian, f)
            }
        }
    }

    /// The Laplacian coefficients for assembly: `None` for the standard `2 V F`.
    pub fn laplacian_coefficients(&self, ops: Operators) -> Option<&[f64]> {
        (ops == Operators::Corrected).then(|| self.corrections().laplacian.as_slice())
    }

    /// Number of fluid particles.
    pub fn n(&self) -> usize {
        self.pos.len()
    }

    /// Volume carried by searched point `j`.
    pub fn volume(&self, _j: usize) -> f64 {
        self.volume
    }

    /// Image values of velocity component `comp` for the field set `set`; `extra(b, parent)` is
    /// the tangential correction of `u*` at a rigid wall.
    pub fn velocity_values(
        &self,
        boundaries: &[Boundary],
        set: FieldSet,
        comp: usize,
        extra: impl Fn(usize, usize) -> f64,
    ) -> ImageValues {
        self.images
            .values(|b, p| boundaries[b].velocity_bc(set, extra(b, p))[comp])
    }

    /// Image values of `phi` (and of the pressure).
    pub fn phi_values(&self, boundaries: &[Boundary]) -> ImageValues {
        self.images.values(|b, _| boundaries[b].phi_bc())
    }

    /// A field seen through this configuration's images.
    pub fn extend<'a>(&'a self, real: &'a [f64], values: &'a ImageValues) -> Extended<'a> {
        Extended {
            real,
            images: &self.images,
            values,
        }
    }

    /// True when no boundary fixes `phi` (pure Neumann / periodic: the Poisson matrix is singular).
    pub fn phi_is_singular(boundaries: &[Boundary]) -> bool {
        boundaries
            .iter()
            .all(|b| matches!(b.phi_bc(), ScalarBc::Neumann(_)))
    }
}
