//! The preconditioners of the three systems of a step (viscous x, viscous y, pressure) and when
//! they are rebuilt.
//!
//! Within a step every factor serves all outer iterations (the configuration changes little
//! between them; PCG and BiCGSTAB converge with any fixed preconditioner). With frozen particles
//! the factors serve every step. With moving particles incomplete factorisations are rebuilt each
//! step (they are cheap); a multigrid hierarchy, whose setup costs several solves, is kept across
//! steps when `solver.reuse_hierarchy` is set, and rebuilt once a solve with it needs more than
//! [`REBUILD_GROWTH`] times (plus [`REBUILD_SLACK`]) the iterations of its first solve: the
//! particles have moved enough that the old coarse levels no longer fit. The solution is
//! unchanged either way (the Krylov tolerance is on the current matrix).

use crate::linalg::krylov::Factor;

/// Iteration growth that triggers the rebuild of a kept hierarchy.
pub const REBUILD_GROWTH: f64 = 1.3;
/// Iterations allowed above the growth before a rebuild (small counts vary by one or two).
pub const REBUILD_SLACK: usize = 2;

/// A factor and the iterations of its first solve.
#[derive(Debug, Clone)]
pub struct Kept {
    /// The factor or hierarchy.
    pub factor: Factor,
    /// Iterations of the first solve with it (`None` before it).
    pub first_iterations: Option<usize>,
}

/// The factors of the three systems.
#[derive(Debug, Clone, Default)]
pub struct Preconditioners {
    slots: [Option<Kept>; 3],
    /// Keep multigrid hierarchies across steps (moving particles).
    pub reuse_hierarchy: bool,
}

impl Preconditioners {
    /// No factors; hierarchies kept across steps if `reuse_hierarchy`.
    pub fn new(reuse_hierarchy: bool) -> Self {
        Self {
            slots: Default::default(),
            reuse_hierarchy,
        }
    }

    /// A new configuration at the start of a step: incomplete factorisations are dropped,
    /// hierarchies too unless they are reused.
    pub fn new_configuration(&mut self) {
        for slot in &mut self.slots {
            let keep = self.reuse_hierarchy
                && matches!(
                    slot,
                    Some(Kept {
                        factor: Factor::Multigrid { .. },
                        ..
                    })
                );
            if !keep {
                *slot = None;
            }
        }
    }

    /// Drops every factor (the particle order or count changed).
    pub fn clear(&mut self) {
        self.slots = Default::default();
    }

    /// The factor of `slot`, if any, taken out for a solve.
    pub fn take(&mut self, slot: usize) -> Option<Kept> {
        self.slots[slot].take()
    }

    /// Puts back the factor of `slot` after a solve of `iterations`, unless it has become too
    /// slow (then the next solve rebuilds it).
    pub fn put_back(&mut self, slot: usize, mut kept: Kept, iterations: usize) {
        match kept.first_iterations {
            None => kept.first_iterations = Some(iterations),
            Some(first) => {
                let limit = REBUILD_GROWTH * first as f64 + REBUILD_SLACK as f64;
                if iterations as f64 > limit {
                    return;
                }
            }
        }
        self.slots[slot] = Some(kept);
    }
}
