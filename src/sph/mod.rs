//! The SPH discretisation: kernel (§3), particles, neighbour search, operators (§4), the sparse
//! systems of §5, and one particle configuration with its images (`Neighbourhood`).

pub mod assembly;
pub mod corrected;
pub mod free_surface;
pub mod image_filter;
pub mod kernel;
pub mod neighbourhood;
pub mod neighbours;
pub mod operators;
pub mod particles;
pub mod quartic;
pub mod sampling;
pub mod skin;
pub mod wall_velocity;
