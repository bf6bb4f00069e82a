//! A fuzz test of the case reader (issue 22.12): every shipped case, mutated at random (a value
//! replaced by one from a pool of hostile ones or scaled by a power of ten, a key removed, an
//! unknown key added, an array element repeated) and read with `CaseSettings::parse`. Each read
//! must finish within a bound, never panic, and either succeed (`isph run` would go on: exit 0)
//! or fail as an input error (exit 2). The generator is seeded, so a failure repeats.

use crate::common::case_files;
use isph::case::settings::CaseSettings;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use toml::Value;

/// A read that takes longer than this is a hang.
const BOUND: Duration = Duration::from_secs(20);

/// splitmix64: small, seeded, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Values a careless or hostile user might write.
fn hostile(rng: &mut Rng) -> Value {
    let long = "x+".repeat(2000) + "x";
    let pool: Vec<Value> = vec![
        Value::Integer(0),
        Value::Integer(-1),
        Value::Integer(1),
        Value::Integer(3),
        Value::Integer(1_000_000_000),
        Value::Integer(i64::MAX),
        Value::Integer(i64::MIN),
        Value::Float(0.0),
        Value::Float(-0.0),
        Value::Float(-1.0),
        Value::Float(0.5),
        Value::Float(1e-300),
        Value::Float(1e-9),
        Value::Float(1e6),
        Value::Float(5e-322),
        Value::Float(1e300),
        Value::Float(f64::NAN),
        Value::Float(f64::INFINITY),
        Value::Float(f64::NEG_INFINITY),
        Value::Boolean(true),
        Value::String(String::new()),
        Value::String("x".into()),
        Value::String("1/0".into()),
        Value::String("sin(".into()),
        Value::String("sqrt(-1 - t)".into()),
        Value::String("pmii".into()),
        Value::String("ale".into()),
        Value::String("eulerian".into()),
        Value::String("corrected".into()),
        Value::String("symmetry".into()),
        Value::String("../../escape".into()),
        Value::String(long),
        Value::Array(vec![]),
        Value::Array(vec![Value::Float(0.0)]),
        Value::Array(vec![Value::Float(1e300), Value::Float(-1e300)]),
        Value::Array(vec![Value::Float(f64::NAN), Value::Float(0.0)]),
        Value::Table(toml::Table::new()),
    ];
    pool[rng.below(pool.len())].clone()
}

/// Keys a shipped case may leave out, added by a mutation with a hostile value.
const OPTIONAL: [(&str, &str); 16] = [
    ("boundary", "marker_spacing"),
    ("boundary", "min_wall_distance"),
    ("kernel", "k"),
    ("time", "cfl"),
    ("time", "dt"),
    ("time", "divergence_relaxation"),
    ("time", "steady_tolerance"),
    ("particles", "sort_interval"),
    ("particles", "shifting"),
    ("particles", "shifting_coefficient"),
    ("solver", "threads"),
    ("solver", "max_iterations"),
    ("particles", "neighbour_skin"),
    ("output", "interval"),
    ("output", "images_of_particle"),
    ("physics", "gravity"),
];

/// The dotted paths of every value in `table` (array elements by index).
fn paths(table: &toml::Table, prefix: &[String], out: &mut Vec<Vec<String>>) {
    for (k, v) in table {
        let mut path = prefix.to_vec();
        path.push(k.clone());
        out.push(path.clone());
        match v {
            Value::Table(t) => paths(t, &path, out),
            Value::Array(a) => {
                for (i, item) in a.iter().enumerate() {
                    let mut p = path.clone();
                    p.push(i.to_string());
                    out.push(p.clone());
                    if let Value::Table(t) = item {
                        paths(t, &p, out);
                    }
                }
            }
            _ => {}
        }
    }
}

/// The value at `path`, and its parent, mutably.
fn at<'a>(root: &'a mut Value, path: &[String]) -> &'a mut Value {
    path.iter().fold(root, |v, k| match v {
        Value::Table(t) => t.get_mut(k).expect("path from paths()"),
        Value::Array(a) => &mut a[k.parse::<usize>().expect("index")],
        _ => unreachable!("paths() only descends into tables and arrays"),
    })
}

/// One random mutation of `case`.
fn mutate(case: &toml::Table, rng: &mut Rng) -> toml::Table {
    let mut root = Value::Table(case.clone());
    let mut all = Vec::new();
    paths(case, &[], &mut all);
    let path = &all[rng.below(all.len())];
    let (parent, last) = path.split_at(path.len() - 1);
    match rng.below(6) {
        0 | 1 => *at(&mut root, path) = hostile(rng),
        2 => {
            let v = at(&mut root, path);
            let scale = 10f64.powi(rng.below(13) as i32 - 6);
            *v = match v {
                Value::Integer(i) => Value::Integer((*i as f64 * scale) as i64),
                Value::Float(f) => Value::Float(*f * scale),
                _ => hostile(rng),
            };
        }
        3 => match at(&mut root, parent) {
            Value::Table(t) => {
                t.remove(&last[0]);
            }
            Value::Array(a) => {
                let i = last[0].parse::<usize>().expect("index");
                let copy = a[i].clone();
                a.push(copy);
            }
            _ => unreachable!(),
        },
        4 => {
            if let Value::Table(t) = at(&mut root, parent) {
                t.insert("unknown_key".into(), hostile(rng));
            }
        }
        _ => {
            let (section, key) = OPTIONAL[rng.below(OPTIONAL.len())];
            if let Value::Table(t) = &mut root {
                let entry = t.entry(section).or_insert(Value::Table(toml::Table::new()));
                if let Value::Table(s) = entry {
                    s.insert(key.into(), hostile(rng));
                }
            }
        }
    }
    match root {
        Value::Table(t) => t,
        _ => unreachable!(),
    }
}

#[derive(Debug, Default)]
struct Outcomes {
    accepted: usize,
    refused: usize,
    problems: Vec<String>,
}

/// Reads `text` on a thread: accepted, refused as input, or a problem (panic, hang, an error
/// that is not the input's).
fn read(text: String, label: String, outcomes: &mut Outcomes) {
    let (send, receive) = mpsc::channel();
    let shown = label.clone();
    std::thread::spawn(move || {
        let result =
            std::panic::catch_unwind(|| CaseSettings::parse(&text, "fuzz.toml", &[]).map(|_| ()));
        let _ = send.send(result);
    });
    match receive.recv_timeout(BOUND) {
        Ok(Ok(Ok(()))) => outcomes.accepted += 1,
        Ok(Ok(Err(e))) if e.is_input_error() => outcomes.refused += 1,
        Ok(Ok(Err(e))) => outcomes
            .problems
            .push(format!("{shown}: not an input error: {e}")),
        Ok(Err(_)) => outcomes.problems.push(format!("{shown}: panicked")),
        Err(_) => outcomes
            .problems
            .push(format!("{shown}: no answer in {BOUND:?}")),
    }
}

/// With `trace`, each mutation's label is printed before it is read (an abort names it).
fn fuzz(per_case: usize, seed: u64, trace: bool) -> Outcomes {
    let mut rng = Rng(seed);
    let mut outcomes = Outcomes::default();
    for case in &case_files("cases") {
        let table: toml::Table = std::fs::read_to_string(case).unwrap().parse().unwrap();
        for i in 0..per_case {
            let mutated = mutate(&table, &mut rng);
            let label = format!("{} mutation {i}", case.display());
            let text = toml::to_string(&mutated).expect("a table serialises");
            if trace {
                eprintln!("{label}:\n{}", diff(&table, &mutated));
            }
            read(text, label, &mut outcomes);
        }
    }
    outcomes
}

/// The lines of `mutated` that are not in `case`.
fn diff(case: &toml::Table, mutated: &toml::Table) -> String {
    let before = toml::to_string(case).expect("a table serialises");
    let after = toml::to_string(mutated).expect("a table serialises");
    let old: std::collections::HashSet<&str> = before.lines().collect();
    let new: Vec<&str> = after.lines().filter(|l| !old.contains(l)).collect();
    new.join("\n").chars().take(300).collect()
}

/// 40 mutations of each shipped case in the default suite (a few seconds).
#[test]
fn mutated_shipped_cases_are_read_or_refused_never_panic_or_hang() {
    let start = Instant::now();
    let o = fuzz(40, 0x15_9a, false);
    eprintln!(
        "fuzz: {} accepted, {} refused, {} problems in {:.1} s",
        o.accepted,
        o.refused,
        o.problems.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(o.problems.is_empty(), "{}", o.problems.join("\n"));
    assert!(o.refused > 0 && o.accepted > 0, "{o:?}");
}

/// 1000 mutations of each (a few minutes): `cargo test --release --test cli -- --ignored fuzz::`.
#[test]
#[ignore]
fn many_mutated_shipped_cases_are_read_or_refused() {
    let o = fuzz(1000, 0xdead_beef, true);
    eprintln!(
        "fuzz: {} accepted, {} refused, {} problems",
        o.accepted,
        o.refused,
        o.problems.len()
    );
    assert!(o.problems.is_empty(), "{}", o.problems.join("\n"));
}
