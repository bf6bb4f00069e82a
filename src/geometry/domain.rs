//! The rectangular box the fluid lives in and which of its axes are periodic.

use crate::geometry::vec2::Vec2;

/// An axis-aligned box `[lo, hi)` with optional periodic wrap per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Lower corner.
    pub lo: Vec2,
    /// Upper corner.
    pub hi: Vec2,
    /// Periodic axes (x, y).
    pub periodic: [bool; 2],
}

impl Domain {
    /// Length of axis `a`.
    pub fn length(&self, a: usize) -> f64 {
        self.hi[a] - self.lo[a]
    }

    /// Wraps a position into the box along the periodic axes.
    pub fn wrap(&self, p: Vec2) -> Vec2 {
        Vec2::new(self.wrap_axis(p.x, 0), self.wrap_axis(p.y, 1))
    }

    /// Coordinate `c` along axis `a` wrapped into the box.
    fn wrap_axis(&self, c: f64, a: usize) -> f64 {
        if !self.periodic[a] {
            return c;
        }
        let c = self.lo[a] + (c - self.lo[a]).rem_euclid(self.length(a));
        if c >= self.hi[a] {
            self.lo[a]
        } else {
            c
        }
    }

    /// The shortest vector `a - b` under the periodic wrap (minimum image).
    pub fn min_image(&self, a: Vec2, b: Vec2) -> Vec2 {
        let d = a - b;
        Vec2::new(self.min_image_axis(d.x, 0), self.min_image_axis(d.y, 1))
    }

    /// Component `d` along axis `ax` of a difference, shortened by whole periods.
    fn min_image_axis(&self, d: f64, ax: usize) -> f64 {
        if !self.periodic[ax] {
            return d;
        }
        let l = self.length(ax);
        d - l * (d / l).round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_min_image() {
        let d = Domain {
            lo: Vec2::new(-1.0, 0.0),
            hi: Vec2::new(0.0, 0.5),
            periodic: [true, false],
        };
        let w = d.wrap(Vec2::new(0.25, 0.3));
        assert!((w.x + 0.75).abs() < 1e-15 && w.y == 0.3);
        let w = d.wrap(Vec2::new(-1.1, 0.7));
        assert!((w.x + 0.1).abs() < 1e-15 && w.y == 0.7);
        let m = d.min_image(Vec2::new(-0.95, 0.1), Vec2::new(-0.05, 0.1));
        assert!((m.x - 0.1).abs() < 1e-12 && m.y == 0.0);
    }
}
