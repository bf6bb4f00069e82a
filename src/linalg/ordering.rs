//! Fill-reducing orderings for sparse Cholesky: nested dissection by breadth-first level
//! structures (George 1973; George & Liu, *Computer Solution of Large Sparse Positive Definite
//! Systems*, 1981, ch. 8). A part of the graph is split by the middle level of a level structure
//! rooted at a pseudo-peripheral node: the levels before it and after it are no longer
//! connected, are ordered first (recursively), and the separating level comes last. On the
//! planar graphs of particle neighbourhoods this gives `O(N log N)` fill.

use crate::linalg::csr::Csr;

/// Parts this small are ordered as they are (no further dissection).
const LEAF: usize = 64;

/// A permutation `perm` (new index -> old index) of the unknowns of the symmetric pattern `a`
/// by nested dissection.
pub fn nested_dissection(a: &Csr) -> Vec<usize> {
    let n = a.n();
    let mut order = Vec::with_capacity(n);
    // part[i]: the id of the part node i currently belongs to (usize::MAX once ordered)
    let mut part = vec![0usize; n];
    let mut scratch = Levels::new(n);
    // a stack of parts to order; separators are pushed before their halves and emitted after
    let mut stack = vec![Task::Split(0, (0..n).collect())];
    let mut next_id = 1;
    while let Some(task) = stack.pop() {
        match task {
            Task::Emit(nodes) => {
                for &v in &nodes {
                    part[v] = usize::MAX;
                }
                order.extend(nodes);
            }
            Task::Split(id, nodes) if nodes.len() <= LEAF => {
                debug_assert!(nodes.iter().all(|&v| part[v] == id));
                stack.push(Task::Emit(nodes));
            }
            Task::Split(id, nodes) => {
                let (first, second, separator) = scratch.bisect(a, &part, id, &nodes);
                stack.push(Task::Emit(separator));
                for half in [second, first] {
                    if half.is_empty() {
                        continue;
                    }
                    for &v in &half {
                        part[v] = next_id;
                    }
                    stack.push(Task::Split(next_id, half));
                    next_id += 1;
                }
            }
        }
    }
    debug_assert_eq!(order.len(), n);
    order
}

enum Task {
    /// Dissect the part with this id and these nodes.
    Split(usize, Vec<usize>),
    /// Append these nodes to the order.
    Emit(Vec<usize>),
}

/// Breadth-first search restricted to one part, with reusable buffers.
struct Levels {
    level: Vec<usize>,
    queue: Vec<usize>,
}

const UNSEEN: usize = usize::MAX;

impl Levels {
    fn new(n: usize) -> Self {
        Self {
            level: vec![UNSEEN; n],
            queue: Vec::with_capacity(n),
        }
    }

    /// Level structure from `root` within part `id`: fills `queue` in BFS order and `level`;
    /// returns the number of levels.
    fn search(&mut self, a: &Csr, part: &[usize], id: usize, root: usize) -> usize {
        self.queue.clear();
        self.queue.push(root);
        self.level[root] = 0;
        let mut head = 0;
        while head < self.queue.len() {
            let v = self.queue[head];
            head += 1;
            let next = self.level[v] + 1;
            for &w in a.row(v).0 {
                let w = w as usize;
                if part[w] == id && self.level[w] == UNSEEN {
                    self.level[w] = next;
                    self.queue.push(w);
                }
            }
        }
        self.queue.last().map_or(0, |&v| self.level[v] + 1)
    }

    fn forget(&mut self) {
        for &v in &self.queue {
            self.level[v] = UNSEEN;
        }
    }

    /// Splits `nodes` (part `id`) into two halves and the level separating them. A part that is
    /// not connected is split into the component of its first node and the rest, with an empty
    /// separator.
    fn bisect(
        &mut self,
        a: &Csr,
        part: &[usize],
        id: usize,
        nodes: &[usize],
    ) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        // pseudo-peripheral root: restart from a node of the last level while the depth grows
        let mut root = nodes[0];
        let mut depth = self.search(a, part, id, root);
        for _ in 0..4 {
            let far = *self.queue.last().expect("root");
            self.forget();
            let d = self.search(a, part, id, far);
            if d <= depth {
                self.forget();
                depth = self.search(a, part, id, root);
                break;
            }
            (root, depth) = (far, d);
        }
        if self.queue.len() < nodes.len() {
            let component = self.queue.clone();
            let rest = nodes
                .iter()
                .copied()
                .filter(|&v| self.level[v] == UNSEEN)
                .collect();
            self.forget();
            return (component, rest, Vec::new());
        }
        // the level where half of the part has been reached separates the two halves
        let half = self.queue[nodes.len() / 2];
        let middle = self.level[half].max(1).min(depth.saturating_sub(2).max(1));
        let (mut first, mut second, mut separator) = (Vec::new(), Vec::new(), Vec::new());
        for &v in &self.queue {
            match self.level[v].cmp(&middle) {
                std::cmp::Ordering::Less => first.push(v),
                std::cmp::Ordering::Equal => separator.push(v),
                std::cmp::Ordering::Greater => second.push(v),
            }
        }
        self.forget();
        (first, second, separator)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The five-point Laplacian pattern of an `m x m` grid.
    pub(crate) fn grid(m: usize) -> Csr {
        let rows = (0..m * m)
            .map(|k| {
                let (i, j) = (k % m, k / m);
                let mut row = vec![(k as u32, 4.0)];
                if i > 0 {
                    row.push((k as u32 - 1, -1.0));
                }
                if i + 1 < m {
                    row.push((k as u32 + 1, -1.0));
                }
                if j > 0 {
                    row.push(((k - m) as u32, -1.0));
                }
                if j + 1 < m {
                    row.push(((k + m) as u32, -1.0));
                }
                row.sort_by_key(|e| e.0);
                row
            })
            .collect();
        Csr::from_rows(rows)
    }

    /// Every unknown appears once, also for a graph of two components.
    #[test]
    fn the_order_is_a_permutation() {
        for a in [grid(1), grid(7), grid(40)] {
            let mut p = nested_dissection(&a);
            p.sort_unstable();
            assert_eq!(p, (0..a.n()).collect::<Vec<_>>());
        }
        let two = Csr::from_rows(vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(2, 1.0)]]);
        let mut p = nested_dissection(&two);
        p.sort_unstable();
        assert_eq!(p, vec![0, 1, 2]);
    }
}
