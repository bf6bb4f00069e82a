//! Moving particles at open boundaries (step (0'), `Simulation::step`): the particles an
//! inflow's flux brought in over the last step are created, and those that would cross an inflow
//! or come within a quarter spacing of an outflow within the coming step are removed
//! (docs/cases.md, `condition = "inflow"`).
//!
//! Each inflow segment is cut into columns of width `w` close to `dx`. A column holds the depth
//! `s` (inward from the boundary) of its last particle, as if that particle were the front row
//! of a lattice behind the boundary moving in with the inflow's normal speed: `s` grows by
//! `u(x_f, t^{n+1/2}) . n dt` per step, and each time it reaches `dx^2 / w` a particle is
//! created at depth `s - dx^2 / w`, one particle of volume `dx^2` for each `dx^2` of inflow
//! through the column. The images of the inflow give the operators their full support next to
//! the boundary as they do for fixed particles.

use crate::geometry::vec2::Vec2;
use crate::geometry::walls::{InflowProfile, Wall, WallCondition};
use crate::sph::particles::Particles;

/// How close to an outflow a particle leaves, in spacings (one step ahead at its velocity,
/// [`OpenBoundaries::exchange`]), so that none stands on its own image: with particles left
/// until they crossed the line the outer iterations of Lagrangian particles with mirror images
/// did not converge in the first step (N = 10 to 40, cfl 0.5). Particles enter where their
/// lattice site crosses the inflow: entering a quarter spacing deeper made the Lagrangian
/// channel's velocity error 3 times larger at N = 40 (7.8e-3 against 2.6e-3).
const EXIT_DEPTH: f64 = 0.25;

/// One straight piece of an open boundary.
#[derive(Debug, Clone, PartialEq)]
struct OpenSegment {
    from: Vec2,
    /// Unit vector from `from` along the segment.
    along: Vec2,
    length: f64,
    /// Unit normal pointing into the fluid.
    inward: Vec2,
    /// A particle closer to the line than this has left (0 at an inflow, [`EXIT_DEPTH`]
    /// spacings at an outflow).
    exit_depth: f64,
}

impl OpenSegment {
    /// The depth of `p` (inward distance from the line) when `p` lies across the segment (its
    /// foot point within `margin` of the segment's ends).
    fn depth(&self, p: Vec2, margin: f64) -> Option<f64> {
        let d = p - self.from;
        let s = d.dot(self.along);
        (-margin..=self.length + margin)
            .contains(&s)
            .then(|| d.dot(self.inward))
    }
}

/// One column of an inflow segment: where its particles enter.
#[derive(Debug, Clone, PartialEq)]
struct InflowColumn {
    /// Its foot point on the boundary (the column's middle).
    foot: Vec2,
    /// Its segment in [`OpenBoundaries::segments`].
    segment: usize,
    /// The depth between two particles entering it: `dx^2 / width`.
    spacing: f64,
    profile: InflowProfile,
}

/// The open boundaries of a case with moving particles (fixed data).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenBoundaries {
    segments: Vec<OpenSegment>,
    columns: Vec<InflowColumn>,
    dx: f64,
}

/// The state of the inflows: each column's last particle depth, and the next identity to give.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InflowState {
    /// Per inflow column, the depth of the last particle it created (or of the front row of the
    /// initial fill).
    pub depth: Vec<f64>,
    /// The identity of the next particle created.
    pub next_id: u32,
}

impl OpenBoundaries {
    /// The open pieces of `walls` (none: `None`), their fluid side being the side of the
    /// particles `pos` next to them.
    pub fn from_walls(walls: &[Wall], pos: &[Vec2], dx: f64) -> Option<Self> {
        let mut open = Self {
            segments: Vec::new(),
            columns: Vec::new(),
            dx,
        };
        for wall in walls.iter().filter(|w| w.condition.is_open()) {
            for (from, to) in wall.shape.segments().unwrap_or_default() {
                open.add_segment(from, to, &wall.condition, pos);
            }
        }
        (!open.segments.is_empty()).then_some(open)
    }

    fn add_segment(&mut self, from: Vec2, to: Vec2, condition: &WallCondition, pos: &[Vec2]) {
        let length = (to - from).norm();
        let along = (to - from) / length;
        let left = along.perp();
        let exit_depth = match condition {
            WallCondition::Inflow(_) => 0.0,
            _ => EXIT_DEPTH * self.dx,
        };
        let probe = OpenSegment {
            from,
            along,
            length,
            inward: left,
            exit_depth,
        };
        // the fluid side: where the particles within two spacings of the segment are
        let side: f64 = (pos.iter())
            .filter_map(|&p| probe.depth(p, 0.0))
            .filter(|d| d.abs() < 2.0 * self.dx)
            .map(f64::signum)
            .sum();
        let inward = if side >= 0.0 { left } else { -left };
        let segment = self.segments.len();
        self.segments.push(OpenSegment { inward, ..probe });
        let WallCondition::Inflow(profile) = condition else {
            return;
        };
        let count = (length / self.dx).round().max(1.0) as usize;
        let width = length / count as f64;
        for k in 0..count {
            self.columns.push(InflowColumn {
                foot: from + along * ((k as f64 + 0.5) * width),
                segment,
                spacing: self.dx * self.dx / width,
                profile: profile.clone(),
            });
        }
    }

    /// The columns' depths in the initial fill `pos`: the depth of the particle nearest the
    /// boundary in each column (half a spacing where the column holds none).
    pub fn initial_state(&self, pos: &[Vec2]) -> InflowState {
        let depth = (self.columns.iter())
            .map(|c| {
                let front = (pos.iter())
                    .filter(|&&p| self.in_column(c, p))
                    .map(|&p| (p - c.foot).dot(self.segments[c.segment].inward))
                    .filter(|&d| d >= 0.0)
                    .fold(f64::INFINITY, f64::min);
                if front.is_finite() {
                    front.min(c.spacing)
                } else {
                    0.5 * c.spacing
                }
            })
            .collect();
        InflowState {
            depth,
            next_id: pos.len() as u32,
        }
    }

    /// Whether `p` lies in column `c`'s strip (within half its width of the foot, along).
    fn in_column(&self, c: &InflowColumn, p: Vec2) -> bool {
        let seg = &self.segments[c.segment];
        let width = self.dx * self.dx / c.spacing;
        (p - c.foot).dot(seg.along).abs() <= 0.5 * width
    }

    /// Whether `p` has left the fluid through an open boundary (or is about to leave through
    /// an outflow: a quarter spacing, one step ahead).
    pub fn is_outside(&self, p: Vec2) -> bool {
        let margin = 0.5 * self.dx;
        (self.segments.iter()).any(|s| s.depth(p, margin).is_some_and(|d| d < s.exit_depth))
    }

    /// At `t + dt`, after the step from `t`, before the next one of `ahead`: removes the
    /// particles that would leave through an open boundary within `ahead` at their velocity
    /// (so that none is past one, or on its own image, in the next step's configurations) and
    /// creates those the inflows brought in over the last step (velocity: the inflow's at
    /// `t + dt`; pressure and `phi`: the nearest particle's). Returns `(removed, created)`.
    pub fn exchange(
        &self,
        particles: &mut Particles,
        state: &mut InflowState,
        ((t, dt), ahead): ((f64, f64), f64),
    ) -> (usize, usize) {
        let p = &*particles;
        let kept: Vec<u32> = (0..p.len())
            .filter(|&k| !self.is_outside(p.pos[k] + p.vel[k] * ahead))
            .map(|k| k as u32)
            .collect();
        let removed = particles.len() - kept.len();
        if removed > 0 {
            particles.permute(&kept);
        }
        let entering = self.entering(&mut state.depth, (t, dt));
        if entering.is_empty() {
            return (removed, 0);
        }
        let near = self.near_inflows(&particles.pos);
        for (c, pos) in &entering {
            let vel = self.columns[*c]
                .profile
                .velocity_at(self.columns[*c].foot, t + dt);
            let from = nearest(&particles.pos, &near, *pos);
            particles.push_entering(*pos, vel, state.next_id, from);
            state.next_id += 1;
        }
        (removed, entering.len())
    }

    /// Advances each column's depth by the inflow's normal speed at `t + dt/2` over `dt`; the
    /// `(column, position)` of each particle that enters.
    fn entering(&self, depth: &mut [f64], (t, dt): (f64, f64)) -> Vec<(usize, Vec2)> {
        let mut entering = Vec::new();
        for (k, (c, s)) in self.columns.iter().zip(depth.iter_mut()).enumerate() {
            let inward = self.segments[c.segment].inward;
            *s += c.profile.velocity_at(c.foot, t + 0.5 * dt).dot(inward) * dt;
            while *s >= c.spacing {
                *s -= c.spacing;
                entering.push((k, c.foot + inward * *s));
            }
        }
        entering
    }

    /// The particles within three spacings of an inflow (the candidates a new particle takes
    /// its pressure from).
    fn near_inflows(&self, pos: &[Vec2]) -> Vec<usize> {
        let mut inflows: Vec<usize> = self.columns.iter().map(|c| c.segment).collect();
        inflows.dedup();
        (0..pos.len())
            .filter(|&k| {
                inflows.iter().any(|&s| {
                    let d = self.segments[s].depth(pos[k], self.dx);
                    d.is_some_and(|d| (0.0..3.0 * self.dx).contains(&d))
                })
            })
            .collect()
    }

    /// Number of inflow columns.
    pub fn columns(&self) -> usize {
        self.columns.len()
    }
}

/// The particle of `candidates` nearest `p` (`None`: no candidate).
fn nearest(pos: &[Vec2], candidates: &[usize], p: Vec2) -> Option<usize> {
    (candidates.iter().copied()).min_by(|&a, &b| {
        let (da, db) = ((pos[a] - p).norm(), (pos[b] - p).norm());
        da.total_cmp(&db)
    })
}

#[cfg(test)]
mod tests;
