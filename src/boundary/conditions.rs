//! Boundaries and the conditions they impose (METHOD.md §8).
//!
//! A boundary is a straight line with an outward unit normal and a kind. The kind says what each
//! field must satisfy there; [`crate::boundary::images`] turns that into image particles. Curved walls
//! (multiple boundary tangents) and free surfaces will be further kinds and geometries here.

use crate::geometry::vec2::Vec2;

/// A condition on one scalar field at a boundary point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScalarBc {
    /// `f = value` on the boundary: image value `2 value - f`.
    Dirichlet(f64),
    /// `df/dn = gradient` (outward normal): image value `f + 2 r gradient`.
    Neumann(f64),
}

impl ScalarBc {
    /// The image value as `(sign, offset)`: `f' = sign f + offset`, for a point at distance `r`.
    pub fn affine(self, r: f64) -> (f64, f64) {
        match self {
            ScalarBc::Dirichlet(v) => (-1.0, 2.0 * v),
            ScalarBc::Neumann(g) => (1.0, 2.0 * r * g),
        }
    }
}

/// What a boundary is, physically.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundaryKind {
    /// Rigid wall moving with `velocity` (no penetration, no slip).
    RigidWall {
        /// Wall velocity (dimensionless).
        velocity: [f64; 2],
    },
    /// Symmetry line: no penetration, zero shear.
    Symmetry,
}

/// A straight boundary: the line through `point` with outward unit `normal`.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// A name for messages and output.
    pub name: String,
    /// A point on the line.
    pub point: Vec2,
    /// Outward unit normal (pointing out of the fluid).
    pub normal: Vec2,
    /// The physical condition.
    pub kind: BoundaryKind,
}

/// Which fields the image values are for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldSet {
    /// The velocity `u^n` or `u^{n+1}` itself: `u = U_wall` at a rigid wall.
    Velocity,
    /// The intermediate velocity `u*`, with the tangential correction `dt dphi/dt` of §8.
    Intermediate,
}

impl Boundary {
    /// Signed distance of `p` from the line, positive on the fluid side.
    pub fn inside_distance(&self, p: [f64; 2]) -> f64 {
        -(Vec2::from(p) - self.point).dot(self.normal)
    }

    /// The mirror image of `p` across the line.
    pub fn reflect(&self, p: [f64; 2]) -> [f64; 2] {
        let d = self.inside_distance(p);
        (Vec2::from(p) + self.normal * (2.0 * d)).to_array()
    }

    /// The axis of the normal (0 for x, 1 for y). Straight walls are axis-aligned for now, so
    /// that each velocity component keeps its own system (METHOD.md §5).
    pub fn normal_axis(&self) -> usize {
        if self.normal.x.abs() > 0.5 {
            0
        } else {
            1
        }
    }

    /// Conditions on `(u_x, u_y)`. `tangential_extra` is `dt dphi~/dt` at the foot point, used
    /// only for `u*` at a rigid wall.
    pub fn velocity_bc(&self, set: FieldSet, tangential_extra: f64) -> [ScalarBc; 2] {
        let na = self.normal_axis();
        let ta = 1 - na;
        let mut bc = [ScalarBc::Neumann(0.0); 2];
        match self.kind {
            BoundaryKind::RigidWall { velocity } => {
                bc[na] = ScalarBc::Dirichlet(velocity[na]);
                let extra = if set == FieldSet::Intermediate {
                    tangential_extra
                } else {
                    0.0
                };
                bc[ta] = ScalarBc::Dirichlet(velocity[ta] + extra);
            }
            BoundaryKind::Symmetry => {
                bc[na] = ScalarBc::Dirichlet(0.0);
                bc[ta] = ScalarBc::Neumann(0.0);
            }
        }
        bc
    }

    /// Condition on `phi` (and on the pressure `q` of PMII): `dphi/dn = 0` at walls and symmetry.
    pub fn phi_bc(&self) -> ScalarBc {
        ScalarBc::Neumann(0.0)
    }
}
