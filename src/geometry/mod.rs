//! Plane geometry: vectors, the periodic box, shapes and fluid regions with their lattice fill,
//! wall pieces.

pub mod cells;
pub mod domain;
pub mod region;
pub mod segment_tree;
pub mod shapes;
pub mod vec2;
pub mod walls;
