//! Fluid particles as a struct of arrays.

use crate::geometry::vec2::Vec2;

/// The fluid particles: one entry per particle in every array. Positions and velocities are
/// `Vec<Vec2>` (the layout the `[f64; 2]` arrays had); the linear solves take a velocity apart
/// by component ([`crate::sph::wall_velocity::WallVelocity`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Positions `x_i`.
    pub pos: Vec<Vec2>,
    /// Velocities `u_i`.
    pub vel: Vec<Vec2>,
    /// Pressure `p^{n+1/2}_i` of the last step.
    pub pressure: Vec<f64>,
    /// Projection potential `phi^{n+1}_i` of the last step.
    pub phi: Vec<f64>,
    /// Volume `V = m / rho` carried by each particle (uniform), the reference volume of the
    /// transported ones.
    pub volume: f64,
    /// ALE particles with `particles.volumes = "transported"`: each particle's own volume,
    /// `dV/dt = V div du` (docs/eulerian.md (A.7)); empty: every particle carries `volume`.
    pub volumes: Vec<f64>,
    /// `div du^{n-1}` of the last step's start, for the Adams–Bashforth volumes of (A.7) (empty
    /// otherwise and before the first step).
    pub volume_rate: Vec<f64>,
    /// Each particle's identity: its index in the initial fill. The arrays above are kept in
    /// memory order (sorted along a space-filling curve, [`Particles::sort_by_cells`]); outputs are
    /// written in identity order ([`Particles::in_id_order`]).
    pub id: Vec<u32>,
    /// Free-surface flags of the last step (empty without a free surface).
    pub surface: Vec<bool>,
    /// `(u . grad) u` of the last step's start, `N^{n-1}` for the Adams–Bashforth advection of
    /// Eulerian particles (empty otherwise and before the first step).
    pub advection: Vec<Vec2>,
    /// The transport velocity `v^{n-1}` of the last step's start (ALE particles' Adams–Bashforth
    /// positions, docs/eulerian.md (A.3); empty otherwise and before the first step).
    pub transport: Vec<Vec2>,
    /// `u^n`, the velocity at the last step's start (fixed particles with wall markers: the
    /// time derivative of the unsteady volume loads, `flows::loads`; empty otherwise and before
    /// the first step).
    pub last_velocity: Vec<Vec2>,
}

impl Particles {
    /// Particles at rest at the given positions, each of volume `volume`.
    pub fn at_rest(pos: Vec<Vec2>, volume: f64) -> Self {
        let n = pos.len();
        Self {
            pos,
            vel: vec![Vec2::ZERO; n],
            pressure: vec![0.0; n],
            phi: vec![0.0; n],
            volume,
            id: (0..n as u32).collect(),
            surface: Vec::new(),
            advection: Vec::new(),
            transport: Vec::new(),
            last_velocity: Vec::new(),
            volumes: Vec::new(),
            volume_rate: Vec::new(),
        }
    }

    /// Every array reordered so that entry `k` is the old entry `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        fn take<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
            order.iter().map(|&k| v[k as usize]).collect()
        }
        self.pos = take(&self.pos, order);
        self.vel = take(&self.vel, order);
        self.pressure = take(&self.pressure, order);
        self.phi = take(&self.phi, order);
        self.id = take(&self.id, order);
        if !self.surface.is_empty() {
            self.surface = take(&self.surface, order);
        }
        if !self.advection.is_empty() {
            self.advection = take(&self.advection, order);
        }
        if !self.transport.is_empty() {
            self.transport = take(&self.transport, order);
        }
        if !self.last_velocity.is_empty() {
            self.last_velocity = take(&self.last_velocity, order);
        }
        if !self.volumes.is_empty() {
            self.volumes = take(&self.volumes, order);
        }
        if !self.volume_rate.is_empty() {
            self.volume_rate = take(&self.volume_rate, order);
        }
    }

    /// Appends a particle entering at `pos` with velocity `vel` and identity `id` (an inflow,
    /// `time::open_flux`): its pressure and `phi` those of particle `like` (0 if `None`),
    /// its histories its own velocity, the reference volume and no volume change.
    pub fn push_entering(&mut self, pos: Vec2, vel: Vec2, id: u32, like: Option<usize>) {
        let (p, phi) = like.map_or((0.0, 0.0), |k| (self.pressure[k], self.phi[k]));
        self.pos.push(pos);
        self.vel.push(vel);
        self.pressure.push(p);
        self.phi.push(phi);
        self.id.push(id);
        let grow = |v: &mut Vec<Vec2>, with: Vec2| {
            if !v.is_empty() {
                v.push(with);
            }
        };
        grow(&mut self.advection, Vec2::ZERO);
        grow(&mut self.transport, vel);
        grow(&mut self.last_velocity, vel);
        if !self.surface.is_empty() {
            self.surface.push(false);
        }
        if !self.volumes.is_empty() {
            self.volumes.push(self.volume);
        }
        if !self.volume_rate.is_empty() {
            self.volume_rate.push(0.0);
        }
    }

    /// Sorts the particles along the Morton (Z-order) curve of the cells of size `cell` over the
    /// box from `lo`, so that neighbours in space are near in memory; returns the order when it
    /// changed (new particle `k` is old `order[k]`).
    pub fn sort_by_cells(&mut self, lo: Vec2, cell: f64) -> Option<Vec<u32>> {
        let key = |p: &Vec2| {
            let c = |a: usize| ((p[a] - lo[a]) / cell).floor().max(0.0) as u32;
            morton(c(0), c(1))
        };
        let keys: Vec<u64> = self.pos.iter().map(key).collect();
        let mut order: Vec<u32> = (0..self.len() as u32).collect();
        // stable: equal cells keep their relative order, so a sorted state sorts to itself
        order.sort_by_key(|&k| keys[k as usize]);
        if order.iter().enumerate().all(|(k, &o)| k as u32 == o) {
            return None;
        }
        self.permute(&order);
        Some(order)
    }

    /// A copy in identity order (the order of the initial fill), for outputs.
    pub fn in_id_order(&self) -> Particles {
        let mut order: Vec<u32> = (0..self.len() as u32).collect();
        order.sort_unstable_by_key(|&k| self.id[k as usize]);
        let mut p = self.clone();
        p.permute(&order);
        p
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The square lattice `((i - 1/2) dx + x0, (j - 1/2) dx + y0)`, `1 <= i <= nx`, `1 <= j <= ny`.
    pub fn lattice(nx: usize, ny: usize, dx: f64, origin: Vec2) -> Self {
        let pos = (0..ny)
            .flat_map(|j| {
                (0..nx).map(move |i| {
                    Vec2::new(
                        origin.x + (i as f64 + 0.5) * dx,
                        origin.y + (j as f64 + 0.5) * dx,
                    )
                })
            })
            .collect();
        Self::at_rest(pos, dx * dx)
    }
}

/// The Morton code of cell `(x, y)`: the bits of `x` and `y` interleaved.
pub(crate) fn morton(x: u32, y: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_the_bits() {
        assert_eq!(morton(0b11, 0b00), 0b0101);
        assert_eq!(morton(0b00, 0b11), 0b1010);
        assert_eq!(morton(u32::MAX, 0), 0x5555_5555_5555_5555);
    }

    /// Sorting keeps every particle's state with its identity, is idempotent, and the identity
    /// order gives the initial arrays back bit for bit.
    #[test]
    fn sorting_permutes_whole_particles_and_the_id_order_undoes_it() {
        let mut p = Particles::lattice(13, 7, 0.1, Vec2::new(0.0, 0.0));
        for i in 0..p.len() {
            p.vel[i] = Vec2::new(i as f64, -(i as f64));
            p.pressure[i] = 0.5 * i as f64;
            p.phi[i] = 2.0 * i as f64;
        }
        let before = p.clone();
        assert!(p.sort_by_cells(Vec2::new(0.0, 0.0), 0.2).is_some());
        assert_ne!(p.pos, before.pos);
        for k in 0..p.len() {
            let i = p.id[k] as usize;
            assert_eq!((p.pos[k], p.vel[k]), (before.pos[i], before.vel[i]));
            assert_eq!(
                (p.pressure[k], p.phi[k]),
                (before.pressure[i], before.phi[i])
            );
        }
        // the first four entries are the 2 x 2 particles of cell (0, 0)
        assert_eq!(&p.id[..4], &[0, 1, 13, 14]);
        assert!(p.sort_by_cells(Vec2::new(0.0, 0.0), 0.2).is_none());
        assert_eq!(p.in_id_order(), before);
    }
}
