//! The corpus of bad case files `tests/cases/bad/*.toml`: each names, on its first line,
//! `# expect: KEY | TEXT`; `isph run` must refuse it with exit code 2 and a message naming the
//! file, the key and the text, without a panic.

use crate::common::case_files;
use std::process::Command;

#[test]
fn every_bad_case_file_is_refused_naming_its_key() {
    let out = std::env::temp_dir().join(format!("isph-bad-{}", std::process::id()));
    let files = case_files("tests/cases/bad");
    let mut problems = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "));
        let (key, needle) = expect.and_then(|e| e.split_once(" | ")).unwrap_or_else(|| {
            panic!(
                "{}: first line must be `# expect: KEY | TEXT`",
                file.display()
            )
        });
        let run = Command::new(env!("CARGO_BIN_EXE_isph"))
            .args(["run", &file.display().to_string(), "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        let name = file.file_name().unwrap().to_string_lossy();
        let ok = run.status.code() == Some(2)
            && err.contains(name.as_ref())
            && err.contains(&format!("key `{key}`"))
            && err.contains(needle)
            && !err.contains("panicked");
        if !ok {
            problems.push(format!("{name}: exit {:?}: {err}", run.status.code()));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(files.len() >= 20, "only {} bad files", files.len());
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
