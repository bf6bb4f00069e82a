//! Nearest-segment queries in `O(log M)`: a bounding-box tree over tagged segments (the wall
//! outlines of the loads' test weight). A brute-force scan is the test oracle.

use crate::geometry::vec2::{distance_to_segment, Vec2};

/// Segments per leaf.
const LEAF: usize = 8;

/// A segment `a b` with a tag (its wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// One end.
    pub a: Vec2,
    /// The other end.
    pub b: Vec2,
    /// The wall it belongs to.
    pub tag: usize,
}

#[derive(Debug, Clone)]
struct Node {
    lo: Vec2,
    hi: Vec2,
    /// Range of `segments` below this node.
    start: usize,
    end: usize,
    /// Children (none for a leaf).
    children: Option<[usize; 2]>,
}

/// The tree; segments reordered so that every node holds a contiguous range.
#[derive(Debug, Clone)]
pub struct SegmentTree {
    segments: Vec<Segment>,
    nodes: Vec<Node>,
}

fn bounds(segments: &[Segment]) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(f64::MAX, f64::MAX);
    let mut hi = Vec2::new(f64::MIN, f64::MIN);
    for s in segments {
        for p in [s.a, s.b] {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
    }
    (lo, hi)
}

/// Distance from `p` to the box `[lo, hi]` (0 inside).
fn box_distance(p: Vec2, lo: Vec2, hi: Vec2) -> f64 {
    let dx = (lo.x - p.x).max(0.0).max(p.x - hi.x);
    let dy = (lo.y - p.y).max(0.0).max(p.y - hi.y);
    dx.hypot(dy)
}

impl SegmentTree {
    /// The tree over `segments`.
    pub fn new(mut segments: Vec<Segment>) -> Self {
        let mut nodes = Vec::new();
        if !segments.is_empty() {
            let n = segments.len();
            build(&mut segments, 0, n, &mut nodes);
        }
        Self { segments, nodes }
    }

    /// The distance from `p` to the nearest segment whose tag passes `accept` (`f64::MAX` when
    /// none does). Nodes are pruned by the distance found so far only: a filter that rejects
    /// the nearest nodes' segments makes the search visit them all (build one tree per tag).
    pub fn nearest(&self, p: Vec2, accept: impl Fn(usize) -> bool) -> f64 {
        self.nearest_below(p, accept, f64::MAX)
    }

    /// [`SegmentTree::nearest`] when below `bound` (nodes at `bound` or farther are not
    /// visited), `bound` otherwise.
    pub fn nearest_below(&self, p: Vec2, accept: impl Fn(usize) -> bool, bound: f64) -> f64 {
        let mut best = bound;
        if !self.nodes.is_empty() {
            self.visit(0, p, &accept, &mut best);
        }
        best
    }

    /// Calls `f` on every segment whose bounding box meets the box `[lo, hi]`.
    pub fn for_each_overlapping(&self, lo: Vec2, hi: Vec2, mut f: impl FnMut(&Segment)) {
        let mut stack = if self.nodes.is_empty() {
            vec![]
        } else {
            vec![0]
        };
        while let Some(k) = stack.pop() {
            let node = &self.nodes[k];
            let apart =
                node.lo.x > hi.x || node.hi.x < lo.x || node.lo.y > hi.y || node.hi.y < lo.y;
            if apart {
                continue;
            }
            match node.children {
                Some(children) => stack.extend(children),
                None => {
                    for s in &self.segments[node.start..node.end] {
                        let (slo, shi) = bounds(std::slice::from_ref(s));
                        if slo.x <= hi.x && shi.x >= lo.x && slo.y <= hi.y && shi.y >= lo.y {
                            f(s);
                        }
                    }
                }
            }
        }
    }

    fn visit(&self, k: usize, p: Vec2, accept: &impl Fn(usize) -> bool, best: &mut f64) {
        let node = &self.nodes[k];
        if box_distance(p, node.lo, node.hi) >= *best {
            return;
        }
        match node.children {
            None => {
                for s in &self.segments[node.start..node.end] {
                    if accept(s.tag) {
                        *best = best.min(distance_to_segment(p, s.a, s.b));
                    }
                }
            }
            Some(children) => {
                // nearer child first: more pruning
                let d = children.map(|c| box_distance(p, self.nodes[c].lo, self.nodes[c].hi));
                let order = if d[0] <= d[1] {
                    children
                } else {
                    [children[1], children[0]]
                };
                for c in order {
                    self.visit(c, p, accept, best);
                }
            }
        }
    }
}

/// Builds the node of `segments[start..end]` and those below it; returns its index.
fn build(segments: &mut [Segment], start: usize, end: usize, nodes: &mut Vec<Node>) -> usize {
    let (lo, hi) = bounds(&segments[start..end]);
    let k = nodes.len();
    nodes.push(Node {
        lo,
        hi,
        start,
        end,
        children: None,
    });
    if end - start > LEAF {
        let axis_x = hi.x - lo.x >= hi.y - lo.y;
        let key = |s: &Segment| if axis_x { s.a.x + s.b.x } else { s.a.y + s.b.y };
        let mid = (start + end) / 2;
        segments[start..end].select_nth_unstable_by(mid - start, |s, t| key(s).total_cmp(&key(t)));
        let left = build(segments, start, mid, nodes);
        let right = build(segments, mid, end, nodes);
        nodes[k].children = Some([left, right]);
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the brute-force scan on a polygonal circle of 500 chords tagged in two walls, at
    /// points inside, outside and far away.
    #[test]
    fn nearest_matches_the_brute_force_scan() {
        let m = 500;
        let at = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / m as f64;
            Vec2::new(a.cos(), 0.5 * a.sin())
        };
        let segments: Vec<Segment> = (0..m)
            .map(|k| Segment {
                a: at(k),
                b: at(k + 1),
                tag: usize::from(k < m / 3),
            })
            .collect();
        let tree = SegmentTree::new(segments.clone());
        for q in 0..200 {
            let p = Vec2::new((q as f64 * 0.37).sin() * 3.0, (q as f64 * 0.91).cos() * 2.0);
            for tag in 0..2 {
                let brute = segments
                    .iter()
                    .filter(|s| s.tag == tag)
                    .map(|s| distance_to_segment(p, s.a, s.b))
                    .fold(f64::MAX, f64::min);
                assert_eq!(tree.nearest(p, |t| t == tag), brute, "point {q}");
            }
        }
        assert_eq!(tree.nearest(Vec2::default(), |t| t == 7), f64::MAX);
        // the boxes meeting a query box, against the scan
        for q in 0..50 {
            let c = Vec2::new((q as f64 * 0.37).sin(), (q as f64 * 0.91).cos() * 0.5);
            let (lo, hi) = (c - Vec2::new(0.1, 0.05), c + Vec2::new(0.1, 0.05));
            let mut found = Vec::new();
            tree.for_each_overlapping(lo, hi, |s| found.push(s.a.x.to_bits()));
            let meets = |s: &&Segment| {
                let (a, b) = bounds(std::slice::from_ref(*s));
                a.x <= hi.x && b.x >= lo.x && a.y <= hi.y && b.y >= lo.y
            };
            let mut brute: Vec<u64> = segments
                .iter()
                .filter(meets)
                .map(|s| s.a.x.to_bits())
                .collect();
            found.sort_unstable();
            brute.sort_unstable();
            assert_eq!(found, brute, "box {q}");
        }
    }
}
