//! One particle configuration: its images, cell list and neighbour list.

use crate::boundary::conditions::{Boundary, FieldSet, ScalarBc};
use crate::boundary::images::{Extended, ImageValues, Images};
use crate::boundary::tangents::{ImageMethod, TangentWalls};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::assembly::Pattern;
use crate::sph::image_filter::TangentFilter;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{CellList, NeighbourList, Pair};
use crate::sph::{corrected, operators};
use std::sync::{Arc, OnceLock};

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
    kernel: CubicSpline,
    domain: Domain,
    tangents: Option<Arc<TangentWalls>>,
    pattern: OnceLock<Pattern>,
    corrections: OnceLock<Corrections>,
}

impl Neighbourhood {
    /// Builds images and neighbour lists for `pos`, images made by `method` (§7).
    pub fn new(
        pos: Vec<[f64; 2]>,
        domain: &Domain,
        boundaries: &[Boundary],
        method: &ImageMethod,
        kernel: &CubicSpline,
        volume: f64,
    ) -> Self {
        let support = kernel.support();
        let (images, tangents) = match method {
            ImageMethod::Mirror => (Images::build(&pos, boundaries, support), None),
            ImageMethod::Tangents(t) => {
                let images = Images::build_tangents(&pos, boundaries, support, domain, &t.region);
                (images, Some(t.clone()))
            }
        };
        let mut points = pos.clone();
        points.extend_from_slice(&images.pos);
        let cells = CellList::new(points, domain, support);
        let mut list = NeighbourList::build(&cells, pos.len(), kernel, |_| volume);
        if let Some(walls) = &tangents {
            let filter = TangentFilter {
                walls,
                images: &images,
                n: pos.len(),
                kernel,
                domain,
                volume,
            };
            list = list.rewrite(|i, row| filter.apply(pos[i], Some(i), row));
        }
        Self {
            pos,
            images,
            cells,
            list,
            volume,
            h: kernel.h(),
            kernel: *kernel,
            domain: *domain,
            tangents,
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

    /// The SPH interpolant `sum_j V_j f_j W(z - x_j)` of `fields` at any point `z` (inside the
    /// box), images filtered and weighted for `z` as for a particle.
    pub fn interpolate(&self, z: [f64; 2], fields: &[Extended], out: &mut [f64]) {
        let Some(walls) = &self.tangents else {
            let volume = |_| self.volume;
            operators::interpolate(&self.cells, &self.kernel, volume, z, fields, out);
            return;
        };
        let mut pairs = Vec::with_capacity(64);
        self.cells
            .for_each_within(z, self.kernel.support(), |j, d| {
                let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                pairs.push(Pair {
                    j: j as u32,
                    xij: d,
                    f: r,
                    v: self.volume,
                });
            });
        let filter = TangentFilter {
            walls,
            images: &self.images,
            n: self.n(),
            kernel: &self.kernel,
            domain: &self.domain,
            volume: self.volume,
        };
        filter.apply(z, None, &mut pairs);
        out.iter_mut().for_each(|o| *o = 0.0);
        for p in &pairs {
            let w = p.v * self.kernel.w(p.f);
            for (o, f) in out.iter_mut().zip(fields) {
                *o += w * f.at(p.j as usize);
            }
        }
    }

    /// Image values of velocity component `comp` for the field set `set`; `dt_grad_phi(b,
    /// parent)` is `dt grad phi~` for the tangential correction of `u*` at a rigid wall.
    pub fn velocity_values(
        &self,
        boundaries: &[Boundary],
        set: FieldSet,
        comp: usize,
        dt_grad_phi: impl Fn(usize, usize) -> Vec2,
    ) -> ImageValues {
        self.images
            .values(|b, p, foot| boundaries[b].velocity_bc(set, dt_grad_phi(b, p), foot)[comp])
    }

    /// Image values of `phi` (and of the pressure).
    pub fn phi_values(&self, boundaries: &[Boundary]) -> ImageValues {
        self.images.values(|b, _, _| boundaries[b].phi_bc())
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
