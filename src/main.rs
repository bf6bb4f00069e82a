//! The `isph` command line: a thin layer over the library.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "isph",
    version,
    about = "Second-order implicit projection SPH for incompressible flow"
)]
struct Cli {
    /// More log output (-v: per-step info).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file to its final time.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key, e.g. --set resolution.n=80 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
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
        .with_writer(std::io::stderr)
        .init();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.chain().any(|c| {
                c.downcast_ref::<isph::Error>()
                    .is_some_and(|e| e.is_input_error())
            });
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

fn execute(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run { case, out, set } => {
            let cfg = isph::config::CaseConfig::load(&case, &set)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&cfg.name));
            let opts = isph::run::RunOptions {
                out: Some(out.clone()),
                progress: std::io::stderr().is_terminal(),
            };
            tracing::info!(case = %case.display(), n = cfg.n, k = cfg.k, "starting");
            let s = isph::run::run(&cfg, &opts)
                .with_context(|| format!("running {}", case.display()))?;
            println!(
                "{}: {} {} N={} k={} particles={} steps={} rms_error_u={:.3e} max_error_u={:.3e} max|v|={:.1e} \
                 cg(visc/pres)={:.1}/{:.1} outer={:.2} wall={:.2}s -> {}",
                s.case, format!("{:?}", s.scheme).to_lowercase(), format!("{:?}", s.motion).to_lowercase(), s.n, s.k,
                s.n_particles, s.n_steps, s.rms_error_u, s.max_error_u, s.max_abs_v, s.mean_cg_iterations_viscous,
                s.mean_cg_iterations_pressure, s.mean_position_iterations, s.wall_seconds, out.display()
            );
            Ok(())
        }
    }
}
