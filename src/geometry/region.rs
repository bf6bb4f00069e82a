//! Fluid regions: shapes added and subtracted in order, and the square lattice that fills them.

use crate::geometry::domain::Domain;
use crate::geometry::shapes::Shape;
use crate::geometry::vec2::Vec2;

/// Whether a shape adds fluid or removes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operation {
    /// Union with what came before.
    Add,
    /// Difference from what came before.
    Subtract,
}

/// A fluid region: `(shape, operation)` applied in order to the empty set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Region {
    /// The parts, in order.
    pub parts: Vec<(Shape, Operation)>,
}

impl Region {
    /// True when `p` is in the region.
    pub fn contains(&self, p: Vec2) -> bool {
        self.parts
            .iter()
            .fold(false, |inside, (shape, op)| match op {
                Operation::Add => inside || shape.contains(p),
                Operation::Subtract => inside && !shape.contains(p),
            })
    }

    /// The nodes of the square lattice of spacing `dx` inside the region. The lattice has its
    /// nodes at `domain.lo + ((i + 1/2) dx, (j + 1/2) dx)`, so a wall on a face of the box (or on
    /// any line `domain.lo + m dx`) lies half a spacing from the nearest row, as in METHOD.md §9.
    pub fn fill(&self, domain: &Domain, dx: f64) -> Vec<Vec2> {
        let count = |a: usize| ((domain.length(a) / dx) + 1e-9).floor() as usize;
        let (nx, ny) = (count(0), count(1));
        let lo = domain.lo;
        (0..ny)
            .flat_map(|j| (0..nx).map(move |i| lo + Vec2::new(i as f64 + 0.5, j as f64 + 0.5) * dx))
            .filter(|&p| self.contains(p))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_a_hole_holds_the_lattice_nodes_outside_the_hole() {
        let domain = Domain {
            lo: Vec2::new(0.0, 0.0),
            hi: Vec2::new(1.0, 1.0),
            periodic: [true, true],
        };
        let region = Region {
            parts: vec![
                (
                    Shape::Rectangle {
                        lo: Vec2::new(0.0, 0.0),
                        hi: Vec2::new(1.0, 1.0),
                    },
                    Operation::Add,
                ),
                (
                    Shape::Circle {
                        centre: Vec2::new(0.5, 0.5),
                        radius: 0.25,
                    },
                    Operation::Subtract,
                ),
            ],
        };
        let n = 40;
        let pts = region.fill(&domain, 1.0 / n as f64);
        assert!(pts.iter().all(|p| (*p - Vec2::new(0.5, 0.5)).norm() > 0.25));
        // the count approaches the area 1 - pi/16 times n^2
        let area = pts.len() as f64 / (n * n) as f64;
        assert!(
            (area - (1.0 - std::f64::consts::PI / 16.0)).abs() < 0.01,
            "{area}"
        );
        assert!((pts[0].x - 0.0125).abs() < 1e-15 && (pts[0].y - 0.0125).abs() < 1e-15);
    }
}
