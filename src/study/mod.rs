//! The error study of METHOD.md §10: jobs over (scheme, motion, N, k) and their reports.

pub mod bench;
pub mod dam_break;
pub mod ghia;
pub mod jobs;
pub mod report;
pub mod solvers;
