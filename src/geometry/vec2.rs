//! A plane vector with the arithmetic the geometry needs.
//!
//! Every operation keeps the floating-point order of the component formula it stands for
//! (`norm` is `(x * x + y * y).sqrt()`, `a - b` is `(a.x - b.x, a.y - b.y)`), so that code
//! written with it gives the bits the same code wrote by component.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A 2-vector `(x, y)`: a point, a velocity, a gradient, a normal. Component `c` is `v[c]`
/// (0: x, 1: y); in files it is the array `[x, y]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec2 {
    /// First component.
    pub x: f64,
    /// Second component.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2::new(0.0, 0.0);

    /// The vector `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The vector of components `f(0), f(1)` (a per-component formula, x first).
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let x = f(0);
        Vec2::new(x, f(1))
    }

    /// `f` of each component.
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Vec2::new(f(self.x), f(self.y))
    }

    /// Component `c` (0: x, 1: y), as `self[c]`.
    pub fn component(self, c: usize) -> f64 {
        self[c]
    }

    /// Dot product.
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// The z component of the cross product `self x o`.
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// The squared length `x * x + y * y`.
    pub fn norm_squared(self) -> f64 {
        self.dot(self)
    }

    /// Euclidean length `(x * x + y * y).sqrt()` (not `hypot`).
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// The vector turned by +90 degrees.
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }

    /// The unit vector along `self` (`self` must not be zero).
    pub fn unit(self) -> Vec2 {
        self * (1.0 / self.norm())
    }

    /// Both components finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    /// As an array `[x, y]`.
    pub fn to_array(self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// A 2x2 matrix by rows: `m[r][c]` (a velocity gradient `du_r/dx_c`, a gradient correction,
/// the linear part of a velocity map).
pub type Mat2 = [[f64; 2]; 2];

/// The distance from `p` to the segment `a b` (`a != b`).
pub fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.dot(d)).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}

impl From<[f64; 2]> for Vec2 {
    fn from(a: [f64; 2]) -> Self {
        Vec2::new(a[0], a[1])
    }
}

impl From<Vec2> for [f64; 2] {
    fn from(v: Vec2) -> Self {
        [v.x, v.y]
    }
}

impl Index<usize> for Vec2 {
    type Output = f64;
    fn index(&self, c: usize) -> &f64 {
        match c {
            0 => &self.x,
            1 => &self.y,
            _ => panic!("Vec2 component {c} (0 or 1)"),
        }
    }
}

impl IndexMut<usize> for Vec2 {
    fn index_mut(&mut self, c: usize) -> &mut f64 {
        match c {
            0 => &mut self.x,
            1 => &mut self.y,
            _ => panic!("Vec2 component {c} (0 or 1)"),
        }
    }
}

impl Serialize for Vec2 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_array().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Vec2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <[f64; 2]>::deserialize(d).map(Vec2::from)
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl AddAssign for Vec2 {
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl SubAssign for Vec2 {
    fn sub_assign(&mut self, o: Vec2) {
        self.x -= o.x;
        self.y -= o.y;
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, s: f64) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}

impl Div<f64> for Vec2 {
    type Output = Vec2;
    /// `(x / s, y / s)`: a division by component, not a multiplication by `1 / s`.
    fn div(self, s: f64) -> Vec2 {
        Vec2::new(self.x / s, self.y / s)
    }
}

impl Mul<Vec2> for f64 {
    type Output = Vec2;
    fn mul(self, v: Vec2) -> Vec2 {
        v * self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_turns() {
        let (a, b) = (Vec2::new(3.0, 4.0), Vec2::new(-1.0, 2.0));
        assert_eq!(a.dot(b), 5.0);
        assert_eq!(a.cross(b), 10.0);
        assert_eq!(a.norm(), 5.0);
        assert_eq!(a.perp(), Vec2::new(-4.0, 3.0));
        assert_eq!(a + b - 2.0 * b, Vec2::new(4.0, 2.0));
        assert_eq!(<[f64; 2]>::from(-a), [-3.0, -4.0]);
    }

    #[test]
    fn components_and_files() {
        let mut a = Vec2::from_fn(|c| [3.0, 4.0][c]);
        assert_eq!((a[0], a[1], a.component(1)), (3.0, 4.0, 4.0));
        a[1] = -4.0;
        a -= Vec2::new(1.0, 1.0);
        assert_eq!(a, Vec2::new(2.0, -5.0));
        assert_eq!(a.map(f64::abs), Vec2::new(2.0, 5.0));
        assert_eq!(a.norm_squared(), 29.0);
        let json = serde_json::to_string(&a).unwrap();
        assert_eq!(json, "[2.0,-5.0]");
        assert_eq!(serde_json::from_str::<Vec2>(&json).unwrap(), a);
    }
}
