//! One particle configuration: its images, cell list and neighbour list.

use crate::boundary::conditions::{Boundary, FieldSet, ScalarBc};
use crate::boundary::images::{Extended, ImageValues, Images};
use crate::geometry::domain::Domain;
use crate::sph::assembly::Pattern;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{CellList, NeighbourList};
use std::sync::OnceLock;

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
    pattern: OnceLock<Pattern>,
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
            pattern: OnceLock::new(),
        }
    }

    /// The sparsity pattern shared by this configuration's systems (built on first use).
    pub fn pattern(&self) -> &Pattern {
        self.pattern
            .get_or_init(|| Pattern::new(&self.list, &self.images))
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
