//! Exact and reference solutions of the flows, and the errors measured against them.

pub mod exact;
pub mod loads;
pub mod metrics;
pub mod strained_patch;
