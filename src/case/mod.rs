//! Case files: key-by-key TOML reading, validation into settings, and the set-up of a run.

pub mod settings;
pub mod setup;
pub mod toml_reader;
