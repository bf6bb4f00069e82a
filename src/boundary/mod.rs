//! Boundaries: the conditions each field satisfies there (METHOD.md §8) and the image particles
//! that impose them (§7).

pub mod conditions;
pub mod images;
pub mod markers;
pub mod tangents;
pub mod wall_checks;
