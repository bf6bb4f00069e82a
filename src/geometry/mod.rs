//! Plane geometry: the periodic box.

pub mod domain;
