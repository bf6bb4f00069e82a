//! The settings a run records: all of them in summary.json, and those that change the solution
//! in the checkpoint, which a restart compares with its case. Both come from
//! `CaseSettings::resolved`: the case file's own sections, keys and spelling, with every default
//! written in (walls as tables, expressions as their source text).

use crate::case::settings::CaseSettings;
use std::collections::BTreeMap;

/// Keys that do not change the solution: outputs, probes, the end of the run, iteration caps
/// (they decide whether a solve fails, not what it gives: a run stopped by one can be
/// restarted with a higher cap) and the thread count.
const NOT_SOLUTION: [&str; 10] = [
    "output",
    "loads",
    "probe",
    "time.t_end",
    "time.steady_tolerance",
    "solver.max_iterations",
    "solver.max_position_iterations",
    "solver.broyden_max_iterations",
    "solver.max_speed",
    "solver.threads",
];

/// Solution keys added after checkpoints were first written, with their defaults (in TOML
/// syntax): a checkpoint without one was written with the default, so it restarts a case that
/// holds the default.
const ADDED_LATER: [(&str, &str); 6] = [
    ("boundary.curved_walls", "\"reflected\""),
    ("particles.shifting_speed", "\"largest\""),
    ("time.advection", "\"adams_bashforth\""),
    ("kernel.wall_advection", "\"corrected\""),
    ("particles.volumes", "\"uniform\""),
    ("time.pressure_update", "\"incremental\""),
];

/// Every setting of the case as it runs (summary.json's `settings`).
pub fn all_settings(cfg: &CaseSettings) -> toml::Table {
    cfg.resolved.clone()
}

/// The settings a checkpoint must share with the case it restarts.
pub fn solution_settings(cfg: &CaseSettings) -> toml::Table {
    let mut table = cfg.resolved.clone();
    for key in NOT_SOLUTION {
        match key.split_once('.') {
            None => {
                table.remove(key);
            }
            Some((section, name)) => {
                if let Some(toml::Value::Table(t)) = table.get_mut(section) {
                    t.remove(name);
                }
            }
        }
    }
    table
}

/// `table` as dotted keys (`wall[1].condition`) and their values in TOML syntax.
pub fn flatten(table: &toml::Table) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (k, v) in table {
        flatten_into(k, v, &mut out);
    }
    out
}

fn flatten_into(key: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    match value {
        toml::Value::Table(t) => t
            .iter()
            .for_each(|(k, v)| flatten_into(&format!("{key}.{k}"), v, out)),
        toml::Value::Array(a) if a.iter().all(toml::Value::is_table) && !a.is_empty() => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| flatten_into(&format!("{key}[{i}]"), v, out)),
        v => {
            out.insert(key.to_string(), v.to_string());
        }
    }
}

/// `key = theirs in the checkpoint, ours in the case` for every key whose values differ.
pub fn differences(checkpoint: &toml::Table, case: &toml::Table) -> Vec<String> {
    let (theirs, ours) = (flatten(checkpoint), flatten(case));
    let keys: std::collections::BTreeSet<&String> = theirs.keys().chain(ours.keys()).collect();
    let default_of = |k: &str| {
        ADDED_LATER
            .iter()
            .find(|(key, _)| *key == k)
            .map(|(_, v)| *v)
    };
    let same = |k: &String| match (theirs.get(k), ours.get(k)) {
        (None, Some(v)) => default_of(k) == Some(v.as_str()),
        (a, b) => a == b,
    };
    keys.into_iter()
        .filter(|k| !same(k))
        .map(|k| {
            let show = |m: &BTreeMap<String, String>| {
                m.get(k).cloned().unwrap_or_else(|| "(absent)".into())
            };
            format!(
                "{k} = {} in the checkpoint, {} in the case",
                show(&theirs),
                show(&ours)
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn differences_name_dotted_keys_with_both_values() {
        let a = table("[kernel]\nk = 1.5\n[[wall]]\nname = \"a\"\n[[wall]]\nname = \"b\"\n");
        let b = table("[kernel]\nk = 2.0\n[[wall]]\nname = \"a\"\n[[wall]]\nname = \"c\"\n");
        assert_eq!(
            differences(&a, &b),
            [
                "kernel.k = 1.5 in the checkpoint, 2.0 in the case",
                "wall[1].name = \"b\" in the checkpoint, \"c\" in the case"
            ]
        );
        assert!(differences(&a, &a).is_empty());
        let c = table("[kernel]\nk = 1.5\n");
        assert!(differences(&a, &c)[0].contains("in the checkpoint, (absent) in the case"));
    }

    #[test]
    fn a_key_added_later_is_absent_from_old_checkpoints_only_at_its_default() {
        let old = table("[time]\nscheme = \"pmii\"\n");
        let default = table("[time]\nscheme = \"pmii\"\npressure_update = \"incremental\"\n");
        let other = table("[time]\nscheme = \"pmii\"\npressure_update = \"recomputed\"\n");
        assert!(differences(&old, &default).is_empty());
        assert_eq!(
            differences(&old, &other),
            ["time.pressure_update = (absent) in the checkpoint, \"recomputed\" in the case"]
        );
        // the other way round (a newer checkpoint, an older case) is still a difference
        assert_eq!(differences(&default, &old).len(), 1);
    }
}
