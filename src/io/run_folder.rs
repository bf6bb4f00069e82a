//! The output folder of one run: created and checked writable up front, locked against a second
//! run, cleared of the files an earlier run wrote there (and of its temporary debris).

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The lock file's name.
pub const LOCK: &str = ".isph.lock";

/// A claimed output folder; the lock goes when it is dropped.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
}

fn bad(dir: &Path, message: String) -> Error {
    Error::Argument {
        flag: format!("--out {}", dir.display()),
        message,
    }
}

/// True when a process with this id runs on this machine.
fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

impl RunFolder {
    /// Creates `dir` if needed, checks it is writable, takes its lock, removes temporary files
    /// of killed runs and the outputs of an earlier run of case `name` (all of them, or for a
    /// restart only the end-of-run files `summary.json` and `profile.csv`).
    pub fn claim(dir: &Path, name: &str, restart: bool) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .map_err(|e| bad(dir, format!("cannot create the output folder: {e}")))?;
        let probe = dir.join(format!(".isph-probe-{}", std::process::id()));
        std::fs::write(&probe, b"")
            .map_err(|e| bad(dir, format!("the output folder is not writable: {e}")))?;
        let _ = std::fs::remove_file(&probe);
        let lock = dir.join(LOCK);
        if let Ok(text) = std::fs::read_to_string(&lock) {
            if let Ok(pid) = text.trim().parse::<u32>() {
                if pid != std::process::id() && alive(pid) {
                    let msg = format!("in use by the run with pid {pid} (lock file {LOCK})");
                    return Err(bad(dir, msg));
                }
            }
        }
        std::fs::write(&lock, std::process::id().to_string())
            .map_err(|e| bad(dir, format!("cannot write the lock file: {e}")))?;
        let folder = RunFolder {
            dir: dir.to_path_buf(),
        };
        folder.clear(name, restart);
        Ok(folder)
    }

    fn clear(&self, name: &str, restart: bool) {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return;
        };
        let frames = format!("{name}_");
        for e in entries.flatten() {
            let f = e.file_name().to_string_lossy().to_string();
            let debris = f.ends_with(".tmp");
            let end_of_run = f == "summary.json" || f == "profile.csv";
            let earlier = f == "errors.csv"
                || f == "steps.csv"
                || f == "surface.csv"
                || f == "checkpoint.json"
                || f == format!("{name}.pvd")
                || (f.starts_with(&frames) && f.ends_with(".vtu"));
            if debris || end_of_run || (!restart && earlier) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.dir.join(LOCK));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_claim_is_refused_and_stale_files_go() {
        let dir = std::env::temp_dir().join(format!("isph-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["summary.json", "case_000010.vtu", "other.txt", "x.json.tmp"] {
            std::fs::write(dir.join(f), b"old").unwrap();
        }
        // a lock held by a live process (pid 1 always runs)
        std::fs::write(dir.join(LOCK), "1").unwrap();
        let err = RunFolder::claim(&dir, "case", false).unwrap_err();
        assert!(
            err.is_input_error() && err.to_string().contains("pid 1"),
            "{err}"
        );
        // a stale lock (no such process) is taken over
        std::fs::write(dir.join(LOCK), "4000000000").unwrap();
        let folder = RunFolder::claim(&dir, "case", false).unwrap();
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert!(left.contains(&"other.txt".to_string()) && left.contains(&LOCK.to_string()));
        assert_eq!(left.len(), 2, "{left:?}");
        drop(folder);
        assert!(!dir.join(LOCK).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
