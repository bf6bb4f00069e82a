//! Time integration: the model a step is given, the projection (5.1)–(5.4), the implicit
//! position update (§6) and the step that strings them together (§2).

pub mod advection;
pub mod ale;
pub mod compatibility;
mod consistent_start;
mod half_step_pressure;
pub mod linear_solves;
pub mod model;
pub mod open_flux;
pub mod position;
pub mod preconditioners;
pub mod projection;
mod recomputed_pressure;
pub mod shifting;
pub(crate) mod stabilized_pressure;
pub mod step;
pub mod step_size;
pub mod step_start;
pub mod surface_potential;
