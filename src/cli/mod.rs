//! The commands of the `isph` binary, one file per command (the argument definitions and the
//! dispatch are in `main.rs`; the library does not see these modules).

pub mod bench;
pub mod matrices;
pub mod run;
pub mod study;
pub mod study_args;
pub mod validate;

use std::path::Path;

/// Creates the output folder up front: a path that cannot be one is bad input (exit code 2).
pub fn make_output_dir(out: &Path) -> Result<(), isph::Error> {
    std::fs::create_dir_all(out).map_err(|e| isph::Error::Argument {
        flag: format!("--out {}", out.display()),
        message: format!("cannot create the output folder: {e}"),
    })
}
