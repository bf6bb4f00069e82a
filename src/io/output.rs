//! Crash-safe file output: every file is written to a temporary name and renamed into place.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `contents` to `path` atomically (temporary file in the same folder, then rename). The
/// temporary is created new (never through a link planted under its name) and removed again
/// when any step fails (a full disk, a folder in the way of `path`).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let io = |e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    };
    // a name of its own per process and call, so two writers never share a temporary
    static SEQ: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let seq = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.{}.{seq}.tmp", std::process::id()));
    // debris of an earlier process with our pid (a link is removed, not followed)
    let _ = std::fs::remove_file(&tmp);
    let written = write_new(&tmp, contents).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(io)
}

/// `contents` into a file `path` that does not exist yet, synced to disk.
fn write_new(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    f.write_all(contents)?;
    f.sync_all()
}

/// Creates the output folder.
pub fn create_dir(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// The final profile as CSV (`x,y,u,u_exact`: one row per particle, `u` the x component),
/// sorted by `y` then `x`.
pub fn profile_csv(rows: &[[f64; 4]]) -> Vec<u8> {
    let mut sorted = rows.to_vec();
    sorted.sort_by(|a, b| a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0])));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["x", "y", "u", "u_exact"])
        .expect("in-memory write");
    for row in sorted {
        w.write_record(row.map(|v| format!("{v:.12e}")))
            .expect("in-memory write");
    }
    w.into_inner().expect("in-memory write")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("isph-out-{}", std::process::id()));
        create_dir(&dir).unwrap();
        let p = dir.join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A folder in the way of the file: the write fails, naming the file, and leaves no
    /// temporary behind (it did).
    #[test]
    fn a_failed_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("isph-out-fail-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        create_dir(&dir.join("summary.json")).unwrap();
        let err = write_atomic(&dir.join("summary.json"), b"{}").unwrap_err();
        assert!(err.to_string().contains("summary.json"), "{err}");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn profile_is_sorted_with_header() {
        let rows = [[0.5, 0.3, 1.0, 1.1], [0.5, 0.1, 2.0, 2.1]];
        let csv = String::from_utf8(profile_csv(&rows)).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "x,y,u,u_exact");
        assert!(lines[1].starts_with("5.0000") && lines[1].contains(",1.0000"));
        assert_eq!(lines.len(), 3);
    }
}
