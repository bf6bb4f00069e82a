//! The preconditioners of the three systems of a step (viscous x, viscous y, pressure) and when
//! they are rebuilt.
//!
//! Within a step every factor serves all outer iterations (the configuration changes little
//! between them; PCG and BiCGSTAB converge with any fixed preconditioner). With frozen particles
//! the factors serve every step. With moving particles incomplete factorisations are rebuilt each
//! step (they are cheap); a multigrid hierarchy, whose setup costs several solves, is kept across
//! steps when `solver.reuse_hierarchy` is set, and rebuilt once a solve with it needs more than
//! [`REBUILD_GROWTH`] times (plus [`REBUILD_SLACK`]) the iterations its first solve would have
//! needed for the same reduction of the residual: the particles have moved enough that the old
//! coarse levels no longer fit. The comparison is per unit of `ln(r_0 / r)`, not per solve:
//! a warm-started solve of a nearly zero component (Poiseuille's `v`) converges in 0-2
//! iterations, and a later solve of 9 iterations for more digits set off a rebuild at nearly
//! every step (issue 24's extra builds). The solution is unchanged either way (the Krylov
//! tolerance is on the current matrix).

use crate::linalg::krylov::Factor;

/// Iteration growth that triggers the rebuild of a kept hierarchy.
pub const REBUILD_GROWTH: f64 = 1.3;
/// Iterations allowed above the growth before a rebuild (small counts vary by one or two).
pub const REBUILD_SLACK: usize = 2;

/// A factor and the convergence rate of its first solve.
#[derive(Debug, Clone)]
pub struct KeptFactor {
    /// The factor or hierarchy.
    pub factor: Factor,
    /// Iterations per unit of `ln(r_0 / r)` in the first solve with it that iterated (`None`
    /// before it).
    pub first_rate: Option<f64>,
}

/// What a solve did, as the rebuild rule reads it.
#[derive(Debug, Clone, Copy)]
pub struct SolveEffort {
    /// Krylov iterations.
    pub iterations: usize,
    /// `ln(r_0 / r)`: the residual's reduction from the starting guess.
    pub reduction: f64,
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

    /// The particles re-sorted (new particle `k` is old `order[k]`): multigrid hierarchies are
    /// carried over to the new order ([`Factor::renumbered`]: no new set-up, the rate of their
    /// first solve kept), the other factors dropped.
    pub fn renumber(&mut self, order: &[u32]) {
        for slot in &mut self.slots {
            *slot = slot.take().and_then(|kept| {
                let factor = kept.factor.renumbered(order)?;
                Some(KeptFactor { factor, ..kept })
            });
        }
    }

    /// Drops every factor (the particle count changed).
    pub fn clear(&mut self) {
        self.slots = Default::default();
    }

    /// The factor of `system`, if any.
    pub fn get(&self, system: System) -> Option<&KeptFactor> {
        self.slots[system.index()].as_ref()
    }

    /// Sets the factor of `system` (a fresh one: no solve with it yet).
    pub fn insert(&mut self, system: System, factor: Factor) {
        let first_rate = None;
        self.slots[system.index()] = Some(KeptFactor { factor, first_rate });
    }

    /// The factor of `system`, if any, taken out for a solve.
    pub fn take(&mut self, system: System) -> Option<KeptFactor> {
        self.slots[system.index()].take()
    }

    /// Puts back the factor of `system` after a solve that took `effort`, unless it has become
    /// too slow (then the next solve rebuilds it). A solve that did not iterate, or did not
    /// reduce its residual, says nothing about the factor.
    pub fn put_back(&mut self, system: System, mut kept: KeptFactor, effort: SolveEffort) {
        let SolveEffort {
            iterations,
            reduction,
        } = effort;
        if iterations > 0 && reduction.is_finite() && reduction > 0.0 {
            let rate = iterations as f64 / reduction;
            match kept.first_rate {
                None => kept.first_rate = Some(rate),
                Some(first) => {
                    let limit = REBUILD_GROWTH * first * reduction + REBUILD_SLACK as f64;
                    if iterations as f64 > limit {
                        return;
                    }
                }
            }
        }
        self.slots[system.index()] = Some(kept);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::csr::Csr;
    use crate::linalg::krylov::Preconditioner;

    fn store_with_one() -> (FactorStore, KeptFactor) {
        let a = Csr::from_rows((0..4).map(|i| vec![(i, 2.0)]).collect());
        let factor = Factor::new(&a, true, Preconditioner::Ic0).unwrap();
        let kept = KeptFactor {
            factor,
            first_rate: None,
        };
        (FactorStore::new(true), kept)
    }

    fn effort(iterations: usize, digits: f64) -> SolveEffort {
        SolveEffort {
            iterations,
            reduction: digits * std::f64::consts::LN_10,
        }
    }

    /// The rebuild rule compares iterations per digit gained: a first solve of 1 iteration for
    /// 1 digit, then 9 for 9 digits, keeps the factor (the old per-solve rule, 1.3 x 1 + 2,
    /// dropped it); 14 iterations for 9 digits (> 1.3 x 9 + 2) drop it; a solve that did not
    /// iterate sets no baseline.
    #[test]
    fn a_factor_is_rebuilt_when_its_rate_falls_not_its_count() {
        let (mut store, kept) = store_with_one();
        store.put_back(System::Pressure, kept, effort(0, 0.0));
        let kept = store.take(System::Pressure).expect("kept");
        assert_eq!(kept.first_rate, None);
        store.put_back(System::Pressure, kept, effort(1, 1.0));
        let kept = store.take(System::Pressure).expect("kept");
        store.put_back(System::Pressure, kept, effort(9, 9.0));
        let kept = store
            .take(System::Pressure)
            .expect("still kept at the same rate");
        store.put_back(System::Pressure, kept, effort(14, 9.0));
        assert!(
            store.take(System::Pressure).is_none(),
            "a slower rate drops it"
        );
    }
}
