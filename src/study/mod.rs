//! The error study of METHOD.md §10 (jobs over scheme, motion, N, k and their reports), the
//! benchmarks and the comparisons of runs with published data.

pub mod bench;
pub mod cylinder;
pub mod cylinder_case;
pub mod dam_break;
pub mod ghia;
pub mod jobs;
pub mod periodic;
pub mod report;
pub mod solvers;
