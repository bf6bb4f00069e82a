//! A rank's rows ([`Neighbourhood::build_owned`]) against the serial rows of the same particles.

use super::*;
use crate::boundary::conditions::Boundary;
use crate::geometry::walls::{WallCondition, WallMotion};
use crate::linalg::csr::Csr;
use crate::sph::particles::Particles;

/// A pair by identity: a fluid neighbour by its serial index, an image by its parent's, with
/// its offset, `F` and volume.
type Identified = (bool, u64, Vec2, f64, f64);

/// The periodic half channel of `sph::assembly`'s tests: a wall on top, symmetry below.
fn half_channel(n: usize) -> (Vec<Vec2>, Domain, Vec<Boundary>, CubicSpline, f64) {
    let dx = 1.0 / n as f64;
    let parts = Particles::lattice(n, n / 2, dx, Vec2::new(-1.0, 0.0));
    let domain = Domain {
        lo: Vec2::new(-1.0, 0.0),
        hi: Vec2::new(0.0, 0.5),
        periodic: [true, false],
    };
    let wall = |y: f64, ny: f64, condition| Boundary {
        name: "b".into(),
        point: Vec2::new(0.0, y),
        normal: Vec2::new(0.0, ny),
        condition,
        weight: 1.0,
        circle: None,
    };
    let walls = vec![
        wall(
            0.5,
            1.0,
            WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
        ),
        wall(0.0, -1.0, WallCondition::Symmetry),
    ];
    (
        parts.pos,
        domain,
        walls,
        CubicSpline::new(1.7 * dx),
        dx * dx,
    )
}

fn identified(conf: &Neighbourhood, i: usize, order: impl Fn(usize) -> u64) -> Vec<Identified> {
    let n = conf.n();
    let row = conf.list.row(i).iter();
    row.map(|p| {
        let j = p.j as usize;
        let (image, who) = match j.checked_sub(n) {
            None => (false, order(j)),
            Some(m) => (true, order(conf.images.parent[m])),
        };
        (image, who, p.xij, p.f, p.v)
    })
    .collect()
}

/// Row `i` of `a` by global column, sorted.
fn global_row(a: &Csr, i: usize, order: impl Fn(usize) -> u64) -> Vec<(u64, u64)> {
    let (cols, vals) = a.row(i);
    let global = cols.iter().map(|&c| order(c as usize));
    let mut row: Vec<(u64, u64)> = global.zip(vals.iter().map(|v| v.to_bits())).collect();
    row.sort_by_key(|e| e.0);
    row
}

#[test]
fn owned_rows_are_the_serial_rows_in_the_serial_order() {
    let (pos, domain, walls, kernel, volume) = half_channel(24);
    let method = ImageMethod::Mirror;
    let serial = Neighbourhood::new(pos.clone(), &domain, &walls, &method, &kernel, volume);
    // a rank owning the particles of a band at the periodic side, its ghosts (all others) after
    // them in reverse order: local order differs from the serial one
    let owned: Vec<usize> = (0..pos.len())
        .filter(|&k| (pos[k].x + 0.9).abs() < 0.2)
        .collect();
    let ghosts = (0..pos.len()).rev().filter(|k| !owned.contains(k));
    let local: Vec<usize> = owned.iter().copied().chain(ghosts).collect();
    let order: Vec<u64> = local.iter().map(|&k| k as u64).collect();
    let rows = OwnedRows {
        n: owned.len(),
        order: &order,
    };
    let points = local.iter().map(|&k| pos[k]).collect();
    let reuse = Reuse::default();
    let rank = Neighbourhood::build_owned(
        points, rows, &domain, &walls, &method, &kernel, volume, reuse,
    );
    assert_eq!(rank.n_rows(), owned.len());
    assert_eq!(rank.n(), pos.len());
    let values = rank.phi_values(&walls);
    let serial_values = serial.phi_values(&walls);
    let a = rank.pattern().assemble(&rank.list, &values, 0.0, 2.0, None);
    let s = serial
        .pattern()
        .assemble(&serial.list, &serial_values, 0.0, 2.0, None);
    for (i, &k) in owned.iter().enumerate() {
        let mine = identified(&rank, i, |j| order[j]);
        assert_eq!(
            mine,
            identified(&serial, k, |j| j as u64),
            "row of particle {k}"
        );
        let by_global = global_row(&a.matrix, i, |c| order[c]);
        assert_eq!(by_global, global_row(&s.matrix, k, |c| c as u64));
        assert_eq!(a.rhs_shift[i].to_bits(), s.rhs_shift[k].to_bits());
    }
}
