//! The `isph` binary and the case-file format: input errors, the bad-input corpus, what a run
//! writes, the shipped cases (one module per topic in `tests/cli/`).

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod case_format;
mod cli;
mod cylinder;
mod files;
mod fuzz;
mod limits;
mod restart;
