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
                let r = |p: &&Pair| p.xij.x.hypot(p.xij.y);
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
    let g = list
        .row(i)
        .iter()
        .fold(Vec2::default(), |g, p| g + p.xij * (p.v * p.f));
    (g.norm() > 1e-12).then(|| (-g).unit())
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
/// sum's direction is kept.
fn scan_normal(list: &NeighbourList, i: usize) -> Option<Vec2> {
    let g = list
        .row(i)
        .iter()
        .fold(Vec2::default(), |g, p| g + p.xij * (p.v * p.f));
    let m = moments(list, i);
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
/// splash, alone or nearly (their lambda <= 0.2).
const SPLASH_MOMENT: f64 = 0.2;

/// Which rows are splash particles: the smallest eigenvalue of their `M` at most
/// `SPLASH_MOMENT`.
fn splashes(list: &NeighbourList) -> Vec<bool> {
    (0..list.len())
        .map(|i| {
            let m = moments(list, i);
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
    let fills = |p: &&Pair| (p.j as usize) >= splash.len() || !splash[p.j as usize];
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
    let splash = splashes(list);
    (0..list.len())
        .map(|i| {
            if div[i] >= params.divergence {
                return None;
            }
            scan_normal(list, i)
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
mod tests {
    use super::*;
    use crate::geometry::cells::CellList;
    use crate::geometry::domain::Domain;
    use crate::sph::neighbourhood::Neighbourhood;

    /// A 20 x 12 block of lattice particles in open space: the outer ring is the surface, the
    /// inside is not, and `div r` is 2 (to the lattice moment) in the interior.
    #[test]
    fn the_outer_ring_of_a_block_is_the_surface() {
        block(0.0);
    }

    /// The same block with every particle moved by up to 0.1 dx: still the ring, and only it.
    #[test]
    fn a_disordered_block_keeps_its_ring_and_only_it() {
        block(0.1);
    }

    /// An `nx x ny` lattice of spacing `s` from the origin, each node moved by up to
    /// `jitter s` (fixed pattern), and its neighbour list with volume `dx^2`, `h = 1.547 dx`.
    fn lattice(
        nx: usize,
        ny: usize,
        s: f64,
        jitter: f64,
        dx: f64,
    ) -> (Vec<Vec2>, NeighbourList, CubicSpline) {
        let shake = |k: usize, a: usize| {
            jitter * s * ((((k * 7919 + a * 104_729) % 997) as f64 / 498.5) - 1.0)
        };
        let pos: Vec<Vec2> = (0..nx * ny)
            .map(|k| {
                let x = ((k % nx) as f64 + 0.5) * s + shake(k, 0);
                Vec2::new(x, ((k / nx) as f64 + 0.5) * s + shake(k, 1))
            })
            .collect();
        let kernel = CubicSpline::new(1.5470663 * dx);
        let domain = Domain {
            lo: Vec2::new(-1.0, -1.0),
            hi: Vec2::new(3.0, 3.0),
            periodic: [false, false],
        };
        let cells = CellList::new(pos.clone(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, pos.len(), &kernel, |_| dx * dx);
        (pos, list, kernel)
    }

    fn block(jitter: f64) {
        let (nx, ny, dx) = (20usize, 12usize, 0.05);
        let (_, list, kernel) = lattice(nx, ny, dx, jitter, dx);
        let div = position_divergence(&list);
        let surface = detect(&list, &kernel, SurfaceParams::default());
        for k in 0..nx * ny {
            let (i, j) = (k % nx, k / nx);
            let ring = i == 0 || j == 0 || i + 1 == nx || j + 1 == ny;
            // the support 2h = 3.09 dx reaches three rows
            let deep = i >= 3 && j >= 3 && i + 3 < nx && j + 3 < ny;
            if deep && jitter == 0.0 {
                // the lattice root k = 1.547 makes the moment exactly 1 per dimension
                assert!(
                    (div[k] - 2.0).abs() < 1e-6,
                    "div r = {} at ({i}, {j})",
                    div[k]
                );
            }
            assert_eq!(surface[k], ring, "particle ({i}, {j}), div r = {}", div[k]);
        }
    }

    /// A dilated, slightly disordered lattice (spacing 1.25 dx, volume dx^2: `div r` about 1.3
    /// everywhere) is below the threshold but not a surface inside: the umbrella scan finds
    /// neighbours in every direction, so only its outer ring is flagged.
    #[test]
    fn the_umbrella_scan_keeps_a_dilated_interior_off_the_surface() {
        let (n, dx) = (16usize, 0.05);
        let (_, list, kernel) = lattice(n, n, 1.25 * dx, 0.05, dx);
        let div = position_divergence(&list);
        let surface = detect(&list, &kernel, SurfaceParams::default());
        for k in 0..n * n {
            let (i, j) = (k % n, k / n);
            let ring = i == 0 || j == 0 || i + 1 == n || j + 1 == n;
            if !ring {
                assert!(div[k] < 1.5, "div r = {} at ({i}, {j})", div[k]);
            }
            assert_eq!(surface[k], ring, "particle ({i}, {j}), div r = {}", div[k]);
        }
    }

    /// A particle at a step in a sloping surface (the dam break at N = 80, step 800, at
    /// x = 1.26 a: its support a third short, `div r` = 1.19, 16 neighbours, in units of dx
    /// about it) is on the surface. Along the plain kernel-gradient normal, which leans 20
    /// degrees towards the denser side, the umbrella scan finds the particle above the step
    /// (at (-1.12, 1.56)) and the particle was solved as interior; along Marrone's
    /// renormalised normal the umbrella is empty.
    #[test]
    fn a_particle_at_a_step_in_a_sloping_surface_is_on_the_surface() {
        let dx = 0.05;
        let offsets = [
            (-0.984, -2.462),
            (-1.851, -1.293),
            (1.097, -2.695),
            (0.079, -1.66),
            (-2.274, -0.469),
            (-0.952, -0.68),
            (0.456, -0.837),
            (2.202, -1.642),
            (-1.649, 0.216),
            (1.372, -0.199),
            (-1.12, 1.555),
            (2.684, -0.89),
            (0.0, 0.0),
            (0.555, -2.252),
            (-0.891, -1.713),
            (-2.959, 0.133),
            (1.587, -1.043),
        ];
        let (list, kernel) = list_of(&offsets, dx);
        let k = 12;
        assert_eq!(list.row(k).len(), 16);
        let div = position_divergence(&list)[k];
        assert!((div - 1.191).abs() < 1e-3, "div r = {div}");
        let surface = detect(&list, &kernel, SurfaceParams::default());
        assert!(surface[k], "the particle at the step is not on the surface");
        // its kept normal is the plain one (the shifting's direction)
        let found = Surface::find(&list, &kernel, SurfaceParams::default());
        let plain = normal(&list, k).unwrap();
        assert!((found.normal[k] - plain).norm() < 1e-15);
    }

    /// A particle whose support is a quarter short (`div r` = 1.25; the dam break at N = 80,
    /// step 925, x = 1.55 a: every particle within two supports of it, in units of dx about
    /// it) with two droplets in its umbrella (the smallest eigenvalues of their moment
    /// matrices 0.13 and 0.08) is on the surface: the droplets do not fill the umbrella.
    #[test]
    fn a_droplet_does_not_make_the_particles_below_it_interior() {
        let dx = 0.05;
        let offsets = [
            (-0.932, -6.025),
            (-0.081, -5.399),
            (-2.772, -5.226),
            (1.938, -5.605),
            (-3.766, -4.315),
            (-1.208, -5.09),
            (-2.062, -4.532),
            (0.927, -5.738),
            (-4.81, -3.831),
            (-0.191, -4.407),
            (2.664, -4.858),
            (-5.417, -2.814),
            (-2.821, -4.014),
            (0.884, -4.741),
            (-3.91, -3.388),
            (-1.199, -4.077),
            (1.799, -4.433),
            (-2.414, -3.177),
            (0.637, -3.747),
            (3.464, -4.255),
            (-4.461, -2.571),
            (-1.237, -3.184),
            (2.48, -3.613),
            (-3.275, -2.642),
            (-0.189, -3.303),
            (4.507, -3.899),
            (-4.841, -1.777),
            (-2.008, -2.258),
            (1.522, -3.4),
            (-3.401, -1.762),
            (0.116, -2.339),
            (3.371, -3.189),
            (-5.447, -1.115),
            (-0.957, -0.876),
            (1.185, -2.49),
            (5.115, -3.127),
            (-4.083, -1.147),
            (0.384, -1.188),
            (2.666, -2.571),
            (-5.559, -0.146),
            (-2.562, -0.284),
            (2.065, -1.975),
            (4.373, -2.128),
            (-4.484, -0.177),
            (-1.289, 0.04),
            (3.22, -1.641),
            (-6.113, 0.854),
            (-3.578, 0.239),
            (0.0, 0.0),
            (3.402, -0.662),
            (-1.87, -0.495),
            (1.1, -1.78),
            (6.029, -0.704),
            (-3.969, 0.942),
            (1.439, 0.988),
            (4.436, -0.921),
            (-5.714, 2.2),
            (-3.18, -0.416),
            (-0.442, -1.441),
            (4.025, -2.78),
            (-4.793, 2.428),
            (-0.984, 2.232),
            (2.31, -0.884),
            (5.156, -1.788),
            (-5.381, 0.4),
            (-2.367, -1.539),
            (1.406, -0.277),
            (-4.759, 1.375),
            (-1.106, -2.321),
            (-2.754, 1.433),
        ];
        let (list, kernel) = list_of(&offsets, dx);
        let k = 48;
        assert_eq!(list.row(k).len(), 17);
        let div = position_divergence(&list)[k];
        assert!((div - 1.250).abs() < 1e-3, "div r = {div}");
        let splash = splashes(&list);
        let droplets = list.row(k).iter().filter(|p| splash[p.j as usize]).count();
        assert_eq!(droplets, 2);
        let surface = detect(&list, &kernel, SurfaceParams::default());
        assert!(
            surface[k],
            "the particle under the droplets is not on the surface"
        );
    }

    /// The neighbour list of particles at `offsets` (in units of `dx`) about (1, 1), volume
    /// `dx^2`, `h = 1.547 dx`.
    fn list_of(offsets: &[(f64, f64)], dx: f64) -> (NeighbourList, CubicSpline) {
        let pos: Vec<Vec2> = offsets
            .iter()
            .map(|&(a, b)| Vec2::new(1.0 + a * dx, 1.0 + b * dx))
            .collect();
        let kernel = CubicSpline::new(1.5470663 * dx);
        let domain = Domain {
            lo: Vec2::new(-1.0, -1.0),
            hi: Vec2::new(3.0, 3.0),
            periodic: [false, false],
        };
        let cells = CellList::new(pos.clone(), &domain, kernel.support());
        let list = NeighbourList::build(&cells, pos.len(), &kernel, |_| dx * dx);
        (list, kernel)
    }

    fn open_block(nx: usize, ny: usize, dx: f64) -> Neighbourhood {
        open_block_moved(nx, ny, dx, None)
    }

    /// The open block with particle `moved.0` displaced by `moved.1`.
    fn open_block_moved(
        nx: usize,
        ny: usize,
        dx: f64,
        moved: Option<(usize, Vec2)>,
    ) -> Neighbourhood {
        let mut pos: Vec<Vec2> = (0..nx * ny)
            .map(|k| Vec2::new(((k % nx) as f64 + 0.5) * dx, ((k / nx) as f64 + 0.5) * dx))
            .collect();
        if let Some((k, d)) = moved {
            pos[k] += d;
        }
        let domain = Domain {
            lo: Vec2::new(-1.0, -1.0),
            hi: Vec2::new(2.0, 2.0),
            periodic: [false, false],
        };
        let kernel = CubicSpline::new(1.5470663 * dx);
        let mirror = crate::boundary::tangents::ImageMethod::Mirror;
        Neighbourhood::new(pos, &domain, &[], &mirror, &kernel, dx * dx)
    }

    /// §8's normalised kernel: on the rows near the surface the standard coefficients
    /// `-2 V F` are divided by the row's kernel sum (below 1 there), elsewhere unchanged; the
    /// corrected operators are left alone.
    #[test]
    fn near_the_surface_the_laplacian_is_divided_by_the_kernel_sum() {
        let conf = open_block(14, 10, 0.05);
        let surface = Surface::find(&conf.list, conf.kernel(), SurfaceParams::default());
        let c = normalised_laplacian(&conf, Operators::Standard, &surface.near).expect("some");
        let sums = kernel_sums(&conf.list, conf.kernel(), conf.volume_of_fluid());
        let (mut near, mut far) = (0, 0);
        for (i, &sum) in sums.iter().enumerate() {
            let start = conf.list.row_start(i);
            for (k, p) in conf.list.row(i).iter().enumerate() {
                let plain = -2.0 * p.v * p.f;
                let want = if surface.near[i] {
                    plain / sums[i]
                } else {
                    plain
                };
                assert!((c[start + k] - want).abs() <= 1e-14 * plain.abs());
            }
            if surface.on[i] {
                assert!(sum < 0.9, "cut support at {i}: {sum}");
            }
            if surface.near[i] {
                near += 1;
            } else {
                far += 1;
                assert!(
                    (sums[i] - 1.0).abs() < 0.02,
                    "full support at {i}: {}",
                    sums[i]
                );
            }
        }
        assert!(near > 0 && far > 0);
        assert!(normalised_laplacian(&conf, Operators::Corrected, &surface.near).is_none());
    }

    /// Shifting near the surface keeps only the part along the surface, whose normal is that of
    /// the nearest surface particle: for a particle under the top row, moved sideways so that
    /// its own kernel-gradient sum tilts, the kept shift is along the top row's surface (the own
    /// sum would have removed part of it; near a wall it points away from the images).
    #[test]
    fn shifting_near_the_surface_follows_the_nearest_surface_normal() {
        let (nx, ny, dx) = (14usize, 10usize, 0.05);
        let below = (ny - 2) * nx + 7;
        let conf = open_block_moved(nx, ny, dx, Some((below, Vec2::new(0.3 * dx, 0.0))));
        let surface = Surface::find(&conf.list, conf.kernel(), SurfaceParams::default());
        assert!(!surface.on[below] && surface.near[below]);
        let above = surface.normal[below + nx];
        let own = normal(&conf.list, below).expect("a tilted row");
        assert!(own.x.abs() > 0.05, "own normal {own:?}");
        let dr = Vec2::new(0.1 * dx, 0.02 * dx);
        let kept = along_surface(&conf.list, &surface, below, dr);
        assert!(
            kept.dot(above).abs() < 1e-15,
            "kept {kept:?}, normal {above:?}"
        );
        let expected = dr - above * dr.dot(above);
        assert!((kept - expected).norm() < 1e-15);
        // deep inside, no surface particle in the row: unchanged
        let deep = 4 * nx + 7;
        assert_eq!(along_surface(&conf.list, &surface, deep, dr), dr);
    }
}
