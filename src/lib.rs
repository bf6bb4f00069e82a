//! isph: second-order implicit projection SPH for incompressible viscous flow.
//!
//! The method is `shared/METHOD.md`; `ARCHITECTURE.md` maps its sections to these modules.

pub mod assembly;
pub mod boundary;
pub mod cases;
pub mod checkpoint;
pub mod config;
pub mod configuration;
pub mod domain;
pub mod error;
pub mod exact;
pub mod ic0;
pub mod images;
pub mod kernel;
pub mod neighbours;
pub mod operators;
pub mod output;
pub mod particles;
pub mod pcg;
pub mod plot;
pub mod position;
pub mod projection;
pub mod report;
pub mod run;
pub mod sparse;
pub mod step;
pub mod study;
pub mod timings;
pub mod toml_reader;
pub mod units;
pub mod vtk;

pub use error::{Error, Result};
