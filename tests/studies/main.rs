//! The studies of METHOD.md §10 and their commands (one module per study in `tests/studies/`).

#[path = "../common/mod.rs"]
mod common;

mod study;
