//! Particles as flat records of `f64` for the messages between ranks (serial): every field of
//! [`Particles`] with its global id, bit for bit, so that a particle that moved to another
//! rank, or a ghost, carries the state it had.

use crate::error::{Error, Result};
use crate::geometry::vec2::Vec2;
use crate::sph::particles::Particles;

/// Which of the optional per-particle arrays of [`Particles`] are present (non-empty).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Layout {
    /// `surface` flags.
    pub surface: bool,
    /// `advection` (`N^{n-1}`).
    pub advection: bool,
    /// `transport` (`v^{n-1}`).
    pub transport: bool,
}

/// Id, position, velocity, pressure, phi.
const FIXED: usize = 7;

impl Layout {
    /// The arrays `p` holds.
    pub fn of(p: &Particles) -> Self {
        Self {
            surface: !p.surface.is_empty(),
            advection: !p.advection.is_empty(),
            transport: !p.transport.is_empty(),
        }
    }

    /// The layout as bits (surface 1, advection 2, transport 4), for reductions.
    pub fn bits(self) -> u32 {
        u32::from(self.surface) | u32::from(self.advection) << 1 | u32::from(self.transport) << 2
    }

    /// The layout of `bits`.
    pub fn from_bits(bits: u32) -> Self {
        Self {
            surface: bits & 1 != 0,
            advection: bits & 2 != 0,
            transport: bits & 4 != 0,
        }
    }

    /// Numbers per record.
    pub fn width(self) -> usize {
        FIXED
            + usize::from(self.surface)
            + 2 * usize::from(self.advection)
            + 2 * usize::from(self.transport)
    }
}

/// Appends the records of particles `which` of `p` (in that order) to `out`.
pub fn pack(p: &Particles, layout: Layout, which: &[u32], out: &mut Vec<f64>) {
    out.reserve(which.len() * layout.width());
    for &k in which {
        let k = k as usize;
        let (x, u) = (p.pos[k], p.vel[k]);
        out.extend_from_slice(&[
            f64::from(p.id[k]),
            x.x,
            x.y,
            u.x,
            u.y,
            p.pressure[k],
            p.phi[k],
        ]);
        if layout.surface {
            out.push(if p.surface[k] { 1.0 } else { 0.0 });
        }
        if layout.advection {
            out.extend_from_slice(&[p.advection[k].x, p.advection[k].y]);
        }
        if layout.transport {
            out.extend_from_slice(&[p.transport[k].x, p.transport[k].y]);
        }
    }
}

/// Appends the particles of `records` to `p` (whose layout must be `layout`, or `p` empty).
pub fn unpack(records: &[f64], layout: Layout, p: &mut Particles) -> Result<()> {
    let width = layout.width();
    if !records.len().is_multiple_of(width) || !(p.is_empty() || Layout::of(p) == layout) {
        return Err(Error::Distributed {
            message: format!(
                "particle records: {} numbers for records of {width}, or {:?} appended to {:?}",
                records.len(),
                layout,
                Layout::of(p)
            ),
        });
    }
    for r in records.chunks_exact(width) {
        p.id.push(r[0] as u32);
        p.pos.push(Vec2::new(r[1], r[2]));
        p.vel.push(Vec2::new(r[3], r[4]));
        p.pressure.push(r[5]);
        p.phi.push(r[6]);
        let mut at = FIXED;
        if layout.surface {
            p.surface.push(r[at] != 0.0);
            at += 1;
        }
        if layout.advection {
            p.advection.push(Vec2::new(r[at], r[at + 1]));
            at += 2;
        }
        if layout.transport {
            p.transport.push(Vec2::new(r[at], r[at + 1]));
        }
    }
    Ok(())
}

/// Particles `which` of `p`, in that order (the uniform volume kept).
pub fn select(p: &Particles, which: &[u32]) -> Particles {
    let layout = Layout::of(p);
    let mut records = Vec::new();
    pack(p, layout, which, &mut records);
    let mut out = Particles {
        volume: p.volume,
        ..Default::default()
    };
    unpack(&records, layout, &mut out).expect("records of this layout");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Particles {
        let mut p = Particles::lattice(4, 3, 0.1, Vec2::new(0.0, 0.0));
        for k in 0..p.len() {
            p.vel[k] = Vec2::new(k as f64 / 3.0, -1e-300 * k as f64);
            p.pressure[k] = (k as f64).sqrt();
            p.phi[k] = -(k as f64).exp();
            p.id[k] = 4_000_000_000 - k as u32;
        }
        p
    }

    /// Every field comes back bit for bit, with and without the optional arrays.
    #[test]
    fn records_round_trip_every_field() {
        let mut p = sample();
        let all: Vec<u32> = (0..p.len() as u32).collect();
        assert_eq!(select(&p, &all), p);
        p.surface = (0..p.len()).map(|k| k % 3 == 0).collect();
        p.advection = (0..p.len()).map(|k| Vec2::new(k as f64, 0.1)).collect();
        p.transport = (0..p.len())
            .map(|k| Vec2::new(0.2, k as f64 / 7.0))
            .collect();
        assert_eq!(select(&p, &all), p);
        let reversed: Vec<u32> = all.iter().rev().copied().collect();
        let mut back = select(&p, &reversed);
        back.permute(&reversed);
        assert_eq!(back, p);
        assert_eq!(Layout::from_bits(Layout::of(&p).bits()), Layout::of(&p));
    }

    #[test]
    fn mismatched_records_are_refused() {
        let p = sample();
        let layout = Layout::of(&p);
        let mut out = p.clone();
        let e = unpack(&[0.0; 8], layout, &mut out).unwrap_err().to_string();
        assert!(e.contains("8 numbers for records of 7"), "{e}");
        let with_surface = Layout {
            surface: true,
            ..layout
        };
        assert!(unpack(&[0.0; 8], with_surface, &mut out).is_err());
    }
}
