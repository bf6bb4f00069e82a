use super::*;
use crate::geometry::walls::WallShape;

const DX: f64 = 0.1;

fn wall(from: [f64; 2], to: [f64; 2], condition: WallCondition) -> Wall {
    Wall {
        name: "open".into(),
        shape: WallShape::Segment {
            from: from.into(),
            to: to.into(),
        },
        condition,
    }
}

fn uniform(u: f64) -> WallCondition {
    WallCondition::Inflow(InflowProfile::Uniform(Vec2::new(u, 0.0)))
}

/// The unit square's lattice, an inflow at `x = 0` (segment given downwards or upwards) and
/// an outflow at `x = 1`.
fn channel(inlet_downwards: bool, inflow: WallCondition) -> (OpenBoundaries, Particles) {
    let p = Particles::lattice(10, 10, DX, Vec2::ZERO);
    let (a, b) = if inlet_downwards {
        ([0.0, 1.0], [0.0, 0.0])
    } else {
        ([0.0, 0.0], [0.0, 1.0])
    };
    let walls = [
        wall(a, b, inflow),
        wall([1.0, 0.0], [1.0, 1.0], WallCondition::Outflow),
    ];
    (OpenBoundaries::from_walls(&walls, &p.pos, DX).unwrap(), p)
}

/// A uniform inflow of speed `U` over a time `T` through a segment of length `L` brings in
/// `U T L / dx^2` particles, one column at a time: each of the 10 columns starts with its
/// front row at `dx / 2` and creates a particle each time that depth passes `dx`, at the depth
/// left over; the fluid's side is found whichever way the segment runs.
#[test]
fn a_uniform_inflow_creates_one_particle_per_dx_squared_of_flux() {
    for downwards in [true, false] {
        let (open, mut p) = channel(downwards, uniform(1.0));
        let mut state = open.initial_state(&p.pos);
        assert_eq!(state.depth, vec![0.05; 10]);
        let dt = 0.0325;
        let mut created = 0;
        for n in 0..40 {
            created += open
                .exchange(&mut p, &mut state, ((n as f64 * dt, dt), 0.0))
                .1;
        }
        // 40 dt = 1.3: each column's front at 0.05 + 1.3 = 1.35 made 13 particles
        assert_eq!(created, 130);
        assert_eq!(p.len(), 230);
        for d in &state.depth {
            assert!((d - 0.05).abs() < 1e-12, "depth {d}");
        }
        // the new particles stand on the columns' lines, between the boundary and dx
        for k in 100..p.len() {
            let (x, y) = (p.pos[k].x, p.pos[k].y);
            assert!((0.0..DX).contains(&x), "x = {x}");
            assert!(((y / DX - 0.5).round() - (y / DX - 0.5)).abs() < 1e-12);
            assert_eq!(p.vel[k], Vec2::new(1.0, 0.0));
            assert_eq!(p.id[k], k as u32);
        }
        assert_eq!(state.next_id, 230);
    }
}

/// A parabolic inflow brings in what its profile carries through each column: the count per
/// column is the integral of `u . n` over time divided by `dx`, to within the one particle the
/// column's phase holds; the whole flux `Ubar L T / dx^2` to within one particle per column.
#[test]
fn a_parabolic_inflow_creates_its_flux_column_by_column() {
    let profile = InflowProfile::Parabolic {
        mean: Vec2::new(1.0, 0.0),
        from: Vec2::new(0.0, 1.0),
        to: Vec2::ZERO,
    };
    let (open, mut p) = channel(true, WallCondition::Inflow(profile));
    let mut state = open.initial_state(&p.pos);
    let (dt, steps) = (0.01, 250);
    let mut created = 0;
    for n in 0..steps {
        created += open
            .exchange(&mut p, &mut state, ((n as f64 * dt, dt), 0.0))
            .1;
    }
    let t_total = dt * steps as f64;
    let expected = t_total * 1.0 / (DX * DX);
    assert!(
        (created as f64 - expected).abs() <= 10.0,
        "{created} for {expected}"
    );
    // each column's depth is its front's: 0.05 + (its speed) T, less whole spacings
    for (k, d) in state.depth.iter().enumerate() {
        let s = (k as f64 + 0.5) / 10.0;
        let travelled = 0.05 + 6.0 * s * (1.0 - s) * t_total;
        let left = travelled - DX * (travelled / DX).floor();
        assert!((d - left).abs() < 1e-9, "column {k}: {d} for {left}");
    }
}

/// Particles past the outflow or back across the inflow are removed, within the segments'
/// span; those inside, and those beyond a segment's ends, stay; the others keep their state.
/// Particles within a quarter spacing of the outflow count as past it, and so do those that
/// their velocity takes there within the look-ahead.
#[test]
fn particles_that_cross_an_open_boundary_outwards_are_removed() {
    let (open, mut p) = channel(true, uniform(0.0));
    let mut state = open.initial_state(&p.pos);
    p.pos[29] = Vec2::new(0.98, 0.25); // within a quarter spacing of the outflow
    p.vel[39] = Vec2::new(1.0, 0.0); // at x = 0.95: at 0.985 after the look-ahead 0.035
    p.vel[49] = Vec2::new(0.5, 0.0); // at 0.9675: stays
    let (removed, _) = open.exchange(&mut p, &mut state, ((0.0, 0.0), 0.035));
    assert_eq!(removed, 2);
    assert!(!p.id.contains(&29) && !p.id.contains(&39) && p.id.contains(&49));
}

/// Without look-ahead the removal goes by position alone.
#[test]
fn particles_past_the_lines_are_removed() {
    let (open, mut p) = channel(true, uniform(0.0));
    let mut state = open.initial_state(&p.pos);
    p.pos[9] = Vec2::new(1.01, 0.05); // past the outflow
    p.pos[19] = Vec2::new(1.02, 1.04); // past it, within half a spacing of its end
    p.pos[0] = Vec2::new(-0.01, 0.05); // back across the inflow
    p.pos[99] = Vec2::new(1.01, 1.2); // beyond the outflow's end: not across it
    p.pressure[50] = 7.0;
    let (removed, created) = open.exchange(&mut p, &mut state, ((0.0, 0.1), 0.0));
    assert_eq!((removed, created), (3, 0));
    assert_eq!(p.len(), 97);
    assert!(!p.id.contains(&0) && !p.id.contains(&9) && !p.id.contains(&19));
    let k = p.id.iter().position(|&i| i == 50).unwrap();
    assert_eq!(p.pressure[k], 7.0);
    assert!(p.id.contains(&99));
}

/// A new particle takes the pressure and `phi` of the particle nearest it and carries its own
/// velocity in every history kept.
#[test]
fn an_entering_particle_takes_its_neighbours_pressure() {
    let (open, mut p) = channel(true, uniform(1.0));
    let mut state = open.initial_state(&p.pos);
    for k in 0..p.len() {
        p.pressure[k] = p.pos[k].y;
        p.phi[k] = -p.pos[k].y;
    }
    p.transport = p.vel.clone();
    p.volume_rate = vec![1.0; p.len()];
    let (_, created) = open.exchange(&mut p, &mut state, ((0.0, 0.06), 0.0));
    assert_eq!(created, 10);
    for k in 100..110 {
        assert!((p.pressure[k] - p.pos[k].y).abs() < 1e-12);
        assert!((p.phi[k] + p.pos[k].y).abs() < 1e-12);
        assert_eq!(p.transport[k], Vec2::new(1.0, 0.0));
        assert_eq!(p.volume_rate[k], 0.0);
    }
    assert_eq!(p.transport.len(), p.len());
}
