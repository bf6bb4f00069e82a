//! The neighbour rows compared by global identity: over owned + ghost particles on each rank
//! against the serial rows of all particles, without and with wall images.

use super::{Case, Checks};
use isph::geometry::vec2::Vec2;
use isph::parallel::comm;
use isph::parallel::distributed::Ghosts;
use isph::sph::neighbourhood::Neighbourhood;
use isph::sph::neighbours::{CellList, NeighbourList, Row};
use isph::sph::particles::Particles;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The neighbour rows of the owned particles over owned + ghost particles, by global id:
/// `(id_j, x_ij, F_ij)` sorted by id, then by periodic copy.
pub fn local_rows(case: &Case, owned: &Particles, ghosts: &Ghosts) -> Vec<Vec<(u32, Vec2, f64)>> {
    let mut points = owned.pos.clone();
    points.extend_from_slice(&ghosts.particles.pos);
    let ids: Vec<u32> = owned
        .id
        .iter()
        .chain(&ghosts.particles.id)
        .copied()
        .collect();
    let cells = CellList::new(points, &case.domain, case.kernel.support());
    let list = NeighbourList::build(&cells, owned.len(), &case.kernel, |_| 1.0);
    (0..owned.len())
        .map(|i| by_id(list.row(i), |j| ids[j]))
        .collect()
}

/// A row mapped to global ids, in the order of the serial rows (id, then copy).
fn by_id(row: Row, id: impl Fn(usize) -> u32) -> Vec<(u32, Vec2, f64)> {
    let mut out: Vec<(u32, Vec2, f64)> =
        row.iter().map(|q| (id(q.j as usize), q.xij, q.f)).collect();
    out.sort_by(|a, b| {
        a.0.cmp(&b.0)
            .then(b.1.x.total_cmp(&a.1.x))
            .then(b.1.y.total_cmp(&a.1.y))
    });
    out
}

pub fn neighbour_counts(case: &Case, owned: &Particles, ghosts: &Ghosts) -> Vec<u64> {
    let rows = local_rows(case, owned, ghosts);
    rows.iter().map(|row| row.len() as u64).collect()
}

/// The serial neighbour count of every particle, by id (each rank has the rows of its own).
pub fn weights_by_id(
    world: &SimpleCommunicator,
    case: &Case,
    owned: &Particles,
    weights: &[u64],
) -> Vec<f64> {
    let mut by_id = vec![0.0; case.all.len()];
    for (k, &id) in owned.id.iter().enumerate() {
        by_id[id as usize] = weights[k] as f64;
    }
    comm::sum_each(world, &by_id)
}

pub fn compare_rows(checks: &mut Checks, case: &Case, stage: &str, owned: &Particles, g: &Ghosts) {
    let rows = local_rows(case, owned, g);
    let cells = CellList::new(case.all.pos.clone(), &case.domain, case.kernel.support());
    let serial = NeighbourList::build(&cells, case.all.len(), &case.kernel, |_| 1.0);
    let (mut pairs, mut wrong, mut dx, mut df) = (0u64, 0u64, 0.0f64, 0.0f64);
    for (i, row) in rows.iter().enumerate() {
        let expected = by_id(serial.row(owned.id[i] as usize), |j| case.all.id[j]);
        pairs += row.len() as u64;
        let ids_match =
            row.len() == expected.len() && row.iter().zip(&expected).all(|(a, b)| a.0 == b.0);
        if !ids_match {
            wrong += 1;
            continue;
        }
        for (a, b) in row.iter().zip(&expected) {
            dx = dx.max((a.1 - b.1).norm());
            df = df.max((a.2 - b.2).abs());
        }
    }
    let world = checks.comm;
    let counts = gather(world, [owned.len() as u64, g.particles.len() as u64]);
    let (rows_all, pairs_all) = (
        comm::sum_count(world, rows.len() as u64),
        comm::sum_count(world, pairs),
    );
    let wrong = comm::sum_count(world, wrong);
    let (dx, df) = (comm::max(world, dx), comm::max(world, df));
    let ok = wrong == 0 && rows_all == case.all.len() as u64 && dx == 0.0 && df == 0.0;
    let detail = format!(
        "{}: {rows_all} rows, {pairs_all} pairs, {wrong} rows differ, max |dx_ij| {dx:.1e}, \
         max |dF_ij| {df:.1e}; (owned, ghosts) per rank {counts:?}",
        case.name
    );
    checks.check(&format!("rows by global id = serial, {stage}"), ok, &detail);
}

/// A pair of a configuration with wall images by global identity: the neighbour's id, or its
/// parent's id and the lines it is reflected across; then `x_ij`, `F_ij`, `V_j`.
type ImagePair = (u32, [usize; 2], Vec2, f64, f64);

/// Rows `0..rows` of the `Neighbourhood` (images and, with marker tangents, the filters and
/// weights of §7) of `pos` (with ids `ids`), by global identity, sorted.
fn neighbourhood_rows(
    case: &Case,
    pos: Vec<Vec2>,
    ids: &[u32],
    rows: usize,
) -> Vec<Vec<ImagePair>> {
    let (kernel, volume) = (&case.kernel, case.all.volume);
    let n = pos.len();
    let conf = Neighbourhood::new(
        pos,
        &case.domain,
        &case.boundaries,
        &case.images,
        kernel,
        volume,
    );
    let keys = conf.images.keys();
    let who = |j: usize| match j.checked_sub(n) {
        None => (ids[j], [usize::MAX; 2]),
        Some(m) => (ids[keys[m][0]], [keys[m][1], keys[m][2]]),
    };
    (0..rows)
        .map(|i| {
            let mut row: Vec<ImagePair> = conf
                .list
                .row(i)
                .iter()
                .map(|q| {
                    let (id, lines) = who(q.j as usize);
                    (id, lines, q.xij, q.f, q.v)
                })
                .collect();
            row.sort_by(|a, b| {
                (a.0, a.1)
                    .cmp(&(b.0, b.1))
                    .then(b.2.x.total_cmp(&a.2.x))
                    .then(b.2.y.total_cmp(&a.2.y))
            });
            row
        })
        .collect()
}

/// The rows of the owned particles with wall images over owned + ghost particles (every
/// rank making the images of its ghosts from their positions) against the serial rows.
pub fn compare_image_rows(
    checks: &mut Checks,
    case: &Case,
    stage: &str,
    owned: &Particles,
    g: &Ghosts,
) {
    let mut pos = owned.pos.clone();
    pos.extend_from_slice(&g.particles.pos);
    let ids: Vec<u32> = owned.id.iter().chain(&g.particles.id).copied().collect();
    let rows = neighbourhood_rows(case, pos, &ids, owned.len());
    let serial = neighbourhood_rows(case, case.all.pos.clone(), &case.all.id, case.all.len());
    let (mut wrong, mut images, mut d) = (0u64, 0u64, 0.0f64);
    for (i, row) in rows.iter().enumerate() {
        let expected = &serial[owned.id[i] as usize];
        images += row.iter().filter(|q| q.1[0] != usize::MAX).count() as u64;
        if row.len() != expected.len()
            || row
                .iter()
                .zip(expected)
                .any(|(a, b)| (a.0, a.1) != (b.0, b.1))
        {
            wrong += 1;
            continue;
        }
        for (a, b) in row.iter().zip(expected) {
            d = d
                .max((a.2 - b.2).norm())
                .max((a.3 - b.3).abs())
                .max((a.4 - b.4).abs());
        }
    }
    let world = checks.comm;
    let (wrong, images, d) = (
        comm::sum_count(world, wrong),
        comm::sum_count(world, images),
        comm::max(world, d),
    );
    let ok = wrong == 0 && d == 0.0;
    let detail = format!(
        "{}: {images} image pairs, {wrong} rows differ, max difference of x_ij, F_ij, V_j {d:.1e}",
        case.name
    );
    checks.check(
        &format!("rows with wall images = serial, {stage}"),
        ok,
        &detail,
    );
}

/// `x` of every rank, in rank order.
fn gather(comm: &SimpleCommunicator, x: [u64; 2]) -> Vec<[u64; 2]> {
    let mut all = vec![0u64; 2 * comm.size() as usize];
    comm.all_gather_into(&x[..], &mut all[..]);
    all.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}
