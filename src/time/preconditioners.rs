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
pub struct KeptFactor {
    /// The factor or hierarchy.
    pub factor: Factor,
    /// Iterations of the first solve with it (`None` before it).
    pub first_iterations: Option<usize>,
}

/// The three linear systems of a step, each with its own kept factor (and, for fixed particles,
/// its kept matrix).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum System {
    /// (5.1) for `u*_x` (or both components when the images mix them).
    ViscousX,
    /// (5.1) for `u*_y`.
    ViscousY,
    /// (5.2) for `phi`.
    Pressure,
    /// The transposed pinned pressure matrix (`time::compatibility`).
    PressureAdjoint,
}

impl System {
    /// The viscous system of velocity component `c` (0 or 1).
    pub fn viscous(c: usize) -> Self {
        [System::ViscousX, System::ViscousY][c]
    }

    /// Its index among the three.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The store of the three systems' factors (`Preconditioner` is the menu choice, `Factor` one
/// factorisation).
#[derive(Debug, Clone, Default)]
pub struct FactorStore {
    slots: [Option<KeptFactor>; 4],
    /// Keep multigrid hierarchies across steps (moving particles).
    pub reuse_hierarchy: bool,
}

impl FactorStore {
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
                    Some(KeptFactor {
                        factor: Factor::Multigrid { .. },
                        ..
                    })
                );
            if !keep {
                *slot = None;
            }
        }
    }

    /// Drops the multigrid hierarchies kept across steps (`reuse_hierarchy`): at a checkpoint,
    /// which does not store them, so a run restarted there builds the same ones afresh.
    pub fn drop_kept_hierarchies(&mut self) {
        if !self.reuse_hierarchy {
            return;
        }
        for slot in &mut self.slots {
            if matches!(
                slot,
                Some(KeptFactor {
                    factor: Factor::Multigrid { .. },
                    ..
                })
            ) {
                *slot = None;
            }
        }
    }

    /// Drops every factor (the particle order or count changed).
    pub fn clear(&mut self) {
        self.slots = Default::default();
    }

    /// The factor of `system`, if any.
    pub fn get(&self, system: System) -> Option<&KeptFactor> {
        self.slots[system.index()].as_ref()
    }

    /// Sets the factor of `system` (a fresh one: no solve with it yet).
    pub fn insert(&mut self, system: System, factor: Factor) {
        let first_iterations = None;
        self.slots[system.index()] = Some(KeptFactor {
            factor,
            first_iterations,
        });
    }

    /// The factor of `system`, if any, taken out for a solve.
    pub fn take(&mut self, system: System) -> Option<KeptFactor> {
        self.slots[system.index()].take()
    }

    /// Puts back the factor of `system` after a solve of `iterations`, unless it has become too
    /// slow (then the next solve rebuilds it).
    pub fn put_back(&mut self, system: System, mut kept: KeptFactor, iterations: usize) {
        match kept.first_iterations {
            None => kept.first_iterations = Some(iterations),
            Some(first) => {
                let limit = REBUILD_GROWTH * first as f64 + REBUILD_SLACK as f64;
                if iterations as f64 > limit {
                    return;
                }
            }
        }
        self.slots[system.index()] = Some(kept);
    }
}
