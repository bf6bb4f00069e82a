//! One particle configuration: its images, cell list and neighbour list.

use crate::boundary::conditions::{Boundary, FieldSet, ScalarBc, VelocityMap};
use crate::boundary::images::{Extended, ImageValues, Images};
use crate::boundary::tangents::{ImageMethod, TangentWalls};
use crate::geometry::cells::Candidates;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::{Mat2, Vec2};
use crate::sph::assembly::Pattern;
use crate::sph::image_filter::{ChosenImage, TangentFilter};
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::{CellList, NeighbourList, Pair};
use crate::sph::quartic::{self, QuarticCoefficients};
use crate::sph::skin::SkinList;
use crate::sph::{corrected, operators};
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};

mod owned_rows;
pub use owned_rows::OwnedRows;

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
    /// `corrected_gradient`: the corrected gradient and divergence with the standard Laplacian
    /// of §4 (an M-matrix: symmetric, PCG), the robust choice for free surfaces.
    CorrectedGradient,
    /// `sph::quartic`: least-squares operators exact for polynomials of degree 4 (fourth order
    /// in space where the fields are smooth; non-symmetric matrices, BiCGSTAB).
    Quartic,
}

/// The corrections of one configuration: `L_i` per particle, Laplacian coefficients per pair.
#[derive(Debug, Clone)]
pub struct Corrections {
    /// Gradient corrections `L_i`.
    pub l: Vec<Mat2>,
    /// `lap f_i = sum_j c_ij (f_j - f_i)`, per pair in neighbour-list order.
    pub laplacian: Vec<f64>,
}

/// The image choices of one configuration, per row: images `(parent, marker)` kept and fluid
/// neighbours rejected by the path test; `all` is every chosen image once.
#[derive(Debug, Clone, Default)]
pub struct ImageChoices {
    pub(crate) chosen: Vec<Vec<ChosenImage>>,
    pub(crate) blocked: Vec<Vec<u32>>,
    all: Vec<(u32, u32)>,
}

/// One row's choices: images `(parent, marker)` kept (with their weights, sorted), fluid
/// neighbours rejected (sorted).
pub type RowChoices = (Vec<ChosenImage>, Vec<u32>);

/// Everything the operators need about where the particles are.
#[derive(Debug, Clone)]
pub struct Neighbourhood {
    /// Fluid particle positions.
    pub pos: Vec<Vec2>,
    /// Their images across the boundaries.
    pub images: Images,
    /// Fluid particles then images, binned.
    pub cells: CellList,
    /// Neighbours of each fluid particle.
    pub list: NeighbourList,
    volume: f64,
    /// The fluid particles' own volumes when they differ (`particles.volumes`), which their
    /// pairs carry; `None`: each carries `volume`.
    own_volumes: Option<Vec<f64>>,
    kernel: CubicSpline,
    domain: Domain,
    tangents: Option<Arc<TangentWalls>>,
    /// The choices the filters of §7 made, for the rows that kept an image or rejected a
    /// neighbour (sorted by row), when this configuration chose its own images
    /// (`image_choices` reads them).
    recorded: Option<Vec<(u32, RowChoices)>>,
    pattern: OnceLock<Pattern>,
    corrections: OnceLock<Corrections>,
    quartic: OnceLock<QuarticCoefficients>,
}

/// What a configuration may take from earlier ones: the image choices of the step's first
/// configuration, and neighbour candidates within a skin.
#[derive(Debug, Default)]
pub struct Reuse<'a> {
    /// Image choices of `x^n` for the outer iterations (marker tangents): the filters of §7
    /// switch images on and off as particles move, which would keep the outer iterations of §6
    /// from converging; chosen once per step the fields vary smoothly.
    pub choices: Option<&'a ImageChoices>,
    /// Verlet candidates.
    pub skin: Option<&'a mut SkinList>,
    /// The particles' own volumes (ALE's transported volumes, docs/eulerian.md (A.7)), each
    /// image carrying its parent's; `None`: every particle carries the uniform volume.
    pub volumes: Option<&'a [f64]>,
}

impl Neighbourhood {
    /// Builds images and neighbour lists for `pos`, images made by `method` (§7).
    pub fn new(
        pos: Vec<Vec2>,
        domain: &Domain,
        boundaries: &[Boundary],
        method: &ImageMethod,
        kernel: &CubicSpline,
        volume: f64,
    ) -> Self {
        Self::build(
            pos,
            domain,
            boundaries,
            method,
            kernel,
            volume,
            Reuse::default(),
        )
    }

    /// As [`Neighbourhood::new`], with the image choices of `x^n` (`reuse.choices`) and the
    /// neighbour list taken from the candidates of `reuse.skin` while they hold (`sph::skin`):
    /// the same list as a fresh search.
    pub fn build(
        pos: Vec<Vec2>,
        domain: &Domain,
        boundaries: &[Boundary],
        method: &ImageMethod,
        kernel: &CubicSpline,
        volume: f64,
        reuse: Reuse,
    ) -> Self {
        Self::build_rows(pos, None, domain, boundaries, method, kernel, volume, reuse)
    }

    /// As [`Neighbourhood::build`] over a rank's points, its owned particles then its ghosts
    /// (`parallel`): rows for the owned particles only, each summed in the global order
    /// (`rows`), so that they are the serial rows of the same particles bit for bit (with
    /// marker tangents, to rounding: [`OwnedRows::order`]).
    #[allow(
        clippy::too_many_arguments,
        reason = "build's configuration and reuse, and the rows"
    )]
    pub fn build_owned(
        pos: Vec<Vec2>,
        rows: OwnedRows,
        domain: &Domain,
        boundaries: &[Boundary],
        method: &ImageMethod,
        kernel: &CubicSpline,
        volume: f64,
        reuse: Reuse,
    ) -> Self {
        Self::build_rows(
            pos,
            Some(rows),
            domain,
            boundaries,
            method,
            kernel,
            volume,
            reuse,
        )
    }

    /// [`Neighbourhood::build`] with rows for all points (`owned = None`) or as
    /// [`Neighbourhood::build_owned`].
    #[allow(
        clippy::too_many_arguments,
        reason = "build's configuration and reuse, and the rows"
    )]
    fn build_rows(
        pos: Vec<Vec2>,
        owned: Option<OwnedRows>,
        domain: &Domain,
        boundaries: &[Boundary],
        method: &ImageMethod,
        kernel: &CubicSpline,
        volume: f64,
        reuse: Reuse,
    ) -> Self {
        let Reuse {
            choices,
            skin,
            volumes,
        } = reuse;
        let n_rows = owned.as_ref().map_or(pos.len(), |o| o.n);
        let support = kernel.support();
        let (images, tangents) = match (method, choices) {
            (ImageMethod::Mirror, _) => (Images::build(&pos, boundaries, support), None),
            (ImageMethod::Tangents(t), None) => {
                let at = (domain, &t.region);
                let images = Images::build_tangents(&pos, boundaries, &t.line_of, support, at);
                (images, Some(t.clone()))
            }
            (ImageMethod::Tangents(t), Some(c)) => {
                let images = Images::build_selected(&pos, boundaries, &c.all, domain);
                (images, Some(t.clone()))
            }
        };
        let mut points = pos.clone();
        points.extend_from_slice(&images.pos);
        let cells = CellList::new(points, domain, support);
        // the tangent filters of §7 step 4 edit each row as it is built
        let filter = tangents.as_ref().map(|walls| TangentFilter {
            walls,
            images: &images,
            n: pos.len(),
            kernel,
            domain,
            volume,
            volumes,
        });
        // each row's choices (images kept, fluid neighbours rejected), kept for `image_choices`
        let recording = filter.is_some() && choices.is_none();
        let rows: Vec<OnceLock<RowChoices>> = match recording {
            true => (0..n_rows).map(|_| OnceLock::new()).collect(),
            false => Vec::new(),
        };
        let filter_edit = |i: usize, row: &mut Vec<Pair>| match (&filter, choices) {
            (None, _) => {}
            (Some(f), None) => {
                let made = f.apply(pos[i], Some(i), row);
                if !made.0.is_empty() || !made.1.is_empty() {
                    rows[i].set(made).expect("one edit per row");
                }
            }
            (Some(f), Some(c)) => f.apply_chosen(&c.chosen[i], &c.blocked[i], row),
        };
        // a rank's rows: filtered as the serial rows (sorted by local index), then in the
        // serial order
        let edit = |i: usize, row: &mut Vec<Pair>| {
            filter_edit(i, row);
            if let Some(o) = &owned {
                o.order_row(row, &images.parent, tangents.is_none());
            }
        };
        // the volume point `j` carries (an image its parent's)
        let n = pos.len();
        let volume_of = |j: usize| volumes.map_or(volume, |v| v[images.particle_of(j, n)]);
        let list = match skin {
            Some(skin) => {
                let keys = images.keys();
                skin.list(&cells, n_rows, kernel, volume_of, keys, &edit)
            }
            None => NeighbourList::build_edited(&cells, n_rows, kernel, volume_of, &edit),
        };
        let recorded = recording.then(|| {
            let rows = rows.into_iter().enumerate();
            rows.filter_map(|(i, r)| Some((i as u32, r.into_inner()?)))
                .collect()
        });
        Self {
            pos,
            images,
            cells,
            list,
            volume,
            own_volumes: volumes.map(<[f64]>::to_vec),
            kernel: *kernel,
            domain: *domain,
            tangents,
            recorded,
            pattern: OnceLock::new(),
            corrections: OnceLock::new(),
            quartic: OnceLock::new(),
        }
    }

    /// The images each row keeps and the fluid neighbours it rejects (marker tangents only).
    pub fn image_choices(&self) -> Option<ImageChoices> {
        self.tangents.as_ref()?;
        let rows: Vec<RowChoices> = match &self.recorded {
            Some(recorded) => {
                let mut rows = vec![RowChoices::default(); self.n_rows()];
                for (i, r) in recorded {
                    rows[*i as usize] = r.clone();
                }
                rows
            }
            None => (0..self.n_rows())
                .into_par_iter()
                .map(|i| self.row_choices_searched(i))
                .collect(),
        };
        let mut all: Vec<(u32, u32)> = rows.iter().flat_map(|r| r.0.iter().map(|c| c.0)).collect();
        all.sort_unstable();
        all.dedup();
        let (chosen, blocked) = rows.into_iter().unzip();
        Some(ImageChoices {
            chosen,
            blocked,
            all,
        })
    }

    /// The choices of row `i` read from the row and searched again (a configuration that did
    /// not record them): its images with their weights, and [`Self::rejected_by_search`].
    pub(crate) fn row_choices_searched(&self, i: usize) -> RowChoices {
        let walls = self.tangents.as_ref().expect("marker tangents");
        let (n, support) = (self.n(), self.kernel.support());
        // the weights the filter gave the images (their makers within the support)
        let close = TangentWalls::within(&walls.markers_near(self.pos[i], support), support);
        let row = self.list.row(i).iter().filter(|p| p.j as usize >= n);
        let mut chosen: Vec<ChosenImage> = row
            .map(|p| {
                let m = p.j as usize - n;
                let key = (self.images.parent[m] as u32, self.images.line(m) as u32);
                (key, walls.image_weight(&self.images, m, &close))
            })
            .collect();
        chosen.sort_unstable_by_key(|c| c.0);
        chosen.dedup_by_key(|c| c.0);
        (chosen, self.rejected_by_search(i))
    }

    /// The fluid particles within the support of particle `i` that its row does not hold
    /// (rejected by the filters of §7), sorted: searched again, for a configuration that did
    /// not record them.
    pub(crate) fn rejected_by_search(&self, i: usize) -> Vec<u32> {
        let (n, row) = (self.n(), self.list.row(i));
        let mut blocked = Vec::new();
        self.cells
            .for_each_below_within(self.pos[i], self.kernel.support(), n, |j, _| {
                if j != i && !row.iter().any(|p| p.j as usize == j) {
                    blocked.push(j as u32);
                }
            });
        blocked.sort_unstable();
        blocked.dedup();
        blocked
    }

    /// The sparsity pattern if it has been built.
    pub fn built_pattern(&self) -> Option<&Pattern> {
        self.pattern.get()
    }

    /// The sparsity pattern shared by this configuration's systems (built on first use).
    pub fn pattern(&self) -> &Pattern {
        self.pattern
            .get_or_init(|| Pattern::with_points(&self.list, self.n(), &self.images))
    }

    /// The consistent-operator corrections (computed on first use).
    pub fn corrections(&self) -> &Corrections {
        self.corrections.get_or_init(|| Corrections {
            l: corrected::gradient_corrections(&self.list),
            laplacian: corrected::laplacian_coefficients(&self.list, self.kernel.h()),
        })
    }

    /// The fourth-order operators' coefficients (computed on first use).
    pub fn quartic(&self) -> &QuarticCoefficients {
        self.quartic.get_or_init(|| {
            let c = self.corrections();
            quartic::coefficients(&self.list, self.kernel.h(), &c.l, &c.laplacian)
        })
    }

    /// `grad f` with the chosen operators.
    pub fn gradient(&self, ops: Operators, f: Extended) -> Vec<Vec2> {
        match ops {
            Operators::Quartic => quartic::gradient(&self.list, self.quartic(), f),
            Operators::Standard => operators::gradient(&self.list, f),
            Operators::Corrected | Operators::CorrectedGradient => {
                corrected::gradient(&self.list, &self.corrections().l, f)
            }
        }
    }

    /// `div u` with the chosen operators.
    pub fn divergence(&self, ops: Operators, ux: Extended, uy: Extended) -> Vec<f64> {
        match ops {
            Operators::Quartic => quartic::divergence(&self.list, self.quartic(), ux, uy),
            Operators::Standard => operators::divergence(&self.list, ux, uy),
            Operators::Corrected | Operators::CorrectedGradient => {
                corrected::divergence(&self.list, &self.corrections().l, ux, uy)
            }
        }
    }

    /// `lap f` with the chosen operators.
    pub fn laplacian(&self, ops: Operators, f: Extended) -> Vec<f64> {
        match ops {
            Operators::Standard | Operators::CorrectedGradient => {
                operators::laplacian(&self.list, f)
            }
            Operators::Corrected => {
                corrected::laplacian(&self.list, &self.corrections().laplacian, f)
            }
            Operators::Quartic => quartic::apply_coefficients(&self.list, &self.quartic().lap, &f),
        }
    }

    /// The Laplacian coefficients for assembly: `None` for the standard `2 V F`.
    pub fn laplacian_coefficients(&self, ops: Operators) -> Option<&[f64]> {
        match ops {
            Operators::Corrected => Some(self.corrections().laplacian.as_slice()),
            Operators::Quartic => Some(self.quartic().lap.as_slice()),
            Operators::Standard | Operators::CorrectedGradient => None,
        }
    }

    /// The kernel of this configuration.
    pub fn kernel(&self) -> &CubicSpline {
        &self.kernel
    }

    /// The volume of a fluid particle (of the lattice, when they carry their own).
    pub fn volume_of_fluid(&self) -> f64 {
        self.volume
    }

    /// The fluid particles' own volumes, if they carry them (`particles.volumes`).
    pub fn own_volumes(&self) -> Option<&[f64]> {
        self.own_volumes.as_deref()
    }

    /// Gives each fluid particle the volume of its place in this configuration,
    /// `V_i = c / sum_j W_ij` (the self term and images included), `c` such that the volumes
    /// add up to `n` times the lattice's: every pair then carries its neighbour's (an image
    /// its parent's, shared as before). Before any operator is used (the corrections are
    /// built on first use from the pairs' volumes).
    pub fn use_number_density_volumes(&mut self) {
        assert!(
            self.corrections.get().is_none() && self.pattern.get().is_none(),
            "volumes set before the operators are built"
        );
        let (kernel, v0) = (self.kernel, self.volume);
        let sums: Vec<f64> = (0..self.list.len())
            .into_par_iter()
            .map(|i| {
                let row = self.list.row(i).iter();
                kernel.w(0.0) + row.map(|p| p.v / v0 * kernel.w(p.xij.norm())).sum::<f64>()
            })
            .collect();
        let raw: Vec<f64> = sums.iter().map(|s| 1.0 / s).collect();
        let scale = v0 * raw.len() as f64 / raw.iter().sum::<f64>();
        let volumes: Vec<f64> = raw.iter().map(|r| r * scale).collect();
        let n = self.n();
        let ratio = |j: usize| volumes[self.images.particle_of(j, n)] / v0;
        self.list.scale_volumes(&ratio);
        self.own_volumes = Some(volumes);
    }

    /// Number of fluid particles (on a rank: owned and ghosts; images are numbered from it).
    pub fn n(&self) -> usize {
        self.pos.len()
    }

    /// Number of rows: the fluid particles, or on a rank the owned ones
    /// ([`Neighbourhood::build_owned`]).
    pub fn n_rows(&self) -> usize {
        self.list.len()
    }

    /// The SPH interpolant `sum_j V_j f_j W(z - x_j)` of `fields` at a trial position `z` of
    /// particle `i` (§6). With marker tangents the images are those kept for `i`'s own row, with
    /// its weights, and `W` is taken at `z`: the filters of §7 switch images on and off as a
    /// point moves, which would make the interpolant (and Broyden's residual) discontinuous;
    /// fixed this way it is smooth in `z`. Fluid neighbours are searched at `z`.
    /// `cache` keeps the cell scan's candidates for the next trial point of the same particle
    /// (the same sums, bit for bit; [`CellList::for_each_below_within_cached`]).
    pub fn interpolate(
        &self,
        i: usize,
        z: Vec2,
        fields: &[Extended],
        out: &mut [f64],
        cache: &mut Candidates,
    ) {
        if self.tangents.is_none() {
            let (cells, kernel) = (&self.cells, &self.kernel);
            operators::interpolate(cells, kernel, self.volume, z, fields, out, cache);
            return;
        }
        match fields {
            // the velocity of §6: both components in one pass
            [a, b] => out.copy_from_slice(&self.tangent_interpolant(i, z, [a, b], cache)),
            _ => {
                for (o, f) in out.iter_mut().zip(fields) {
                    *o = self.tangent_interpolant(i, z, [f], cache)[0];
                }
            }
        }
    }

    /// [`Neighbourhood::interpolate`] with marker tangents, of `K` fields (each sum the same,
    /// term for term, whatever `K`).
    fn tangent_interpolant<const K: usize>(
        &self,
        i: usize,
        z: Vec2,
        fields: [&Extended; K],
        cache: &mut Candidates,
    ) -> [f64; K] {
        let (n, support) = (self.n(), self.kernel.support());
        let mut out = [0.0; K];
        let reach = (support, operators::CACHE_MARGIN * support);
        self.cells
            .for_each_below_within_cached(z, reach, n, cache, |j, d| {
                let w = self.volume * self.kernel.w(d.norm());
                for (o, f) in out.iter_mut().zip(fields) {
                    *o += w * f.real[j];
                }
            });
        // the row's images: its suffix (rows are sorted by neighbour)
        for p in self.list.row(i).from_point(n) {
            let d = self.domain.min_image(z, self.cells.points()[p.j as usize]);
            let r = d.norm();
            if r < support {
                let w = p.v * self.kernel.w(r);
                for (o, f) in out.iter_mut().zip(fields) {
                    *o += w * f.at(p.j as usize);
                }
            }
        }
        out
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

    /// Image velocity maps for the field set `set` (the vector form of `velocity_values`).
    pub fn velocity_maps(
        &self,
        boundaries: &[Boundary],
        set: FieldSet,
        dt_grad_phi: impl Fn(usize, usize) -> Vec2,
    ) -> Vec<VelocityMap> {
        self.images
            .vector_values(|b, p, foot| boundaries[b].velocity_map(set, dt_grad_phi(b, p), foot))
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

#[cfg(test)]
mod tests;
