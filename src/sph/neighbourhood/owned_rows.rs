//! The rows of a rank's configuration (`parallel`): its owned particles', summed in the
//! global order.

use crate::sph::neighbours::Pair;

/// The rows of a rank's configuration ([`Neighbourhood::build_owned`]): its points are its
/// owned particles, then its ghosts.
///
/// [`Neighbourhood::build_owned`]: super::Neighbourhood::build_owned
#[derive(Debug, Clone, Copy)]
pub struct OwnedRows<'a> {
    /// Rows for the first `n` points (the owned particles); the others (ghosts) are
    /// neighbours only.
    pub n: usize,
    /// The global position of every point (owned and ghost; the global row numbers): each
    /// row's fluid neighbours ordered by it, periodic copies of one point as they were, then
    /// its images. The serial rows of the particles in that order are so ordered, and every
    /// sum over a row then adds in the serial order. Mirror images are made particle by
    /// particle: ordered by their parents' global position (each parent's in the order they
    /// were made), they are in the serial order too. Marker tangents' images are made line by
    /// line in the order of a scan of the configuration's cells, whose grid starts at its
    /// points' lower corner on an axis that is not periodic: they stay in the order they were
    /// made, the serial order when the rank holds every particle, and otherwise a sum over a
    /// row may add them in another order than the serial one (the same terms: equal to
    /// rounding).
    pub order: &'a [u64],
}

impl OwnedRows<'_> {
    /// Row `row` (sorted by local index, as every row) in the global order; mirror images
    /// (`by_parent`) by their parents'.
    pub(super) fn order_row(&self, row: &mut [Pair], parent: &[usize], by_parent: bool) {
        let n = self.order.len();
        // stable: the periodic copies of one point keep their order
        row.sort_by_key(|p| {
            let j = p.j as usize;
            match j.checked_sub(n) {
                None => (false, self.order[j], 0),
                Some(m) if by_parent => (true, self.order[parent[m]], m),
                Some(m) => (true, 0, m),
            }
        });
    }
}
