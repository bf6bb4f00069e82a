//! Unit tests of `sph::free_surface`: detection on lattices and on recorded configurations.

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
    let shake =
        |k: usize, a: usize| jitter * s * ((((k * 7919 + a * 104_729) % 997) as f64 / 498.5) - 1.0);
    let pos: Vec<Vec2> = (0..nx * ny)
        .map(|k| {
            let x = ((k % nx) as f64 + 0.5) * s + shake(k, 0);
            Vec2::new(x, ((k / nx) as f64 + 0.5) * s + shake(k, 1))
        })
        .collect();
    let (list, kernel) = list_at(&pos, dx);
    (pos, list, kernel)
}

/// The neighbour list of particles at `pos` in open space, volume `dx^2`, `h = 1.547 dx`.
fn list_at(pos: &[Vec2], dx: f64) -> (NeighbourList, CubicSpline) {
    let kernel = CubicSpline::new(1.5470663 * dx);
    let domain = Domain {
        lo: Vec2::new(-1.0, -1.0),
        hi: Vec2::new(3.0, 3.0),
        periodic: [false, false],
    };
    let cells = CellList::new(pos.to_vec(), &domain, kernel.support());
    let list = NeighbourList::build(&cells, pos.len(), &kernel, |_| dx * dx);
    (list, kernel)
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
    let moments: Vec<[f64; 3]> = (0..list.len()).map(|i| moments(&list, i)).collect();
    let splash = splashes(&moments);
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
    list_at(&pos, dx)
}

fn open_block(nx: usize, ny: usize, dx: f64) -> Neighbourhood {
    open_block_moved(nx, ny, dx, None)
}

/// The open block with particle `moved.0` displaced by `moved.1`.
fn open_block_moved(nx: usize, ny: usize, dx: f64, moved: Option<(usize, Vec2)>) -> Neighbourhood {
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
