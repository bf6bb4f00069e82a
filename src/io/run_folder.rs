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

/// Who holds a lock naming a process id.
#[derive(Debug, Clone, PartialEq)]
enum Holder {
    /// No such process: the lock is stale (a killed run).
    Gone,
    /// A live isph process (its command name starts with `isph`).
    Isph,
    /// A live process that is not isph (the id was reused after the run that wrote the lock
    /// died): the lock is stale.
    Other(String),
    /// A live process this system cannot name (no `/proc/<pid>/comm`).
    Unknown,
}

/// The process `pid` as `/proc` shows it (Linux).
fn holder(pid: u32) -> Holder {
    if !Path::new(&format!("/proc/{pid}")).exists() {
        return if Path::new("/proc/self").exists() {
            Holder::Gone
        } else {
            Holder::Unknown
        };
    }
    match std::fs::read_to_string(format!("/proc/{pid}/comm")) {
        Ok(comm) if comm.trim().starts_with("isph") => Holder::Isph,
        Ok(comm) => Holder::Other(comm.trim().to_string()),
        // gone between the two looks, or hidden from us: take it as live
        Err(_) => Holder::Unknown,
    }
}

/// How to clear a lock that is wrongly held.
fn how_to_clear(lock: &Path) -> String {
    format!(
        "if no isph run writes there, remove {} and try again",
        lock.display()
    )
}

/// Creates `lock` holding our pid, complete from its first moment and without following a
/// link: the pid goes into a temporary file created new, which is then hard-linked under the
/// lock's name (`link` fails on any existing name, a symbolic link included, dangling or not).
/// False when the lock exists.
fn create_lock(dir: &Path, lock: &Path) -> Result<bool> {
    let tmp = dir.join(format!("{LOCK}.{}.tmp", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .and_then(|mut f| {
            use std::io::Write;
            f.write_all(std::process::id().to_string().as_bytes())
        });
    let linked = written.and_then(|()| std::fs::hard_link(&tmp, lock));
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(bad(dir, format!("the output folder is not writable: {e}"))),
    }
}

/// Refuses an existing lock that is not a plain file (never followed) or whose process is a
/// live isph run (or one this system cannot check); Ok when it is stale.
fn check_holder(dir: &Path, lock: &Path) -> Result<()> {
    let meta = std::fs::symlink_metadata(lock)
        .map_err(|e| bad(dir, format!("cannot read the lock file {LOCK}: {e}")))?;
    if !meta.file_type().is_file() {
        let msg = format!(
            "the lock file {LOCK} is not a plain file (a symbolic link or a folder; it is not \
             followed): {}",
            how_to_clear(lock)
        );
        return Err(bad(dir, msg));
    }
    let text = std::fs::read_to_string(lock).unwrap_or_default();
    let Ok(pid) = text.trim().parse::<u32>() else {
        return Ok(());
    };
    let held = match holder(pid) {
        Holder::Isph => format!("in use by the run with pid {pid}"),
        Holder::Unknown => format!("locked by pid {pid} (this system cannot tell if it runs)"),
        Holder::Gone => return Ok(()),
        Holder::Other(comm) => {
            tracing::warn!("{LOCK}: pid {pid} is now `{comm}`, not isph: a stale lock");
            return Ok(());
        }
    };
    if pid == std::process::id() {
        return Ok(());
    }
    let msg = format!("{held} (lock file {LOCK}); {}", how_to_clear(lock));
    Err(bad(dir, msg))
}

/// Takes the lock of `dir`, or says who holds it. A lock that is not a plain file (a planted
/// symbolic link, a folder) is refused and never followed; a stale one (its process gone, or
/// the id now another program's) is replaced.
fn take_lock(dir: &Path) -> Result<()> {
    let lock = dir.join(LOCK);
    for _ in 0..2 {
        if create_lock(dir, &lock)? {
            return Ok(());
        }
        check_holder(dir, &lock)?;
        let _ = std::fs::remove_file(&lock);
    }
    Err(bad(dir, format!("cannot take the lock file {LOCK}")))
}

impl RunFolder {
    /// Creates `dir` if needed and takes its lock (which also checks it is writable), leaving
    /// its files alone: for commands that write into a folder without a run's outputs
    /// (`isph matrices`, `isph bench`).
    pub fn lock(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .map_err(|e| bad(dir, format!("cannot create the output folder: {e}")))?;
        take_lock(dir)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
        })
    }

    /// [`RunFolder::lock`], then removes temporary files of killed runs and the outputs of an
    /// earlier run of case `name` (all of them, or for a restart only the end-of-run files
    /// `summary.json` and `profile.csv`).
    pub fn claim(dir: &Path, name: &str, restart: bool) -> Result<Self> {
        let folder = Self::lock(dir)?;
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

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("isph-folder-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_stale_lock_is_taken_over_and_stale_files_go() {
        let dir = scratch("claim");
        for f in ["summary.json", "case_000010.vtu", "other.txt", "x.json.tmp"] {
            std::fs::write(dir.join(f), b"old").unwrap();
        }
        // this test binary (`isph-<hash>`) counts as isph (a second run is refused: tests/cli)
        assert_eq!(holder(std::process::id()), Holder::Isph);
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

    /// A lock naming a live process that is not isph (its id reused) is stale: taken over.
    #[test]
    fn a_lock_of_a_live_process_that_is_not_isph_is_stale() {
        let dir = scratch("other");
        let mut sleeper = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        std::fs::write(dir.join(LOCK), sleeper.id().to_string()).unwrap();
        // the child has the test's name until its exec of `sleep` is done: wait for it
        let named = (0..500).any(|_| {
            let sleeping = holder(sleeper.id()) == Holder::Other("sleep".into());
            if !sleeping {
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            sleeping
        });
        assert!(named, "the child never showed as `sleep`");
        let taken = RunFolder::lock(&dir);
        sleeper.kill().unwrap();
        sleeper.wait().unwrap();
        let _folder = taken.unwrap();
        let pid = std::fs::read_to_string(dir.join(LOCK)).unwrap();
        assert_eq!(pid, std::process::id().to_string());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A planted `.isph.lock -> file` is refused, not followed: the file keeps its contents; a
    /// dangling link creates nothing.
    #[cfg(unix)]
    #[test]
    fn a_lock_that_is_a_symbolic_link_is_refused_and_not_followed() {
        let dir = scratch("link");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join(LOCK)).unwrap();
        let err = RunFolder::claim(&out, "case", false).unwrap_err();
        let text = err.to_string();
        assert!(
            err.is_input_error() && text.contains("symbolic link"),
            "{text}"
        );
        assert!(text.contains("remove") && text.contains(LOCK), "{text}");
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        std::fs::remove_file(out.join(LOCK)).unwrap();
        let nowhere = dir.join("created-through-the-link");
        std::os::unix::fs::symlink(&nowhere, out.join(LOCK)).unwrap();
        assert!(RunFolder::lock(&out).is_err());
        assert!(!nowhere.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
