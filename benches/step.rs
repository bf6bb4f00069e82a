//! Throughput of the Poiseuille step (particle-steps per second) and its time split.
//!
//! `cargo bench` prints divan's table (items/s = particle-steps per second), then, per N, the
//! split of a few steps between neighbour search, assembly, viscous solve, pressure solve and
//! position update.

use divan::Bencher;
use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::time::step::Simulation;
use std::path::Path;

const SIZES: [usize; 3] = [40, 80, 160];

fn solver(n: usize) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/poiseuille.toml");
    let cfg = CaseSettings::load(&path, &[format!("resolution.n={n}")]).expect("shipped case");
    let s = setup(&cfg);
    let mut solver = Simulation::new(s.model, s.particles);
    // leave the start-up transient of the solvers (zero initial guess) behind
    for _ in 0..2 {
        solver.step().expect("step");
    }
    solver.timings = Default::default();
    solver
}

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn poiseuille_step(bencher: Bencher, n: usize) {
    let base = solver(n);
    bencher
        .counter(divan::counter::ItemsCount::new(base.particles.len()))
        .with_inputs(|| base.clone())
        .bench_local_values(|mut s| s.step().expect("step"));
}

/// The pieces of one outer iteration at N = 160, for profiling.
mod parts {
    use super::*;
    use isph::linalg::ic0::Ic0;
    use isph::sph::assembly::{assemble, Pattern};
    use isph::sph::neighbourhood::Neighbourhood;

    fn configuration() -> (Neighbourhood, Vec<isph::boundary::conditions::Boundary>) {
        let s = solver(160);
        let m = &s.model;
        let c = Neighbourhood::new(
            s.particles.pos.clone(),
            &m.domain,
            &m.boundaries,
            &m.images,
            &m.kernel,
            s.particles.volume,
        );
        (c, m.boundaries.clone())
    }

    /// The pressure matrix at N = 160 with its pinned entry.
    fn pinned_pressure_matrix() -> isph::linalg::csr::Csr {
        let (c, b) = configuration();
        let vals = c.phi_values(&b);
        let mut m = assemble(&c.list, &c.images, &vals, 0.0, 2.0).matrix;
        isph::time::compatibility::pin_row(&mut m, 0);
        m
    }

    #[divan::bench(sample_count = 5)]
    fn neighbours_n160(bencher: Bencher) {
        let s = solver(160);
        let m = &s.model;
        bencher.bench_local(|| {
            Neighbourhood::new(
                s.particles.pos.clone(),
                &m.domain,
                &m.boundaries,
                &m.images,
                &m.kernel,
                s.particles.volume,
            )
        });
    }

    #[divan::bench(sample_count = 5)]
    fn pattern_n160(bencher: Bencher) {
        let (c, _) = configuration();
        bencher.bench_local(|| Pattern::new(&c.list, &c.images));
    }

    #[divan::bench(sample_count = 5)]
    fn assemble_pressure_n160(bencher: Bencher) {
        let (c, b) = configuration();
        let vals = c.phi_values(&b);
        let pattern = Pattern::new(&c.list, &c.images);
        bencher.bench_local(|| pattern.assemble(&c.list, &vals, 0.0, 2.0, None));
    }

    /// One pressure solve from a zero guess (IC(0)-PCG to 1e-10).
    #[divan::bench(sample_count = 5)]
    fn pcg_pressure_n160(bencher: Bencher) {
        let m = pinned_pressure_matrix();
        let pre = Ic0::new(&m).unwrap();
        let rhs: Vec<f64> = (0..m.n())
            .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mean = rhs.iter().sum::<f64>() / rhs.len() as f64;
        let rhs: Vec<f64> = rhs.iter().map(|r| r - mean).collect();
        let params = isph::linalg::solve::SolveParams {
            tolerance: 1e-10,
            max_iterations: 5000,
        };
        bencher.bench_local(|| {
            let mut x = vec![0.0; m.n()];
            isph::linalg::pcg::solve(&m, |r, z| pre.apply(r, z), &rhs, &mut x, params).unwrap()
        });
    }

    #[divan::bench(sample_count = 5)]
    fn ic0_pressure_n160(bencher: Bencher) {
        let m = pinned_pressure_matrix();
        bencher.bench_local(|| Ic0::new(&m).unwrap());
    }
}

fn main() {
    divan::main();
    println!("\ntime split over 5 steps (seconds, share):");
    for n in SIZES {
        let mut s = solver(n);
        for _ in 0..5 {
            s.step().expect("step");
        }
        let t = s.timings;
        let total = t.total();
        let parts = [
            ("neighbours", t.neighbours),
            ("assembly", t.assembly),
            ("viscous", t.viscous_solve),
            ("pressure", t.pressure_solve),
            ("position", t.position_update),
        ];
        let line: Vec<String> = parts
            .iter()
            .map(|(k, v)| format!("{k} {v:.3} ({:.0}%)", 100.0 * v / total))
            .collect();
        println!(
            "N={n:4} particles={:6}: {:.0} particle-steps/s; {}",
            s.particles.len(),
            5.0 * s.particles.len() as f64 / total,
            line.join(", ")
        );
    }
}
