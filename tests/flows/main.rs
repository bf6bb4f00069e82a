//! The flows against their exact solutions or reference data, and what must not change them
//! (time order, scale): one module per flow or property in `tests/flows/`. The slow checks are
//! ignored; one module's run with `cargo test --release --test flows -- --ignored MODULE::`.

#[path = "../common/mod.rs"]
mod common;

mod compatibility;
mod corrected;
mod couette;
mod eulerian;
mod free_surface;
mod moving_pressure;
mod open_boundaries;
mod poiseuille;
mod scale;
mod stabilization;
mod stabilized_time_order;
mod taylor_couette;
mod taylor_green;
mod time_order;
mod walls;
