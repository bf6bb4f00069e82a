//! Files a run writes and reads: atomic writes, ParaView, checkpoints, output units, plots.

pub mod checkpoint;
pub mod console;
pub mod history;
pub mod markers_vtk;
pub mod matrix_market;
pub mod output;
pub mod pieces;
pub mod plot;
pub mod probes;
pub mod run_folder;
pub mod settings_record;
pub mod surface;
pub mod units;
pub mod vtk;
pub mod wall_side;
