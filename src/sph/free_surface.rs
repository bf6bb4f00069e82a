//! The free surface of METHOD.md §8. Detection: the divergence of position `div r_i = -sum_j V_j F_ij |x_ij|^2` (2 inside a full
//! support, about 1 on a flat surface) flags candidates below a threshold, and Marrone et al.'s
//! scan of the umbrella-shaped region above each candidate (J. Comput. Phys. 229, 2010) keeps
//! only those with no neighbour there. Images count as neighbours, so walls are not surfaces.
//! Near the surface (a surface particle and every particle with one in its support) the
//! standard Laplacian of (5.1) uses the normalised kernel `W_ij / sum_j V_j W_ij` (Shepard): its
//! coefficients are divided by the row's kernel sum. The corrected operators are consistent at
//! a cut support already (their least-squares Laplacian is exact for quadratics there) and are
//! left as they are.

use crate::geometry::vec2::Vec2;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbourhood::{Neighbourhood, Operators};
use crate::sph::neighbours::{NeighbourList, Pair};

/// Thresholds of the detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Particles with `div r` below this are candidates (2D: 1.5, Lee et al. 2008).
    pub divergence: f64,
    /// Where `p = 0` is imposed: this many `dx` beyond the surface particle along its normal
    /// (0.5: the edge of the fluid the particle stands for; 0: at the particle, §8 as written).
    pub offset: f64,
    /// Near the surface `p >= 0`: particles whose pressure comes out negative get `p = 0` and
    /// the pressure is solved again (`free_surface.positive_pressure`).
    pub positive_pressure: bool,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        Self {
            divergence: 1.5,
            offset: 0.5,
            positive_pressure: false,
        }
    }
}

/// The surface of one step: found on the configuration `x^n` and kept for its outer iterations.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surface {
    /// Surface particles (`p = 0`, Dirichlet `phi`; the `free_surface` flag of the output).
    pub on: Vec<bool>,
    /// Surface particles and those with one in their support (normalised kernel).
    pub near: Vec<bool>,
    /// Outward unit normal of each surface particle (zero elsewhere).
    pub normal: Vec<Vec2>,
}

impl Surface {
    /// Detection on `list` (rows of the fluid particles, images included).
    pub fn find(list: &NeighbourList, kernel: &CubicSpline, params: SurfaceParams) -> Self {
        let normal: Vec<Option<Vec2>> = surface_normals(list, kernel, params);
        let on: Vec<bool> = normal.iter().map(Option::is_some).collect();
        let n = on.len();
        let near = (0..n)
            .map(|i| {
                on[i]
                    || list
                        .row(i)
                        .iter()
                        .any(|p| (p.j as usize) < n && on[p.j as usize])
            })
            .collect();
        let normal = normal.into_iter().map(|v| v.unwrap_or_default()).collect();
        Self { on, near, normal }
    }

    /// The outward normal of particle `i` if it is on the surface, else of the nearest surface
    /// particle among its neighbours in `list`.
    pub fn nearest_normal(&self, list: &NeighbourList, i: usize) -> Option<Vec2> {
        if self.on[i] {
            return Some(self.normal[i]);
        }
        let n = self.on.len();
        list.row(i)
            .iter()
            .filter(|p| (p.j as usize) < n && self.on[p.j as usize])
            .min_by(|a, b| {
                let r = |p: &Pair| p.xij.x.hypot(p.xij.y);
                r(a).total_cmp(&r(b))
            })
            .map(|p| self.normal[p.j as usize])
    }

    /// Number of surface particles.
    pub fn count(&self) -> usize {
        self.on.iter().filter(|&&s| s).count()
    }
}

/// `sum_j V_j W_ij`, the particle's own term included, for every row.
pub fn kernel_sums(list: &NeighbourList, kernel: &CubicSpline, volume: f64) -> Vec<f64> {
    (0..list.len())
        .map(|i| {
            let others: f64 = list
                .row(i)
                .iter()
                .map(|p| p.v * kernel.w(p.xij.x.hypot(p.xij.y)))
                .sum();
            volume * kernel.w(0.0) + others
        })
        .collect()
}

/// The standard Laplacian coefficients `c_ij = -2 V_j F_ij` (`lap f_i = sum_j c_ij (f_j -
/// f_i)`) of `conf`, divided by the row's kernel sum on the rows `near` the surface; `None` for
/// the corrected operators (consistent at the surface as they are).
pub fn normalised_laplacian(
    conf: &Neighbourhood,
    ops: Operators,
    near: &[bool],
) -> Option<Vec<f64>> {
    if ops == Operators::Corrected {
        return None;
    }
    let list = &conf.list;
    let sums = kernel_sums(list, conf.kernel(), conf.volume_of_fluid());
    let mut c = Vec::with_capacity(list.n_pairs());
    for (i, near_i) in near.iter().enumerate() {
        let scale = if *near_i { 1.0 / sums[i] } else { 1.0 };
        for p in list.row(i) {
            c.push(-scale * 2.0 * p.v * p.f);
        }
    }
    Some(c)
}

/// `div r_i` for every row of `list`.
pub fn position_divergence(list: &NeighbourList) -> Vec<f64> {
    (0..list.len())
        .map(|i| {
            list.row(i)
                .iter()
                .map(|p| -p.v * p.f * p.xij.norm_squared())
                .sum()
        })
        .collect()
}

/// The outward normal estimate at row `i`: minus the kernel gradient sum `sum_j V_j grad W_ij`
/// (which points into the fluid), normalised; `None` where it vanishes (a full support). The
/// normal a surface particle keeps (`Surface::normal`: the shifting's surface direction).
pub fn normal(list: &NeighbourList, i: usize) -> Option<Vec2> {
    let g = kernel_gradient_sum(list, i);
    (g.norm() > 1e-12).then(|| (-g).unit())
}

/// `sum_j V_j grad W_ij` of row `i`.
fn kernel_gradient_sum(list: &NeighbourList, i: usize) -> Vec2 {
    list.row(i)
        .iter()
        .fold(Vec2::default(), |g, p| g + p.xij * (p.v * p.f))
}

/// The normal the umbrella scan looks along, Marrone et al.'s (2010, Comput. Methods Appl.
/// Mech. Engrg. 199:1526, eq. 11): minus the renormalised kernel gradient sum
/// `M^{-1} sum_j V_j grad W_ij`, `M = sum_j V_j (x_j - x_i) (x) grad W_ij` the moment matrix of
/// the consistent gradient, normalised; `None` where the sum vanishes. Without `M^{-1}` the
/// normal of a particle whose support is cut unevenly (at a step in the surface) leans towards
/// its denser side, the scan along it finds the particles above the step, and the particle,
/// its support a third short, was solved as interior: on the dam break at N = 80 its pressure
/// rose to 60% of the head at the foot of the column and dug a crack into the surface
/// (docs/free_surface.md). Where `M` is nearly singular (one or two neighbours) the plain
/// sum's direction is kept. `m`: the row's [`moments`].
fn scan_normal(list: &NeighbourList, i: usize, m: [f64; 3]) -> Option<Vec2> {
    let g = kernel_gradient_sum(list, i);
    if g.norm() <= 1e-12 {
        return None;
    }
    let det = m[0] * m[2] - m[1] * m[1];
    let trace = m[0] + m[2];
    if det <= 1e-6 * trace * trace {
        return Some((-g).unit());
    }
    let renormalised = Vec2::new(m[2] * g.x - m[1] * g.y, m[0] * g.y - m[1] * g.x) / det;
    Some((-renormalised).unit())
}

/// The moment matrix `M = -sum_j V_j F_ij x_ij x_ij^T` of row `i` as `[Mxx, Mxy, Myy]`: the
/// identity for a full support, `I / 2` for a half plane; its trace is `div r`.
fn moments(list: &NeighbourList, i: usize) -> [f64; 3] {
    list.row(i).iter().fold([0.0; 3], |m, p| {
        let w = p.v * p.f;
        [
            m[0] - w * p.xij.x * p.xij.x,
            m[1] - w * p.xij.x * p.xij.y,
            m[2] - w * p.xij.y * p.xij.y,
        ]
    })
}

/// Marrone et al.'s bound on the smallest eigenvalue of `M` below which a particle is a
/// splash (their lambda <= 0.2): alone or nearly, in a thin filament, or at a sharp convex
/// corner of the fluid (0.09 at a right angle), none of which fills another particle's umbrella.
const SPLASH_MOMENT: f64 = 0.2;

/// Which rows are splash particles: the smallest eigenvalue of their `M` (`moments`, one per
/// row) at most `SPLASH_MOMENT`.
fn splashes(moments: &[[f64; 3]]) -> Vec<bool> {
    moments
        .iter()
        .map(|m| {
            let mean = 0.5 * (m[0] + m[2]);
            let radius = (0.25 * (m[0] - m[2]).powi(2) + m[1] * m[1]).sqrt();
            mean - radius <= SPLASH_MOMENT
        })
        .collect()
}

/// Marrone's scan: no neighbour in the umbrella of radius `h` around `x_i + h n` (farther than
/// `sqrt(2) h`), nor in the band `|tau . x_jT| + |n . x_jT| < h` (nearer).
/// Splash particles (`splash`, fluid rows only) do not fill the umbrella: one droplet above a
/// particle whose support is a quarter short does not make it interior (on the dam break at
/// N = 80 two such particles under one droplet were solved as interior and reached half the
/// head at the foot of the column).
fn umbrella_is_empty(list: &NeighbourList, i: usize, n: Vec2, h: f64, splash: &[bool]) -> bool {
    let tau = n.perp();
    let fills = |p: &Pair| (p.j as usize) >= splash.len() || !splash[p.j as usize];
    list.row(i).iter().filter(fills).all(|p| {
        let x_ji = -p.xij;
        let x_jt = x_ji - n * h;
        if x_ji.norm() >= std::f64::consts::SQRT_2 * h {
            x_jt.norm() >= h
        } else {
            tau.dot(x_jt).abs() + n.dot(x_jt).abs() >= h
        }
    })
}

/// `dr` without its component along the surface's outward normal at row `i` (Lind et al.
/// 2012: a particle at or near the free surface is shifted along it only, so the surface does
/// not swell). The normal is that of the surface particle itself, or of the nearest surface
/// particle in its row: not the row's own kernel-gradient sum, which near a wall points away
/// from the wall's images and would cancel the shift that keeps particles off the wall.
/// Unchanged where no surface particle is in the row.
pub fn along_surface(list: &NeighbourList, surface: &Surface, i: usize, dr: Vec2) -> Vec2 {
    match surface.nearest_normal(list, i) {
        Some(n) => dr - n * dr.dot(n),
        None => dr,
    }
}

/// The outward normal of every row on the free surface (`None` off it).
fn surface_normals(
    list: &NeighbourList,
    kernel: &CubicSpline,
    params: SurfaceParams,
) -> Vec<Option<Vec2>> {
    let div = position_divergence(list);
    let m: Vec<[f64; 3]> = (0..list.len()).map(|i| moments(list, i)).collect();
    let splash = splashes(&m);
    (0..list.len())
        .map(|i| {
            if div[i] >= params.divergence {
                return None;
            }
            scan_normal(list, i, m[i])
                .filter(|n| umbrella_is_empty(list, i, *n, kernel.h(), &splash))
                .and_then(|_| normal(list, i))
        })
        .collect()
}

/// Which rows are on the free surface.
pub fn detect(list: &NeighbourList, kernel: &CubicSpline, params: SurfaceParams) -> Vec<bool> {
    surface_normals(list, kernel, params)
        .iter()
        .map(Option::is_some)
        .collect()
}

#[cfg(test)]
mod tests;
