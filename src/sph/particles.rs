//! Fluid particles as a struct of arrays.

/// The fluid particles: one entry per particle in every array.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Positions `x_i`.
    pub pos: Vec<[f64; 2]>,
    /// Velocities `u_i`.
    pub vel: Vec<[f64; 2]>,
    /// Pressure `p^{n+1/2}_i` of the last step.
    pub pressure: Vec<f64>,
    /// Projection potential `phi^{n+1}_i` of the last step.
    pub phi: Vec<f64>,
    /// Volume `V = m / rho` carried by each particle (uniform here).
    pub volume: f64,
}

impl Particles {
    /// Particles at rest at the given positions, each of volume `volume`.
    pub fn at_rest(pos: Vec<[f64; 2]>, volume: f64) -> Self {
        let n = pos.len();
        Self {
            pos,
            vel: vec![[0.0; 2]; n],
            pressure: vec![0.0; n],
            phi: vec![0.0; n],
            volume,
        }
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
    pub fn lattice(nx: usize, ny: usize, dx: f64, origin: [f64; 2]) -> Self {
        let pos = (0..ny)
            .flat_map(|j| {
                (0..nx).map(move |i| {
                    [
                        origin[0] + (i as f64 + 0.5) * dx,
                        origin[1] + (j as f64 + 0.5) * dx,
                    ]
                })
            })
            .collect();
        Self::at_rest(pos, dx * dx)
    }
}
