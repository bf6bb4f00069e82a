//! Force and torque of the fluid on each named wall piece: the stress
//! `sigma = -p I + (grad u + grad u^T)` (units `eta U / L`) at every marker, from a
//! least-squares quadratic fit of the fluid particles around it (the wall velocity imposed at
//! the marker on a no-slip wall), integrated with the marker's share of the wall length.
//! Torques are about the centre of an arc or circle, about the origin for straight pieces.

use crate::boundary::markers::MarkerSet;
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::geometry::walls::{Wall, WallCondition, WallShape};
use crate::sph::kernel::CubicSpline;
use crate::sph::sampling::{around, fit};

/// The load on one wall piece (dimensionless; per unit depth).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct WallLoad {
    /// The wall's name.
    pub name: String,
    /// Pressure part of the force.
    pub pressure_force: [f64; 2],
    /// Viscous part of the force.
    pub viscous_force: [f64; 2],
    /// Total force.
    pub force: [f64; 2],
    /// Torque about `centre` (counter-clockwise positive).
    pub torque: f64,
    /// Where the torque is taken.
    pub centre: [f64; 2],
    /// Markers whose fit failed (too few fluid neighbours); they add nothing.
    pub markers_skipped: usize,
}

/// The fluid particles of one instant.
pub struct FluidState<'a> {
    /// Positions.
    pub pos: &'a [[f64; 2]],
    /// Velocities.
    pub vel: &'a [[f64; 2]],
    /// Pressures.
    pub pressure: &'a [f64],
}

/// The loads on every wall of `walls`, from `fluid` and the `markers` placed on the walls.
pub fn wall_loads(
    walls: &[Wall],
    markers: &MarkerSet,
    fluid: &FluidState,
    domain: &Domain,
    kernel: &CubicSpline,
) -> Vec<WallLoad> {
    let cells = CellList::new(fluid.pos.to_vec(), domain, kernel.support());
    let (ux, uy): (Vec<f64>, Vec<f64>) = fluid.vel.iter().map(|u| (u[0], u[1])).unzip();
    let mut loads: Vec<WallLoad> = walls
        .iter()
        .map(|w| WallLoad {
            name: w.name.clone(),
            centre: torque_centre(&w.shape),
            ..Default::default()
        })
        .collect();
    let lengths = marker_lengths(markers, domain);
    let n = fluid.pos.len();
    for (k, m) in markers.markers.iter().enumerate() {
        let near = around(&cells, n, kernel, m.pos.to_array());
        let wall_velocity = match m.condition {
            WallCondition::NoSlip(motion) => Some(motion.velocity_at(m.pos)),
            WallCondition::Symmetry => None,
        };
        let h = kernel.h();
        let fits = (
            fit(&near, h, &ux, wall_velocity.map(|v| v.x)),
            fit(&near, h, &uy, wall_velocity.map(|v| v.y)),
            fit(&near, h, fluid.pressure, None),
        );
        let load = &mut loads[m.wall];
        let (Some(fx), Some(fy), Some(fp)) = fits else {
            load.markers_skipped += 1;
            continue;
        };
        // the normal into the fluid (the body's outward normal)
        let nb = -m.normal;
        let grad = [[fx[1], fx[2]], [fy[1], fy[2]]];
        let viscous = |a: usize| {
            (0..2)
                .map(|b| (grad[a][b] + grad[b][a]) * [nb.x, nb.y][b])
                .sum::<f64>()
        };
        let ds = lengths[k];
        let pressure = [-fp[0] * nb.x * ds, -fp[0] * nb.y * ds];
        let visc = [viscous(0) * ds, viscous(1) * ds];
        let arm = m.pos - Vec2::from(load.centre);
        for a in 0..2 {
            load.pressure_force[a] += pressure[a];
            load.viscous_force[a] += visc[a];
        }
        load.torque += arm.cross(Vec2::new(pressure[0] + visc[0], pressure[1] + visc[1]));
    }
    for l in &mut loads {
        l.force = [
            l.pressure_force[0] + l.viscous_force[0],
            l.pressure_force[1] + l.viscous_force[1],
        ];
    }
    loads
}

fn torque_centre(shape: &WallShape) -> [f64; 2] {
    match shape {
        WallShape::Arc { centre, .. } | WallShape::Circle { centre, .. } => centre.to_array(),
        _ => [0.0, 0.0],
    }
}

/// Each marker's share of the wall length: half of each chord it ends.
fn marker_lengths(markers: &MarkerSet, domain: &Domain) -> Vec<f64> {
    let mut len = vec![0.0; markers.markers.len()];
    for c in &markers.chords {
        let (a, b) = markers.chord_ends(c, domain);
        let l = (b - a).norm();
        len[c[0] as usize] += 0.5 * l;
        len[c[1] as usize] += 0.5 * l;
    }
    len
}

/// The loads as CSV rows `step, t, wall, fx, fy, fx_pressure, fy_pressure, fx_viscous,
/// fy_viscous, torque`.
pub fn loads_csv_rows(step: usize, t: f64, loads: &[WallLoad]) -> String {
    loads
        .iter()
        .map(|l| {
            format!(
                "{step},{t:.9e},\"{}\",{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}\n",
                l.name.replace('"', "'"),
                l.force[0],
                l.force[1],
                l.pressure_force[0],
                l.pressure_force[1],
                l.viscous_force[0],
                l.viscous_force[1],
                l.torque
            )
        })
        .collect()
}

/// Header of [`loads_csv_rows`].
pub const LOADS_HEADER: &str =
    "step,t,wall,fx,fy,fx_pressure,fy_pressure,fx_viscous,fy_viscous,torque\n";
