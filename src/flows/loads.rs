//! Force and torque of the fluid on each named wall piece: the stress
//! `sigma = -p I + (grad u + grad u^T)` (units `eta U / L`) at every marker, from a
//! least-squares quadratic fit of the fluid particles around it (the wall velocity imposed at
//! the marker on a no-slip wall), integrated with the marker's share of the wall length.
//! Torques are about the centre of an arc or circle, about the origin for straight pieces.
//!
//! The wall stress inherits the velocity error divided by `h` (first order where the velocity
//! is second order). The loads also come from the volume form of the momentum balance (a test
//! field `W = psi e` equal to the direction `e` on the wall and 0 on the others):
//! `F . e = -sum_i V_i [sigma_i : grad W_i + Re (du_i/dt + u_i . grad u_i - f_i) . W_i]`,
//! whose particle errors average out (second order where the velocity is; John 2004, Int. J.
//! Numer. Meth. Fluids 44:777, for the DFG benchmark). With the last step's start velocity
//! `u^n` ([`FluidState::last`]: fixed particles) the form is unsteady and evaluated at
//! `t^{n+1/2}`: `du/dt = (u^{n+1} - u^n) / dt`, the velocity `(u^n + u^{n+1}) / 2`, the pressure
//! `p^{n+1/2}` (second order in time); without it, steady (`du/dt = 0`, `u^{n+1}`).

use crate::boundary::markers::MarkerSet;
use crate::geometry::cells::CellList;
use crate::geometry::domain::Domain;
use crate::geometry::segment_tree::{Segment, SegmentTree};
use crate::geometry::vec2::{Mat2, Vec2};
use crate::geometry::walls::{Wall, WallShape};
use crate::sph::kernel::CubicSpline;
use crate::sph::sampling::{around, fit, fit_all};
use rayon::prelude::*;

/// The load on one wall piece (dimensionless; per unit depth).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct WallLoad {
    /// The wall piece's `name` in the case.
    pub wall: String,
    /// Pressure part of the force.
    pub pressure_force: Vec2,
    /// Viscous part of the force.
    pub viscous_force: Vec2,
    /// Total force.
    pub force: Vec2,
    /// Torque about `centre` (counter-clockwise positive).
    pub torque: f64,
    /// Where the torque is taken.
    pub centre: Vec2,
    /// Markers whose fit failed (too few fluid neighbours); they add nothing.
    pub markers_skipped: usize,
    /// The force from the volume (weak) form of the momentum balance, see [`volume_loads`].
    pub volume_force: Vec2,
    /// The torque from the same.
    pub volume_torque: f64,
    /// `2 force_x / (Re U^2 D)` with `[loads]`'s reference speed `U` and length `D`; `None`
    /// without them.
    pub drag_coefficient: Option<f64>,
    /// `2 force_y / (Re U^2 D)`, the same way.
    pub lift_coefficient: Option<f64>,
    /// The same coefficients from `volume_force` (more accurate than the marker stresses, which
    /// converge at about order 0.5 next to corners; unsteady flows need `FluidState::last`).
    pub volume_drag_coefficient: Option<f64>,
    /// See `volume_drag_coefficient`.
    pub volume_lift_coefficient: Option<f64>,
}

/// The fluid particles of one instant.
pub struct FluidState<'a> {
    /// Positions.
    pub pos: &'a [Vec2],
    /// Velocities.
    pub vel: &'a [Vec2],
    /// Pressures.
    pub pressure: &'a [f64],
    /// Volume of a particle.
    pub volume: f64,
    /// `(u^n, dt)`: the velocities at the start of the step that ended here and its size (fixed
    /// particles), for the unsteady volume form; `None`: the steady one.
    pub last: Option<(&'a [Vec2], f64)>,
    /// The instant: the walls' velocities are taken at it.
    pub t: f64,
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
    let (ux, uy): (Vec<f64>, Vec<f64>) = fluid.vel.iter().map(|u| (u.x, u.y)).unzip();
    let mut loads: Vec<WallLoad> = walls
        .iter()
        .map(|w| WallLoad {
            wall: w.name.clone(),
            centre: torque_centre(&w.shape),
            ..Default::default()
        })
        .collect();
    let lengths = marker_lengths(markers, domain);
    let n = fluid.pos.len();
    for (k, m) in markers.markers.iter().enumerate() {
        let near = around(&cells, n, kernel, m.pos);
        let wall_velocity = m.condition.imposed_velocity(m.pos, fluid.t);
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
                .map(|b| (grad[a][b] + grad[b][a]) * nb[b])
                .sum::<f64>()
        };
        let ds = lengths[k];
        let pressure = nb * -fp[0] * ds;
        let visc = Vec2::new(viscous(0) * ds, viscous(1) * ds);
        let arm = m.pos - load.centre;
        load.pressure_force += pressure;
        load.viscous_force += visc;
        load.torque += arm.cross(pressure + visc);
    }
    for l in &mut loads {
        l.force = l.pressure_force + l.viscous_force;
    }
    loads
}

/// The fluid's momentum balance data: Reynolds number and body force `f(x)`.
pub struct Balance<'a> {
    /// Reynolds number.
    pub re: f64,
    /// Body force at a position (dimensionless).
    pub force: &'a (dyn Fn(Vec2) -> Vec2 + Sync),
}

/// A particle's velocity gradient and the gradient of each wall's test weight `psi`.
type Local = (Mat2, Vec<Vec2>);

/// Fills `volume_force` and `volume_torque` of `loads`: see the module text (steady without
/// `fluid.last`). `psi = d_other / (d_this + d_other)` from the distances to the nearest marker
/// of the wall and of every other wall (outlines; `1 - d_this / L` with `L` the box diagonal
/// when there is no other).
pub fn volume_loads(
    loads: &mut [WallLoad],
    markers: &MarkerSet,
    fluid: &FluidState,
    domain: &Domain,
    kernel: &CubicSpline,
    balance: &Balance,
) {
    let psi = test_weights(loads.len(), markers, fluid, domain);
    let centred = time_centred(fluid);
    let (vel, rate) = centred
        .as_ref()
        .map_or((fluid.vel, &[][..]), |(mid, rate)| (&mid[..], &rate[..]));
    let fluid = &FluidState { vel, ..*fluid };
    let local = local_gradients(fluid, domain, kernel, &psi);
    for (w, load) in loads.iter_mut().enumerate() {
        let (psi, centre) = (&psi[w], load.centre);
        let mut totals = [0.0; 3];
        for (i, loc) in local.iter().enumerate() {
            let Some((g, grad_psi)) = loc else { continue };
            let rate_i = rate.get(i).copied().unwrap_or(Vec2::ZERO);
            let local_i = (g, psi[i], grad_psi[w]);
            let work = particle_work(fluid, balance, (i, rate_i), local_i, centre);
            for (t, v) in totals.iter_mut().zip(work) {
                *t -= fluid.volume * v;
            }
        }
        load.volume_force = Vec2::new(totals[0], totals[1]);
        load.volume_torque = totals[2];
    }
}

/// With `fluid.last`, the velocity the unsteady volume form takes and `du/dt` at each particle:
/// `(u^n + u^{n+1}) / 2` and `(u^{n+1} - u^n) / dt`; `None` for the steady form (`u^{n+1}`,
/// `du/dt = 0`).
fn time_centred(fluid: &FluidState) -> Option<(Vec<Vec2>, Vec<Vec2>)> {
    let (last, dt) = fluid
        .last
        .filter(|(l, dt)| l.len() == fluid.vel.len() && *dt > 0.0)?;
    let pairs = fluid.vel.iter().zip(last);
    Some(
        pairs
            .map(|(&u, &u_n)| ((u + u_n) * 0.5, (u - u_n) * (1.0 / dt)))
            .unzip(),
    )
}

/// `psi_w` of every wall `w` at every particle (see [`volume_loads`]).
fn test_weights(
    walls: usize,
    markers: &MarkerSet,
    fluid: &FluidState,
    domain: &Domain,
) -> Vec<Vec<f64>> {
    let diagonal = Vec2::new(domain.length(0), domain.length(1)).norm();
    let outline = outline_trees(markers, domain, walls);
    let distances: Vec<Vec<f64>> = fluid
        .pos
        .par_iter()
        .map(|p| wall_distances(&outline, walls, *p, domain))
        .collect();
    (0..walls)
        .map(|w| {
            let weight = |d: &Vec<f64>| test_weight(d, w, diagonal);
            distances.iter().map(weight).collect()
        })
        .collect()
}

/// The velocity gradient and the gradient of every `psi_w` at every particle: one
/// least-squares fit of all the fields (`None` where it cannot be fitted).
fn local_gradients(
    fluid: &FluidState,
    domain: &Domain,
    kernel: &CubicSpline,
    psi: &[Vec<f64>],
) -> Vec<Option<Local>> {
    let cells = CellList::new(fluid.pos.to_vec(), domain, kernel.support());
    let n = fluid.pos.len();
    let (ux, uy): (Vec<f64>, Vec<f64>) = fluid.vel.iter().map(|u| (u.x, u.y)).unzip();
    let h = kernel.h();
    let mut fields: Vec<&[f64]> = vec![&ux, &uy];
    fields.extend(psi.iter().map(Vec::as_slice));
    (0..n)
        .into_par_iter()
        .map(|i| {
            let near = around(&cells, n, kernel, fluid.pos[i]);
            let q = fit_all(&near, h, &fields, None)?;
            let grad_psi = q[2..].iter().map(|f| Vec2::new(f[1], f[2])).collect();
            Some(([[q[0][1], q[0][2]], [q[1][1], q[1][2]]], grad_psi))
        })
        .collect()
}

/// Particle `i`'s part of the weak momentum balance for the test directions `e_x`, `e_y` and
/// the rotation `(x - c)^perp` about `centre`, each times `psi` (velocity gradient `g`, `du/dt`
/// `rate`): `-p div W + (grad u + grad u^T) : grad W + Re (du/dt + u . grad u - f) . W`.
fn particle_work(
    fluid: &FluidState,
    balance: &Balance,
    (i, rate): (usize, Vec2),
    (g, psi, grad_psi): (&Mat2, f64, Vec2),
    centre: Vec2,
) -> [f64; 3] {
    let (p, x, u) = (fluid.pressure[i], fluid.pos[i], fluid.vel[i]);
    let accel = Vec2::from_fn(|a| rate[a] + u.x * g[a][0] + u.y * g[a][1]);
    let f = (balance.force)(fluid.pos[i]);
    let arm = x - centre;
    // test directions: e_x, e_y and the rotation (x - c)^perp, with their gradients
    let rot = arm.perp();
    let rot_grad = [[0.0, -1.0], [1.0, 0.0]];
    let dirs: [(Vec2, Mat2); 3] = [
        (Vec2::new(1.0, 0.0), [[0.0; 2]; 2]),
        (Vec2::new(0.0, 1.0), [[0.0; 2]; 2]),
        (rot, rot_grad),
    ];
    dirs.map(|(e, de)| {
        // W = psi e: grad W_ab = e_a d_b psi + psi d_b e_a
        let gw = |a: usize, b: usize| e[a] * grad_psi[b] + psi * de[a][b];
        let div_w = gw(0, 0) + gw(1, 1);
        let shear: f64 = (0..2)
            .flat_map(|a| (0..2).map(move |b| (a, b)))
            .map(|(a, b)| (g[a][b] + g[b][a]) * gw(a, b))
            .sum();
        let inertia: f64 = (0..2).map(|a| (accel[a] - f[a]) * psi * e[a]).sum();
        -p * div_w + shear + balance.re * inertia
    })
}

/// The outline of each wall: one tree per wall, so that a wall's distance is searched among
/// its own chords (one tree for all, filtered by wall, visited every chord of the nearer walls
/// for the far one's distance: O(N^1.5) for the loads of a channel).
fn outline_trees(markers: &MarkerSet, domain: &Domain, walls: usize) -> Vec<SegmentTree> {
    let mut segments: Vec<Vec<Segment>> = vec![Vec::new(); walls];
    for c in &markers.chords {
        let (a, b) = markers.chord_ends(c, domain);
        let tag = markers.markers[c[0] as usize].wall;
        segments[tag].push(Segment { a, b, tag });
    }
    segments.into_iter().map(SegmentTree::new).collect()
}

/// `p` and its copies one box length away along the periodic axes.
fn periodic_copies(p: Vec2, domain: &Domain) -> Vec<Vec2> {
    let shifts = |a: usize| {
        if domain.periodic[a] {
            vec![0.0, -domain.length(a), domain.length(a)]
        } else {
            vec![0.0]
        }
    };
    let (sx, sy) = (shifts(0), shifts(1));
    sx.iter()
        .flat_map(|dx| sy.iter().map(move |dy| Vec2::new(p.x + dx, p.y + dy)))
        .collect()
}

/// The distance from `p` (and its periodic copies) to the outline of each of the `walls`
/// (`f64::MAX` for a wall without markers).
fn wall_distances(outline: &[SegmentTree], walls: usize, p: Vec2, domain: &Domain) -> Vec<f64> {
    let copies = periodic_copies(p, domain);
    (0..walls)
        .map(|w| {
            let near = |best: f64, q: &Vec2| outline[w].nearest_below(*q, |_| true, best);
            copies.iter().fold(f64::MAX, near)
        })
        .collect()
}

/// `psi` of wall `w` at a point at `distances` from the walls' outlines: 1 on wall `w`, 0 on
/// the other walls (the nearest other wall's distance is the least of theirs: the same as
/// one search over every other wall's segments).
fn test_weight(distances: &[f64], w: usize, diagonal: f64) -> f64 {
    let own = distances[w];
    let other = (distances.iter().enumerate())
        .filter(|(t, _)| *t != w)
        .fold(f64::MAX, |m, (_, d)| m.min(*d));
    if other == f64::MAX {
        (1.0 - own / diagonal).max(0.0)
    } else {
        other / (own + other)
    }
}

fn torque_centre(shape: &WallShape) -> Vec2 {
    match shape {
        WallShape::Arc { centre, .. } | WallShape::Circle { centre, .. } => *centre,
        _ => Vec2::ZERO,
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

/// The loads as CSV rows: [`LOADS_HEADER`]'s columns (coefficients empty without `[loads]`).
pub fn loads_csv_rows(step: usize, t: f64, loads: &[WallLoad]) -> String {
    loads
        .iter()
        .map(|l| {
            format!(
                "{step},{t:.9e},\"{}\",{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{},\
                 {:.9e},{:.9e},{:.9e},{},{}\n",
                l.wall.replace('"', "'"),
                l.force.x,
                l.force.y,
                l.pressure_force.x,
                l.pressure_force.y,
                l.viscous_force.x,
                l.viscous_force.y,
                l.torque,
                coefficient(l.drag_coefficient),
                coefficient(l.lift_coefficient),
                l.volume_force.x,
                l.volume_force.y,
                l.volume_torque,
                coefficient(l.volume_drag_coefficient),
                coefficient(l.volume_lift_coefficient),
            )
        })
        .collect()
}

/// A coefficient's CSV field: empty when there is none (the outputs' missing-value convention).
fn coefficient(c: Option<f64>) -> String {
    c.filter(|v| v.is_finite())
        .map_or(String::new(), |v| format!("{v:.9e}"))
}

/// Header of [`loads_csv_rows`].
pub const LOADS_HEADER: &str =
    "step,t,wall,force_x,force_y,pressure_force_x,pressure_force_y,viscous_force_x,\
     viscous_force_y,torque,drag_coefficient,lift_coefficient,volume_force_x,volume_force_y,\
     volume_torque,volume_drag_coefficient,volume_lift_coefficient\n";
