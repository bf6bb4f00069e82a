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
}

/// Runs every (threads, preconditioner, N) configuration of `case` for `steps` steps, `repeat`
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
    for (flag, value) in [("--steps", steps), ("--repeat", repeat)] {
        if value == 0 {
            return Err(isph::Error::Argument {
                flag: format!("{flag} 0"),
                message: "at least one".into(),
            }
            .into());
        }
    }
    CaseSettings::load(case, &[])?;
    check_resolutions(case, configs.n, &ns)?;
    let _lock = isph::io::run_folder::RunFolder::lock(out)?;
    let exe = std::env::current_exe().context("locating the isph executable")?;
    let runs = [steps, repeat];
    let rows = run_configurations(&exe, case, (&ns, &pres, &threads), runs, out)?;
    write_report(out, &rows, console)
}

/// Measures every (threads, preconditioner, N) configuration, in that nesting order, `repeat`
/// times each (runs interleaved with nothing else: one after the other), with a line on
/// standard error after each run; the row of the run with the median s/step is kept.
fn run_configurations(
    exe: &Path,
    case: &Path,
    (ns, pres, threads): (&[usize], &[String], &[usize]),
    [steps, repeat]: [usize; 2],
    out: &Path,
) -> anyhow::Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    for &t in threads {
        for p in pres {
            for &n in ns {
                let config = BenchConfig {
                    n,
                    preconditioner: p.clone(),
                    threads: t,
                };
                let mut runs = Vec::with_capacity(repeat);
                for _ in 0..repeat {
                    let row = measure(exe, case, &config, steps, out)?;
                    warn_line(format_args!(
                        "N = {n} {p} threads {}: {} s/step",
                        row.threads,
                        significant(row.s_per_step)
                    ));
                    runs.push(row);
                }
                runs.sort_by(|a, b| a.s_per_step.total_cmp(&b.s_per_step));
                rows.push(runs.swap_remove(repeat / 2));
            }
        }
    }
    Ok(rows)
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
        if w[0].preconditioner == w[1].preconditioner && w[0].threads == w[1].threads {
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
fn check_resolutions(case: &Path, text: &str, ns: &[usize]) -> anyhow::Result<()> {
    for &n in ns {
        let set = [format!("resolution.n={n}")];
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
