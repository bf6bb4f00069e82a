//! Bytes allocated per particle-step of the moving-particle cases (issue 24 item 2): a
//! counting global allocator around the system one, a few steps after a start-up transient.
//!
//! `cargo bench --bench alloc` prints, per case, the bytes and allocations per particle-step
//! and the time split of the measured steps.

use isph::case::settings::CaseSettings;
use isph::case::setup::setup;
use isph::time::step::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// The system allocator, counting the bytes and calls of every allocation (a reallocation
/// counts its new size).
struct Counting;

static BYTES: AtomicU64 = AtomicU64::new(0);
static CALLS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        BYTES.fetch_add(layout.size() as u64, Relaxed);
        CALLS.fetch_add(1, Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        BYTES.fetch_add(layout.size() as u64, Relaxed);
        CALLS.fetch_add(1, Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        BYTES.fetch_add(new_size as u64, Relaxed);
        CALLS.fetch_add(1, Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The cases measured: (label, case file, overrides).
const CASES: [(&str, &str, &[&str]); 4] = [
    ("poiseuille N=40", "poiseuille.toml", &[]),
    ("taylor_green N=50", "taylor_green.toml", &[]),
    (
        "taylor_green N=50 ale",
        "taylor_green.toml",
        &["particles.motion=ale"],
    ),
    ("cavity N=40", "cavity.toml", &["resolution.n=40"]),
];

/// Steps measured after two start-up steps.
const STEPS: usize = 10;

fn main() {
    // one thread: the counts of the one-thread runs of docs/scale.md
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .expect("the first pool");
    println!("| case | particles | bytes / particle-step | allocations / particle-step | s/step |");
    println!("|---|---|---|---|---|");
    for (label, file, overrides) in CASES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cases")
            .join(file);
        let set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let cfg = CaseSettings::load(&path, &set).expect("shipped case");
        let s = setup(&cfg);
        let mut sim = Simulation::new(s.model, s.particles);
        for _ in 0..2 {
            sim.step().expect("step");
        }
        sim.timings = Default::default();
        let (b0, c0) = (BYTES.load(Relaxed), CALLS.load(Relaxed));
        for _ in 0..STEPS {
            sim.step().expect("step");
        }
        let (bytes, calls) = (BYTES.load(Relaxed) - b0, CALLS.load(Relaxed) - c0);
        let per = (STEPS * sim.particles.len()) as f64;
        println!(
            "| {label} | {} | {:.0} | {:.2} | {:.4} |",
            sim.particles.len(),
            bytes as f64 / per,
            calls as f64 / per,
            sim.timings.total() / STEPS as f64
        );
    }
}
