//! Exact and reference solutions of the flows, and the errors measured against them.

pub mod exact;
pub mod metrics;
