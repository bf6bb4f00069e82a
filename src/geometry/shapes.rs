//! Closed plane shapes that fluid regions are made of, and point-in-shape tests.

use crate::geometry::vec2::Vec2;

/// A closed shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The axis-aligned rectangle `lo <= p <= hi`.
    Rectangle {
        /// Lower-left corner.
        lo: Vec2,
        /// Upper-right corner.
        hi: Vec2,
    },
    /// The disc `|p - centre| <= radius`.
    Circle {
        /// Centre.
        centre: Vec2,
        /// Radius.
        radius: f64,
    },
    /// The ring `inner <= |p - centre| <= outer`.
    Annulus {
        /// Centre.
        centre: Vec2,
        /// Inner radius.
        inner: f64,
        /// Outer radius.
        outer: f64,
    },
    /// A simple polygon through `vertices` (closed: the last joins the first).
    Polygon {
        /// Vertices in order (either orientation).
        vertices: Vec<Vec2>,
    },
}

impl Shape {
    /// True when `p` is inside (points on the outline count as inside).
    pub fn contains(&self, p: Vec2) -> bool {
        match self {
            Shape::Rectangle { lo, hi } => p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y,
            Shape::Circle { centre, radius } => (p - *centre).norm() <= *radius,
            Shape::Annulus {
                centre,
                inner,
                outer,
            } => {
                let r = (p - *centre).norm();
                r >= *inner && r <= *outer
            }
            Shape::Polygon { vertices } => winding_number(vertices, p) != 0,
        }
    }

    /// The bounding box `(lo, hi)`.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        match self {
            Shape::Rectangle { lo, hi } => (*lo, *hi),
            Shape::Circle { centre, radius: r }
            | Shape::Annulus {
                centre, outer: r, ..
            } => (*centre - Vec2::new(*r, *r), *centre + Vec2::new(*r, *r)),
            Shape::Polygon { vertices } => bounds_of(vertices),
        }
    }
}

/// The bounding box of a point set.
pub fn bounds_of(points: &[Vec2]) -> (Vec2, Vec2) {
    let inf = f64::INFINITY;
    points.iter().fold(
        (Vec2::new(inf, inf), Vec2::new(-inf, -inf)),
        |(lo, hi), p| {
            (
                Vec2::new(lo.x.min(p.x), lo.y.min(p.y)),
                Vec2::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        },
    )
}

/// Signed area of a closed polygon (positive when counter-clockwise).
pub fn signed_area(vertices: &[Vec2]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|i| vertices[i].cross(vertices[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// Winding number of the closed polygon around `p` (0 outside). Points on an edge count as
/// inside.
fn winding_number(vertices: &[Vec2], p: Vec2) -> i32 {
    let n = vertices.len();
    let mut w = 0;
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let side = (b - a).cross(p - a);
        if side == 0.0 && (p - a).dot(p - b) <= 0.0 {
            return 1;
        }
        if a.y <= p.y {
            if b.y > p.y && side > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && side < 0.0 {
            w -= 1;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn point_in_shape() {
        let ring = Shape::Annulus {
            centre: v(0.0, 0.0),
            inner: 1.0,
            outer: 2.0,
        };
        assert!(ring.contains(v(1.5, 0.0)) && !ring.contains(v(0.5, 0.0)));
        assert!(!ring.contains(v(2.1, 0.0)));
        // an L-shaped polygon, clockwise
        let l = [
            v(0., 0.),
            v(0., 2.),
            v(1., 2.),
            v(1., 1.),
            v(2., 1.),
            v(2., 0.),
        ];
        let poly = Shape::Polygon {
            vertices: l.to_vec(),
        };
        assert!(poly.contains(v(0.5, 1.5)) && poly.contains(v(1.5, 0.5)));
        assert!(!poly.contains(v(1.5, 1.5)) && !poly.contains(v(-0.1, 0.5)));
        assert!(poly.contains(v(2.0, 0.5)), "on an edge");
        assert_eq!(signed_area(&l), -3.0);
        assert_eq!(poly.bounds(), (v(0., 0.), v(2., 2.)));
    }
}
