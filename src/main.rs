//! The `isph` command line: a thin layer over the library.

use anyhow::Context;
use clap::{Parser, Subcommand};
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
    (errors per step, with an exact solution), profile.csv (x,y,u,u_exact at the end),\n\
    <name>.pvd + <name>_<step>.vtu (ParaView), checkpoint.json (restart state).\n\n\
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
    /// deviation, and dam_break_front.png.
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
        isph bench --n 448 --preconditioners amg --threads 1,2 --out out/threads")]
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
        /// Preconditioners, comma-separated (ic0, mic0, amg).
        #[arg(long, default_value = "ic0,amg")]
        preconditioners: String,
        /// Thread counts, comma-separated (0: all cores).
        #[arg(long, default_value = "0")]
        threads: String,
        /// Steps per configuration.
        #[arg(long, default_value_t = 3)]
        steps: usize,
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

/// Options shared by both studies.
#[derive(clap::Args)]
struct StudyCommon {
    /// The case file (TOML); it must have an exact solution.
    case: PathBuf,
    /// Output folder (default: out/<study>-<case name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a case key, as in `isph run` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Projection schemes, comma-separated: pmiii,pmii (default: the case's).
    #[arg(long)]
    scheme: Option<String>,
    /// Particle motions, comma-separated: lagrangian,frozen (default: the case's).
    #[arg(long)]
    motion: Option<String>,
    /// The error measured: velocity (RMS of |u - u_exact|) or pressure (means removed).
    #[arg(long, default_value = "velocity")]
    metric: String,
}

#[derive(Subcommand)]
enum StudyKind {
    /// Error against k = h/dx for several N: kscan.csv, kscan.png, minima printed per N.
    KScan {
        #[command(flatten)]
        common: StudyCommon,
        /// k values: START:STOP:STEP (inclusive) or a comma list.
        #[arg(long, default_value = "1.0:3.0:0.02")]
        k: String,
        /// Resolutions N, comma-separated.
        #[arg(long, default_value = "10,20,40")]
        n: String,
    },
    /// Error and observed order against dx for several k: convergence.csv, convergence.png, order.png.
    Convergence {
        #[command(flatten)]
        common: StudyCommon,
        /// k values: a comma list (or START:STOP:STEP).
        #[arg(long, default_value = "1.2,1.52,2.0")]
        k: String,
        /// Resolutions N, comma-separated, coarse to fine.
        #[arg(long, default_value = "10,20,40,80,160")]
        n: String,
    },
}

fn main() -> ExitCode {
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
    let level = match cli.verbose {
        0 => tracing::Level::WARN,
        1 => tracing::Level::INFO,
        _ => tracing::Level::DEBUG,
    };
    tracing_subscriber::fmt()
        .with_max_level(level)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .init();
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

fn execute(command: Command, progress: bool) -> anyhow::Result<()> {
    let mut console = Console::stdout();
    let stdout = &mut console;
    match command {
        Command::Run {
            case,
            out,
            set,
            restart,
        } => {
            let cfg = isph::case::settings::CaseSettings::load(&case, &set)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&cfg.name));
            make_output_dir(&dir)?;
            let opts = isph::run::RunOptions {
                out: Some(dir.clone()),
                progress,
                restart,
            };
            tracing::info!(case = %case.display(), n = cfg.n, k = cfg.k, "starting");
            let s = isph::run::run(&cfg, &opts)
                .with_context(|| format!("running {}", case.display()))?;
            let (vel, pres) = (s.velocity_error, s.pressure_error);
            stdout.line(format_args!(
                "{}: {} {} N={} k={} particles={} steps={} velocity_rms={} (relative {}) \
                 pressure_rms={} max|div u|={:.1e} cg(visc/pres)={:.1}/{:.1} outer={:.2} \
                 wall={:.2}s -> {}",
                s.case,
                format!("{:?}", s.scheme).to_lowercase(),
                format!("{:?}", s.motion).to_lowercase(),
                s.n,
                s.k,
                s.n_particles,
                s.n_steps,
                sci(vel.map(|e| e.rms)),
                sci(vel.and_then(|e| e.rms_relative)),
                sci(pres.map(|e| e.rms)),
                s.max_divergence,
                s.mean_cg_iterations_viscous,
                s.mean_cg_iterations_pressure,
                s.mean_position_iterations,
                s.wall_seconds,
                dir.display()
            ))?;
            Ok(())
        }
        Command::Study { kind } => study(kind, progress, stdout),
        Command::ValidateCavity { runs, out: dir, re } => validate_cavity(&runs, &dir, re, stdout),
        Command::ValidateDamBreak { runs, out: dir } => validate_dam_break(&runs, &dir, stdout),
        Command::Bench {
            out: dir,
            case,
            n,
            preconditioners,
            threads,
            steps,
        } => bench(&dir, &case, &n, &preconditioners, &threads, steps, stdout),
        Command::Matrices {
            case,
            out: dir,
            set,
            tolerance,
        } => matrices(&case, &dir, &set, tolerance, stdout),
    }
}

fn bench(
    out: &std::path::Path,
    case: &std::path::Path,
    n: &str,
    preconditioners: &str,
    threads: &str,
    steps: usize,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::bench::{exponent, measure, table, BenchConfig};
    use isph::study::jobs::{parse_list, parse_n};
    let ns = parse_n(n)?;
    let pres: Vec<String> = parse_list("--preconditioners", preconditioners)?;
    if let Some(p) = pres
        .iter()
        .find(|p| !["ic0", "mic0", "amg"].contains(&p.as_str()))
    {
        return Err(isph::Error::Argument {
            flag: format!("--preconditioners {preconditioners}"),
            message: format!("`{p}` is not one of ic0, mic0, amg"),
        }
        .into());
    }
    let threads: Vec<usize> = parse_list("--threads", threads)?;
    if steps == 0 {
        return Err(isph::Error::Argument {
            flag: "--steps 0".into(),
            message: "at least one step".into(),
        }
        .into());
    }
    isph::case::settings::CaseSettings::load(case, &[])?;
    check_resolutions(case, n, &ns)?;
    let _lock = isph::io::run_folder::RunFolder::lock(out)?;
    let exe = std::env::current_exe().context("locating the isph executable")?;
    let mut rows = Vec::new();
    for &t in &threads {
        for p in &pres {
            for &n in &ns {
                let config = BenchConfig {
                    n,
                    preconditioner: p.clone(),
                    threads: t,
                };
                let row = measure(&exe, case, &config, steps, out)?;
                warn_line(format_args!(
                    "N = {n} {p} threads {}: {:.3} s/step",
                    row.threads, row.s_per_step
                ));
                rows.push(row);
            }
        }
    }
    let mut text = table(&rows);
    for w in rows.windows(2) {
        if w[0].preconditioner == w[1].preconditioner && w[0].threads == w[1].threads {
            text.push_str(&format!(
                "\n{} threads {}: cost ~ N^{:.2} from {} to {} particles",
                w[0].preconditioner,
                w[0].threads,
                exponent(&w[0], &w[1]),
                w[0].particles,
                w[1].particles
            ));
        }
    }
    console.line(&text)?;
    isph::io::output::write_atomic(&out.join("bench.md"), text.as_bytes())?;
    let json = serde_json::to_string_pretty(&rows)?;
    isph::io::output::write_atomic(&out.join("bench.json"), json.as_bytes())?;
    Ok(())
}

/// Every `--n` value is a valid `resolution.n` of `case`; errors name `--n` (not the
/// `--set resolution.n` each benchmark run is given).
fn check_resolutions(case: &std::path::Path, text: &str, ns: &[usize]) -> anyhow::Result<()> {
    for &n in ns {
        let set = [format!("resolution.n={n}")];
        if let Err(e) = isph::case::settings::CaseSettings::load(case, &set) {
            let message = match e {
                isph::Error::Config {
                    source_name,
                    key,
                    message,
                } if source_name == "--set" && key == "resolution.n" => message,
                e => e.to_string(),
            };
            return Err(isph::Error::Argument {
                flag: format!("--n {text}"),
                message: format!("N = {n}: {message}"),
            }
            .into());
        }
    }
    Ok(())
}

fn matrices(
    case: &std::path::Path,
    out: &std::path::Path,
    set: &[String],
    tolerance: f64,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::linalg::krylov::Preconditioner;
    use isph::study::solvers::{first_systems, trial};
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(isph::Error::Argument {
            flag: "--tolerance".into(),
            message: format!("must be in (0, 1), got {tolerance}"),
        }
        .into());
    }
    let cfg = isph::case::settings::CaseSettings::load(case, set)?;
    // the folder a live run writes is not ours to write into
    let _lock = isph::io::run_folder::RunFolder::lock(out)?;
    let s = isph::case::setup::setup(&cfg);
    let mut report = serde_json::Map::new();
    for sys in first_systems(&s.model, &s.particles) {
        let path = out.join(format!("{}.mtx", sys.name));
        let text = isph::io::matrix_market::matrix_market(&sys.matrix);
        isph::io::output::write_atomic(&path, text.as_bytes())?;
        let mut trials = Vec::new();
        for kind in [
            Preconditioner::Ic0,
            Preconditioner::Amg,
            Preconditioner::Direct,
        ] {
            let t = trial(&sys.matrix, kind, tolerance)?;
            console.line(format_args!(
                "{} n={} nnz={} {:?}: {} its, setup {:.3} s, solve {:.3} s, levels {}, complexity {:.2}",
                sys.name,
                sys.matrix.n(),
                sys.matrix.nnz(),
                kind,
                t.iterations,
                t.setup_s,
                t.solve_s,
                t.levels,
                t.operator_complexity
            ))?;
            trials.push(serde_json::to_value(t)?);
        }
        report.insert(sys.name.to_string(), trials.into());
    }
    let json = serde_json::to_string_pretty(&report)?;
    isph::io::output::write_atomic(&out.join("solves.json"), json.as_bytes())?;
    Ok(())
}

/// A number on the console (`1.234e-5`); a missing one is `n/a` (an empty field in CSV files,
/// `null` in JSON).
fn sci(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.3e}"),
        _ => "n/a".into(),
    }
}

/// A run's name in the validation tables and plots: its folder's name.
fn run_label(dir: &std::path::Path) -> String {
    dir.file_name()
        .map_or("run".into(), |n| n.to_string_lossy().to_string())
}

fn validate_cavity(
    runs: &[PathBuf],
    out: &std::path::Path,
    re: u32,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::ghia::{compare, plot};
    make_output_dir(out)?;
    let mut all = Vec::new();
    console.line("run | step | max |u - Ghia| on x = 0.5 | max |v - Ghia| on y = 0.5")?;
    for dir in runs {
        let c = compare(dir, re)?;
        let label = run_label(dir);
        let [du, dv] = c.max_deviation;
        console.line(format_args!("{label} | {} | {du:.4} | {dv:.4}", c.step))?;
        all.push((label, c));
    }
    plot(out, &all)?;
    console.line(format_args!(
        "wrote {}/cavity_u.png and cavity_v.png",
        out.display()
    ))?;
    Ok(())
}

fn validate_dam_break(
    runs: &[PathBuf],
    out: &std::path::Path,
    console: &mut Console,
) -> anyhow::Result<()> {
    use isph::study::dam_break::{compare, plot};
    make_output_dir(out)?;
    let mut all = Vec::new();
    console.line("run | T reached | source | T | Z measured | Z run | deviation")?;
    for dir in runs {
        let c = compare(dir)?;
        let label = run_label(dir);
        for p in &c.points {
            console.line(format_args!(
                "{label} | {:.3} | {} | {:.3} | {:.3} | {:.3} | {:+.1}%",
                c.t_reached,
                p.source,
                p.t,
                p.measured,
                p.computed,
                100.0 * p.deviation()
            ))?;
        }
        all.push((label, c));
    }
    plot(out, &all)?;
    console.line(format_args!("wrote {}/dam_break_front.png", out.display()))?;
    Ok(())
}

/// Creates the output folder up front: a path that cannot be one is bad input (exit code 2).
fn make_output_dir(out: &std::path::Path) -> Result<(), isph::Error> {
    std::fs::create_dir_all(out).map_err(|e| isph::Error::Argument {
        flag: format!("--out {}", out.display()),
        message: format!("cannot create the output folder: {e}"),
    })
}

fn study(kind: StudyKind, progress: bool, console: &mut Console) -> anyhow::Result<()> {
    use isph::study::jobs::{
        distinct, parse_k, parse_list, parse_n, prepare, require_metric, run_all, Job, Metric,
    };
    let (name, common, k, n) = match kind {
        StudyKind::KScan { common, k, n } => ("kscan", common, k, n),
        StudyKind::Convergence { common, k, n } => ("convergence", common, k, n),
    };
    let metric = Metric::parse(&common.metric)?;
    let ks = parse_k(&k)?;
    let ns = parse_n(&n)?;
    let base = isph::case::settings::CaseSettings::load(&common.case, &common.set)?;
    let lower = |s: String| s.to_lowercase();
    let schemes: Vec<String> = match &common.scheme {
        Some(s) => {
            parse_list("--scheme", s).and_then(|v| distinct("--scheme", s, &v).map(|_| v))?
        }
        None => vec![lower(format!("{:?}", base.scheme))],
    };
    let motions: Vec<String> = match &common.motion {
        Some(s) => {
            parse_list("--motion", s).and_then(|v| distinct("--motion", s, &v).map(|_| v))?
        }
        None => vec![lower(format!("{:?}", base.motion))],
    };
    let jobs = Job::grid(&schemes, &motions, &ns, &ks)?;
    let prepared = prepare(&common.case, &common.set, &jobs)?;
    if let Some((_, cfg)) = prepared.first() {
        require_metric(&common.case, cfg, metric)?;
    }
    let out = common
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{name}-{}", base.name)));
    make_output_dir(&out)?;
    let start = std::time::Instant::now();
    let bar = progress.then(|| indicatif::ProgressBar::new(jobs.len() as u64));
    let points = run_all(prepared, metric, || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for p in points.iter().filter(|p| p.failure.is_some()) {
        let j = &p.job;
        let why = p.failure.as_deref().unwrap_or_default();
        warn_line(format_args!(
            "warning: run {} {} N={} k={} failed: {why}",
            j.scheme, j.motion, j.n, j.k
        ));
    }
    let lines = if name == "kscan" {
        isph::study::report::kscan(&out, &points, metric)?
    } else {
        isph::study::report::convergence(&out, &points, metric)?
    };
    for l in lines {
        console.line(l)?;
    }
    console.line(format_args!(
        "{} runs in {:.1} s -> {}",
        points.len(),
        start.elapsed().as_secs_f64(),
        out.display()
    ))?;
    Ok(())
}
