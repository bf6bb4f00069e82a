//! The `isph` command line: a thin layer over the library. Here are its arguments and the
//! dispatch; each command is a module of `cli/`.

mod cli;

use clap::{Parser, Subcommand};
use cli::study_args::StudyKind;
use isph::io::console::{warn_line, Console};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

const EXIT_CODES: &str = "Exit codes:\n  \
    0  the run (or study) finished\n  \
    1  the run diverged or failed (the message names the step and the quantity)\n  \
    2  bad input: case file, --set or another flag (the message names the file or flag and key)\n\
    A closed standard output (a pipe into `head`) ends the printing, not the command.";

const RUN_HELP: &str = "Examples:\n  \
    isph run cases/poiseuille.toml\n  \
    isph run cases/taylor_green.toml --out out/tg --set resolution.n=100 --set time.scheme=pmii\n  \
    isph run cases/poiseuille.toml --out out/p --restart out/p/checkpoint.json\n\n\
    Output files (in --out): summary.json (settings, errors, iterations, timings), errors.csv\n\
    (errors per step, with an exact solution), steps.csv (every step), profile.csv (x,y,u,u_exact\n\
    at the end), <name>.pvd + <name>_<step>.vtu (ParaView), checkpoint.json (restart state);\n\
    walls.csv, probe_<name>.csv, surface.csv where the case has them. Every file and column,\n\
    under one name per quantity: docs/outputs.md.\n\n\
    Every case key is described in docs/cases.md.\n\n\
    Exit codes:\n  \
    0  the run finished\n  \
    1  the run diverged or failed (the message names the step and the quantity)\n  \
    2  bad input: case file, --set or another flag (the message names the file or flag and key)\n\
    A closed standard output (a pipe into `head`) ends the printing, not the command.";

#[derive(Parser)]
#[command(after_help = EXIT_CODES)]
#[command(
    name = "isph",
    version,
    about = "Second-order implicit projection SPH for incompressible flow"
)]
struct Cli {
    /// More log output on stderr: -v one line per step (iterations, divergence), -vv solver
    /// details. The progress bar is drawn only without -v, on a terminal.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file to its final time.
    #[command(after_help = RUN_HELP)]
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key, e.g. --set resolution.n=80 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Continue from a checkpoint.json written by an earlier run of the same case.
        #[arg(long, value_name = "FILE")]
        restart: Option<PathBuf>,
    },
    /// Compare cavity runs (cases/cavity.toml) with Ghia, Ghia & Shin (1982): the largest
    /// deviation on each centre-line, cavity_u.png and cavity_v.png.
    #[command(after_help = "Example:\n  \
        isph validate-cavity out/cavity50 out/cavity100 --out docs/walls")]
    ValidateCavity {
        /// Run folders (each with its probe_*.csv), labelled by their folder name.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Where the PNGs go.
        #[arg(long)]
        out: PathBuf,
        /// The Reynolds number of Ghia's table to compare with: 100 or 1000.
        #[arg(long, default_value_t = 100)]
        re: u32,
    },
    /// Compare dam-break runs (cases/dam_break.toml) with Martin & Moyce (1952) and Koshizuka &
    /// Oka (1996): the surge front Z(T) at each measured T in [0.8, 3] the run reached, its
    /// deviation, the front speed dZ/dT over 1.5 <= T <= 2.9 against Martin & Moyce's 1.29, the
    /// start offset dT fitted to each data set over 0.85 <= T <= 2.9 with the shifted front's
    /// deviations, and dam_break_front.png.
    #[command(after_help = "Example:\n  \
        isph validate-dam-break out/dam20 out/dam40 --out docs/free_surface")]
    ValidateDamBreak {
        /// Run folders (each with its steps.csv and summary.json), labelled by folder name.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Where the PNG goes.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare runs of flow past a cylinder (cases/dfg_2d1.toml; Re = 20 or 100) with the DFG
    /// benchmark's intervals (Schäfer & Turek 1996, validation/cylinder/): 2D-1's cD, cL, La and
    /// dp from the final state, 2D-2's cD_max, cL_max, St and dp from the last period of the
    /// lift in walls.csv; cylinder_drag.png and cylinder_lift.png of the histories.
    #[command(after_help = "Example:\n  \
        isph run cases/dfg_2d1.toml --out out/dfg\n  \
        isph validate-cylinder out/dfg --out out/dfg-check")]
    ValidateCylinder {
        /// Run folders (walls.csv, probe_*.csv, summary.json or checkpoint.json).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Where the PNGs go.
        #[arg(long)]
        out: PathBuf,
        /// `2d-1` or `2d-2` (default: from each run's Reynolds number, 20 or 100).
        #[arg(long, value_parser = ["2d-1", "2d-2"])]
        benchmark: Option<String>,
    },
    /// The matrices of a case's first step (viscous x component and pressure) as Matrix Market
    /// files, each solved with IC(0), AMG and the direct Cholesky from b = A x_true: solves.json
    /// (setup and solve times, iterations; for direct the fill nnz(L)/nnz(A) as complexity). scripts/pyamg_compare.py solves the same files with pyamg.
    #[command(after_help = "Example:\n  \
        isph matrices cases/poiseuille.toml --set resolution.n=448 --out out/matrices")]
    Matrices {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Override a case key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Relative residual of the solves.
        #[arg(long, default_value_t = 1e-10)]
        tolerance: f64,
    },
    /// The scaling benchmark: a few steps of the Poiseuille half channel per particle count,
    /// preconditioner and thread count, each its own process; bench.md and bench.json with
    /// s/step, its split by phase, iterations and peak memory.
    #[command(after_help = "Examples:\n  \
        isph bench --out out/bench\n  \
        isph bench --n 448 --preconditioners amg --threads 1,2 --out out/threads\n  \
        isph bench --n 40 --preconditioners auto --steps 100 --repeat 5 --out out/seed   (the seed's case)\n  \
        isph bench --n 448,1414 --preconditioners amg --set solver.amg_transfers='\"formed\"' --set particles.neighbour_skin=0 --out out/lean")]
    Bench {
        /// Output folder (one run folder per configuration inside).
        #[arg(long)]
        out: PathBuf,
        /// The case file (the half channel by default).
        #[arg(long, default_value = "cases/poiseuille.toml")]
        case: PathBuf,
        /// Resolutions N (N^2 / 2 particles): about 1e4, 1e5 and 1e6 particles by default.
        #[arg(long, default_value = "142,448,1414")]
        n: String,
        /// Preconditioners, comma-separated (auto, ic0, mic0, amg).
        #[arg(long, default_value = "ic0,amg")]
        preconditioners: String,
        /// Thread counts, comma-separated (0: all cores).
        #[arg(long, default_value = "0")]
        threads: String,
        /// MPI rank counts, comma-separated: above 1 a run is `mpirun -np R isph run` (a build
        /// with the feature `mpi`; fixed or ALE particles).
        #[arg(long, default_value = "1")]
        ranks: String,
        /// Steps per configuration.
        #[arg(long, default_value_t = 3)]
        steps: usize,
        /// Runs per configuration; the row with the median s/step is reported.
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Override a case key in every run (repeatable; the benchmark's own keys, resolution,
        /// steps, preconditioner and threads, come from its other options).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The error study of METHOD.md §10 on a case with an exact solution.
    #[command(after_help = "Examples:\n  \
        isph study k-scan cases/poiseuille.toml --k 1.0:3.0:0.02 --n 10,20,40,80 --out DIR\n  \
        isph study convergence cases/poiseuille.toml --k 1.2,1.52,2.0 --n 10,20,40,80,160 --out DIR\n  \
        isph study convergence cases/taylor_green.toml --k 2.0 --n 25,50,100 --metric pressure --set time.t_end=0.1\n  \
        (add --scheme pmiii,pmii, --motion lagrangian,frozen, --set KEY=VALUE as needed)\n\n\
        Output files (in --out): kscan.csv + kscan.png, or convergence.csv + convergence.png +\n\
        order.png.\n\n\
        Exit codes: 0 done (runs that diverge are recorded with empty error fields, n/a on the\n\
        console, and a warning), 1 every run failed, 2 bad input.")]
    Study {
        #[command(subcommand)]
        kind: StudyKind,
    },
}

/// glibc's `mallopt` parameters (`malloc.h`).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod heap_policy {
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_MAX: i32 = -4;
    const M_ARENA_MAX: i32 = -8;

    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }

    /// Keeps large blocks in the heap, and freed memory in the process, so that the arrays of
    /// each configuration (lists, matrices, hierarchies: hundreds of MB at 1e6 particles)
    /// reuse the pages of the last one. glibc serves blocks above its mmap threshold (at most
    /// 32 MB) by fresh mappings, zero-filled page by page on first touch and unmapped on
    /// free: at 1e6 particles that made the assembly 3.5 times slower (docs/scale.md).
    ///
    /// One arena for all threads: with one per thread (glibc's default) a block freed by the
    /// arena of one rayon worker was not reused by the next large array another worker asked
    /// for, and the process held 30 MB (11%) more at its peak at 1e5 particles (`isph bench`,
    /// docs/scale.md "A lean step"). The parallel loops allocate per chunk of rows, not per row,
    /// so the one lock is rarely contended.
    pub fn keep_large_blocks() {
        // SAFETY: mallopt only sets allocator parameters; called before any thread starts.
        unsafe {
            mallopt(M_MMAP_MAX, 0);
            mallopt(M_TRIM_THRESHOLD, i32::MAX);
            mallopt(M_ARENA_MAX, 1);
        }
    }
}

fn main() -> ExitCode {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    heap_policy::keep_large_blocks();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    init_tracing(cli.verbose);
    let progress = cli.verbose == 0 && std::io::stderr().is_terminal();
    match execute(cli.command, progress) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            warn_line(format_args!("error: {e:#}"));
            let input = e.chain().any(|c| {
                c.downcast_ref::<isph::Error>()
                    .is_some_and(|e| e.is_input_error())
            });
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

/// Log lines on standard error: warnings, with -v one line per step, with -vv solver details.
fn init_tracing(verbose: u8) {
    let level = match verbose {
        0 => tracing::Level::WARN,
        1 => tracing::Level::INFO,
        _ => tracing::Level::DEBUG,
    };
    tracing_subscriber::fmt()
        .with_max_level(level)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .init();
}

fn execute(command: Command, progress: bool) -> anyhow::Result<()> {
    let mut console = Console::stdout();
    let stdout = &mut console;
    match command {
        Command::Run {
            case,
            out,
            set,
            restart,
        } => cli::run::run(&case, out, &set, restart, progress, stdout),
        Command::Study { kind } => cli::study::study(kind, progress, stdout),
        Command::ValidateCavity { runs, out: dir, re } => {
            cli::validate::validate_cavity(&runs, &dir, re, stdout)
        }
        Command::ValidateCylinder {
            runs,
            out: dir,
            benchmark,
        } => cli::validate::validate_cylinder(&runs, &dir, benchmark.as_deref(), stdout),
        Command::ValidateDamBreak { runs, out: dir } => {
            cli::validate::validate_dam_break(&runs, &dir, stdout)
        }
        Command::Bench {
            out: dir,
            case,
            n,
            preconditioners,
            threads,
            ranks,
            steps,
            repeat,
            set,
        } => {
            let configs = cli::bench::Configs {
                n: &n,
                preconditioners: &preconditioners,
                threads: &threads,
                ranks: &ranks,
                sets: &set,
            };
            cli::bench::bench(&dir, &case, configs, [steps, repeat], stdout)
        }
        Command::Matrices {
            case,
            out: dir,
            set,
            tolerance,
        } => cli::matrices::matrices(&case, &dir, &set, tolerance, stdout),
    }
}
