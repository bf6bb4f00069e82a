//! The decomposition under `mpirun` (feature `mpi`): the ghost exchange reproduces the serial
//! neighbour lists by global id (issue 21, item 5's first test).
//!
//! ```text
//! cargo build --release --features mpi --example mpi_ghosts
//! mpirun -np 3 target/release/examples/mpi_ghosts
//! ```
//!
//! For the initial particles of five shipped cases at small `n`, every rank first holds the
//! particles whose id is its rank modulo P (not their owners). Then: the balanced cuts against
//! the serial partition of all particles; migration (each particle on its owner, exactly
//! once); the ghost layer, and the neighbour rows of the owned particles built by the serial
//! search (`CellList`, `NeighbourList`) over owned + ghost particles, mapped to global ids,
//! against the rows of the same particles in the serial list of all particles (same ids, same
//! offsets `x_ij` and `F_ij`); and the rows with wall images (`Neighbourhood` over owned + ghost
//! particles: each rank makes its ghosts' images from their positions; marker tangents with
//! their filters and weights where the case has them) against the serial `Neighbourhood`'s,
//! by id (an image by its parent's id and lines). The same after a move below half the skin with the ghosts
//! refreshed along their lists, after a move of a few cells migrated under the old cuts, and
//! after a rebalance weighted by the neighbour counts. Refusals: weights of the wrong length,
//! ghosts of particles not migrated, particles whose fields differ between ranks, each an
//! error on every rank (none hangs). Rank 0 prints one line per check and
//! `mpi ghosts: N passed, M failed`; the exit code is 1 on a failure.

use checks::{exit_code, refused, Checks};
use isph::boundary::conditions::Boundary;
use isph::boundary::tangents::ImageMethod;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::geometry::domain::Domain;
use isph::geometry::vec2::Vec2;
use isph::parallel::comm::{self, Mpi};
use isph::parallel::decomposition::Decomposition;
use isph::parallel::distributed::{migrate, Ghosts};
use isph::parallel::grid::Grid;
use isph::parallel::partition::Partition;
use isph::sph::kernel::CubicSpline;
use isph::sph::particles::Particles;
use rows::{compare_image_rows, compare_rows, neighbour_counts, weights_by_id};
use std::path::Path;
use std::process::ExitCode;

#[path = "../mpi_common/checks.rs"]
mod checks;
mod rows;

/// The cases and their resolutions `n`.
const CASES: [(&str, usize); 5] = [
    ("poiseuille", 20),
    ("taylor_green", 24),
    ("taylor_couette", 10),
    ("cavity", 24),
    ("dam_break", 12),
];

fn main() -> ExitCode {
    exit_code("mpi_ghosts", run())
}

fn run() -> isph::Result<usize> {
    let mpi = Mpi::init()?;
    let mut checks = Checks::new(mpi.world());
    for (name, n) in CASES {
        one_case(&mut checks, name, n)?;
    }
    refusals(&mut checks)?;
    Ok(checks.finish("mpi ghosts"))
}

/// A case's particles (in id order, all of them on every rank) and its search.
struct Case {
    name: String,
    all: Particles,
    domain: Domain,
    kernel: CubicSpline,
    /// Support plus the Verlet skin.
    radius: f64,
    skin: f64,
    boundaries: Vec<Boundary>,
    images: ImageMethod,
}

fn one_case(checks: &mut Checks, name: &str, n: usize) -> isph::Result<()> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("cases/{name}.toml"));
    let s = setup(&CaseSettings::load(&path, &[format!("resolution.n={n}")])?);
    let skin = s.model.params.neighbour_skin * s.model.dx;
    let mut case = Case {
        name: format!("{name} (n = {n}, {} particles)", s.particles.len()),
        all: s.particles,
        domain: s.model.domain,
        kernel: s.model.kernel,
        radius: s.model.kernel.support() + skin,
        skin,
        boundaries: s.model.boundaries.clone(),
        images: s.model.images.clone(),
    };
    let (p, r) = (checks.size(), checks.rank());
    let grid = Grid::new(&case.domain, case.kernel.support())?;
    // every rank starts with the ids equal to its rank modulo P
    let mine: Vec<u32> = (0..case.all.len() as u32)
        .filter(|&id| id as usize % p == r)
        .collect();
    let mine = select(&case.all, &mine);
    let d = Decomposition::balance(checks.comm, grid, &mine.pos, None)?;
    check_cuts(checks, &case, &d, None);
    let mut owned = migrate(checks.comm, &d, &mine)?;
    check_owners(checks, &case, &d, &owned);
    let mut ghosts = Ghosts::build(checks.comm, &d, &owned, case.radius)?;
    compare_rows(checks, &case, "initial", &owned, &ghosts);
    compare_image_rows(checks, &case, "initial", &owned, &ghosts);
    // below half the skin: the same lists, the ghosts' new positions
    let small = 0.49 * case.skin / 2f64.sqrt();
    displace(&mut case, &mut owned, small, 0.0);
    ghosts.refresh(checks.comm, &owned)?;
    compare_rows(checks, &case, "moved < skin/2, refreshed", &owned, &ghosts);
    compare_image_rows(checks, &case, "moved < skin/2", &owned, &ghosts);
    // a few cells: migrated under the old cuts, a new layer
    let big = 2.0 * case.kernel.support();
    displace(&mut case, &mut owned, big, 0.4);
    let owned = migrate(checks.comm, &d, &owned)?;
    check_owners(checks, &case, &d, &owned);
    let ghosts = Ghosts::build(checks.comm, &d, &owned, case.radius)?;
    compare_rows(checks, &case, "moved 2 supports, migrated", &owned, &ghosts);
    // rebalanced by the neighbour counts
    let weights = neighbour_counts(&case, &owned, &ghosts);
    let d = Decomposition::balance(checks.comm, grid, &owned.pos, Some(&weights))?;
    let by_id = weights_by_id(checks.comm, &case, &owned, &weights);
    check_cuts(checks, &case, &d, Some(&by_id));
    let owned = migrate(checks.comm, &d, &owned)?;
    check_owners(checks, &case, &d, &owned);
    let ghosts = Ghosts::build(checks.comm, &d, &owned, case.radius)?;
    compare_rows(checks, &case, "rebalanced by neighbours", &owned, &ghosts);
    Ok(())
}

/// Particles `which` of `p`.
fn select(p: &Particles, which: &[u32]) -> Particles {
    let mut out = p.clone();
    out.permute(which);
    out
}

/// Every particle (owned here and in the serial copy) moved by the smooth field of amplitude
/// `a` and phase `phase`, wrapped into the box: the same numbers on every rank.
fn displace(case: &mut Case, owned: &mut Particles, a: f64, phase: f64) {
    let l = Vec2::new(case.domain.length(0), case.domain.length(1));
    let tau = 2.0 * std::f64::consts::PI;
    let field = |x: Vec2| {
        let d = Vec2::new(
            (tau * x.x / l.x + 1.3 * x.y + phase).sin(),
            (tau * x.y / l.y - 0.7 * x.x + phase).cos(),
        );
        case.domain.wrap(x + d * a)
    };
    for x in owned.pos.iter_mut().chain(case.all.pos.iter_mut()) {
        *x = field(*x);
    }
}

/// The splitters against the serial partition of all particles (weights by id, or one each).
fn check_cuts(checks: &mut Checks, case: &Case, d: &Decomposition, weights: Option<&[f64]>) {
    let cells: Vec<[u32; 2]> = case.all.pos.iter().map(|&x| d.grid.cell(x)).collect();
    let ones = vec![1.0; cells.len()];
    let serial = Partition::morton(&cells, weights.unwrap_or(&ones), checks.size());
    let ok = serial.as_ref().is_ok_and(|s| s.splitters == d.splitters);
    let kind = if weights.is_some() {
        "neighbour counts"
    } else {
        "counts"
    };
    let detail = format!("{}: splitters {:?}", case.name, d.splitters);
    checks.check(&format!("cuts by {kind} = serial"), ok, &detail);
}

/// This rank owns exactly the particles the decomposition gives it, in (key, id) order.
fn check_owners(checks: &mut Checks, case: &Case, d: &Decomposition, owned: &Particles) {
    let r = checks.rank();
    let mut expected: Vec<(u64, u32)> = (0..case.all.len())
        .filter(|&k| d.owner(case.all.pos[k]) == r)
        .map(|k| (d.grid.key(case.all.pos[k]), case.all.id[k]))
        .collect();
    expected.sort_unstable();
    let got: Vec<(u64, u32)> = owned
        .pos
        .iter()
        .zip(&owned.id)
        .map(|(&x, &id)| (d.grid.key(x), id))
        .collect();
    let same_state = owned.id.iter().enumerate().all(|(k, &id)| {
        let s = id as usize;
        owned.pos[k] == case.all.pos[s] && owned.vel[k] == case.all.vel[s]
    });
    let total = comm::sum_count(checks.comm, owned.len() as u64);
    let ok = got == expected && same_state && total == case.all.len() as u64;
    let detail = format!("{}: {total} particles owned once", case.name);
    checks.check("migration to the owners", ok, &detail);
}

/// Bad input on one rank is an error on every rank, with the reason on the offender.
fn refusals(checks: &mut Checks) -> isph::Result<()> {
    let (p, r) = (checks.size(), checks.rank());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/cavity.toml");
    let all = setup(&CaseSettings::load(&path, &["resolution.n=8".into()])?).particles;
    let domain = Domain {
        lo: Vec2::new(0.0, 0.0),
        hi: Vec2::new(1.0, 1.0),
        periodic: [false, false],
    };
    let grid = Grid::new(&domain, 0.25)?;
    let last = r + 1 == p;
    let weights = vec![1; all.len() - usize::from(last)];
    let e = Decomposition::balance(checks.comm, grid, &all.pos, Some(&weights)).err();
    let ok = refused(&e, Some(last), "63 weights for 64 particles");
    checks.check("weights of the wrong length refused", ok, &format!("{e:?}"));
    let mine: Vec<u32> = (0..all.len() as u32)
        .filter(|&id| id as usize % p == r)
        .collect();
    let mine = select(&all, &mine);
    let d = Decomposition::balance(checks.comm, grid, &mine.pos, None)?;
    if p > 1 {
        let e = Ghosts::build(checks.comm, &d, &mine, 0.3).err();
        let stray = (0..mine.len()).any(|k| d.owner(mine.pos[k]) != r);
        let first = comm::max(checks.comm, if stray { -(r as f64) } else { -(p as f64) });
        let ok = refused(
            &e,
            Some(-first == r as f64),
            "is not its own (migrate first)",
        );
        checks.check(
            "ghosts of particles not migrated refused",
            ok,
            &format!("{e:?}"),
        );
        let mut odd = mine.clone();
        if r == 0 {
            odd.surface = vec![false; odd.len()];
        }
        let e = migrate(checks.comm, &d, &odd).err();
        let ok = refused(
            &e,
            Some(true),
            "fields differ between ranks: Layout { surface: true",
        );
        checks.check("particles with other fields refused", ok, &format!("{e:?}"));
    }
    Ok(())
}
