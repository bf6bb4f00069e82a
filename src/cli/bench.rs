//! `isph bench`: the scaling benchmark, one `isph run` process per configuration.

use anyhow::Context;
use isph::case::settings::CaseSettings;
use isph::io::console::{warn_line, Console};
use isph::io::output::write_atomic;
use isph::study::bench::{exponent, measure, significant, table, BenchConfig, BenchRow};
use isph::study::jobs::{parse_list, parse_n};
use std::path::Path;

/// The `--n`, `--preconditioners` and `--threads` lists as given.
pub struct Configs<'a> {
    /// `--n`.
    pub n: &'a str,
    /// `--preconditioners`.
    pub preconditioners: &'a str,
    /// `--threads`.
    pub threads: &'a str,
    /// `--ranks`.
    pub ranks: &'a str,
    /// `--set KEY=VALUE`, in every run.
    pub sets: &'a [String],
}

/// Runs every (threads, ranks, preconditioner, N) configuration of `case` for `steps` steps, `repeat`
/// times each (the median run reported), into `out`; writes bench.md and bench.json and prints
/// the table.
pub fn bench(
    out: &Path,
    case: &Path,
    configs: Configs,
    [steps, repeat]: [usize; 2],
    console: &mut Console,
) -> anyhow::Result<()> {
    let ns = parse_n(configs.n)?;
    let pres = parse_preconditioners(configs.preconditioners)?;
    let threads: Vec<usize> = parse_list("--threads", configs.threads)?;
    let ranks: Vec<usize> = parse_list("--ranks", configs.ranks)?;
    let problem = match ranks.iter().find(|&&r| r == 0 || r > 1) {
        Some(0) => Some("0: at least one rank".to_string()),
        Some(r) if !cfg!(feature = "mpi") => Some(format!(
            "{r} ranks need a build with the feature mpi (cargo build --release --features mpi)"
        )),
        _ => None,
    };
    if let Some(message) = problem {
        return Err(isph::Error::Argument {
            flag: format!("--ranks {}", configs.ranks),
            message,
        }
        .into());
    }
    for (flag, value) in [("--steps", steps), ("--repeat", repeat)] {
        if value == 0 {
            return Err(isph::Error::Argument {
                flag: format!("{flag} 0"),
                message: "at least one".into(),
            }
            .into());
        }
    }
    CaseSettings::load(case, configs.sets)?;
    check_resolutions(case, configs.n, &ns, configs.sets)?;
    let _lock = isph::io::run_folder::RunFolder::lock(out)?;
    let exe = std::env::current_exe().context("locating the isph executable")?;
    let runs = [steps, repeat];
    let lists = Lists {
        ns: &ns,
        pres: &pres,
        threads: &threads,
        ranks: &ranks,
        sets: configs.sets,
    };
    let rows = run_configurations(&exe, case, lists, runs, out)?;
    write_report(out, &rows, console)
}

/// The checked lists of the configurations.
struct Lists<'a> {
    ns: &'a [usize],
    pres: &'a [String],
    threads: &'a [usize],
    ranks: &'a [usize],
    sets: &'a [String],
}

/// Measures every (threads, ranks, preconditioner, N) configuration, in that nesting order, `repeat`
/// times each (runs interleaved with nothing else: one after the other), with a line on
/// standard error after each run; the row of the run with the median s/step is kept.
fn run_configurations(
    exe: &Path,
    case: &Path,
    lists: Lists,
    [steps, repeat]: [usize; 2],
    out: &Path,
) -> anyhow::Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    for &t in lists.threads {
        for &r in lists.ranks {
            for p in lists.pres {
                for &n in lists.ns {
                    let config = BenchConfig {
                        n,
                        preconditioner: p.clone(),
                        threads: t,
                        ranks: r,
                        sets: lists.sets.to_vec(),
                    };
                    rows.push(median_run(exe, case, &config, [steps, repeat], out)?);
                }
            }
        }
    }
    Ok(rows)
}

/// `repeat` runs of `config`, a line on standard error after each; the run with the median
/// s/step.
fn median_run(
    exe: &Path,
    case: &Path,
    config: &BenchConfig,
    [steps, repeat]: [usize; 2],
    out: &Path,
) -> anyhow::Result<BenchRow> {
    let mut runs = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let row = measure(exe, case, config, steps, out)?;
        warn_line(format_args!(
            "N = {} {} threads {} ranks {}: {} s/step",
            config.n,
            config.preconditioner,
            row.threads,
            config.ranks,
            significant(row.s_per_step)
        ));
        runs.push(row);
    }
    runs.sort_by(|a, b| a.s_per_step.total_cmp(&b.s_per_step));
    Ok(runs.swap_remove(repeat / 2))
}

/// `--preconditioners`: a comma list of auto, ic0, mic0, amg.
fn parse_preconditioners(text: &str) -> anyhow::Result<Vec<String>> {
    let pres: Vec<String> = parse_list("--preconditioners", text)?;
    if let Some(p) = pres
        .iter()
        .find(|p| !["auto", "ic0", "mic0", "amg"].contains(&p.as_str()))
    {
        return Err(isph::Error::Argument {
            flag: format!("--preconditioners {text}"),
            message: format!("`{p}` is not one of auto, ic0, mic0, amg"),
        }
        .into());
    }
    Ok(pres)
}

/// Prints the table of `rows` with the cost exponents between successive N, and writes it
/// (bench.md) and the rows (bench.json) into `out`.
fn write_report(out: &Path, rows: &[BenchRow], console: &mut Console) -> anyhow::Result<()> {
    let mut text = table(rows);
    for w in rows.windows(2) {
        let same = (w[0].preconditioner == w[1].preconditioner)
            && (w[0].threads, w[0].ranks) == (w[1].threads, w[1].ranks);
        if same && w[0].n_particles != w[1].n_particles {
            text.push_str(&format!(
                "\n{} threads {}: cost ~ N^{:.2} from {} to {} particles",
                w[0].preconditioner,
                w[0].threads,
                exponent(&w[0], &w[1]),
                w[0].n_particles,
                w[1].n_particles
            ));
        }
    }
    console.line(&text)?;
    write_atomic(&out.join("bench.md"), text.as_bytes())?;
    let json = serde_json::to_string_pretty(&rows)?;
    write_atomic(&out.join("bench.json"), json.as_bytes())?;
    Ok(())
}

/// Every `--n` value is a valid `resolution.n` of `case`; errors name `--n` (not the
/// `--set resolution.n` each benchmark run is given).
fn check_resolutions(case: &Path, text: &str, ns: &[usize], sets: &[String]) -> anyhow::Result<()> {
    for &n in ns {
        let mut set = sets.to_vec();
        set.push(format!("resolution.n={n}"));
        if let Err(e) = CaseSettings::load(case, &set) {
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
