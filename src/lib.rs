//! isph: second-order implicit projection SPH for incompressible viscous flow.
//!
//! The method is `shared/METHOD.md`; `ARCHITECTURE.md` maps its sections to these modules.
//! Layers, lowest first (each uses only those before it): `linalg`, `geometry`, `boundary`,
//! `sph`, `parallel`, `time`, `flows`, `case`, `io`, `run`, `study`.

pub mod boundary;
pub mod case;
pub mod error;
pub mod expression;
pub mod flows;
pub mod geometry;
pub mod io;
pub mod linalg;
pub mod parallel;
pub mod run;
pub mod sph;
pub mod study;
pub mod time;
pub mod timings;

pub use error::{Error, Result};
