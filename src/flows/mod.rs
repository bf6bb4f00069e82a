//! Exact and reference solutions of the flows, for error measurement.

pub mod exact;
