//! Boundaries and the conditions they impose (METHOD.md §8).
//!
//! A boundary is a straight line with an outward unit normal and a kind. The kind says what each
//! field must satisfy there; [`crate::boundary::images`] turns that into image particles. Curved walls
//! (multiple boundary tangents) and free surfaces will be further kinds and geometries here.

use crate::geometry::vec2::Vec2;
use crate::geometry::walls::WallMotion;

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
    /// Rigid wall (no penetration, no slip), its surface moving as `motion` says.
    RigidWall {
        /// Wall motion (dimensionless): its velocity is taken at each image's foot point.
        motion: WallMotion,
    },
    /// Symmetry line: no penetration, zero shear.
    Symmetry,
}

/// A reflection line: a straight boundary (mirror images), or the tangent line at one boundary
/// marker (multiple boundary tangents): the line through `point` with outward unit `normal`.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// A name for messages and output.
    pub name: String,
    /// A point on the line (the marker, for a tangent line).
    pub point: Vec2,
    /// Outward unit normal (pointing out of the fluid).
    pub normal: Vec2,
    /// The physical condition.
    pub kind: BoundaryKind,
    /// Weight of the images made across this line: 1, or 1/2 for a split marker (§7, corners).
    pub weight: f64,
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

    /// The axis of the normal (0 for x, 1 for y) of an axis-aligned line.
    pub fn normal_axis(&self) -> usize {
        if self.normal.x.abs() > 0.5 {
            0
        } else {
            1
        }
    }

    /// True when the normal is along an axis (to round-off).
    pub fn is_axis_aligned(&self) -> bool {
        self.normal.x.abs() < 1e-12 || self.normal.y.abs() < 1e-12
    }

    /// Conditions on `(u_x, u_y)` at the foot point `foot` of an image. `dt_grad_phi` is
    /// `dt grad phi~` there; its tangential part enters `u*` at a rigid wall (§8). A rigid wall
    /// fixes both components, so they stay uncoupled on any line; a symmetry line keeps them
    /// apart only when it is axis-aligned (the case reader refuses other symmetry lines).
    pub fn velocity_bc(&self, set: FieldSet, dt_grad_phi: Vec2, foot: Vec2) -> [ScalarBc; 2] {
        match self.kind {
            BoundaryKind::RigidWall { motion } => {
                let mut value = motion.velocity_at(foot);
                if set == FieldSet::Intermediate {
                    let t = self.normal.perp();
                    value += t * dt_grad_phi.dot(t);
                }
                [ScalarBc::Dirichlet(value.x), ScalarBc::Dirichlet(value.y)]
            }
            BoundaryKind::Symmetry => {
                let na = self.normal_axis();
                let mut bc = [ScalarBc::Neumann(0.0); 2];
                bc[na] = ScalarBc::Dirichlet(0.0);
                bc
            }
        }
    }

    /// Condition on `phi` (and on the pressure `q` of PMII): `dphi/dn = 0` at walls and symmetry.
    pub fn phi_bc(&self) -> ScalarBc {
        ScalarBc::Neumann(0.0)
    }
}
