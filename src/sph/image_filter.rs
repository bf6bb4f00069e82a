//! The per-particle filters and weights of the multiple-boundary-tangent images (METHOD.md §7,
//! steps 4 and 5), applied to one neighbour row.
//!
//! In the neighbourhood of a point `z` (a particle, or a trial position of §6), image `j_k` of
//! parent `j` across the tangent at marker `k` is kept only if
//! 1. it is within the support of `z` (the neighbour search);
//! 2. marker `k` is within the support of `z`;
//! 3. the parent `j` is within the support of `z` (or is the particle itself);
//! 4. the image is outside the fluid (checked once, when the image is made);
//! 5. the straight path from `z` to `j` crosses no wall chord; otherwise `j` is dropped as a
//!    neighbour too (a parent seen across a thin wall or around a corner). The straight segment
//!    is the path tested: the support is a disc, so a bent path inside it exists only around a
//!    wall end, which the segment test conservatively rejects.
//!
//! The kept images of one parent across the markers of one face (a smooth wall, or a split
//! pair; `boundary::markers`) then share its volume: `alpha_k = w_k W(z - x_{j_k}) /
//! sum_l w_l W(z - x_{j_l})` (weighted) or `w_k / sum_l w_l` (by count), `w = 1/2` for images
//! of split markers (the pair `k-`, `k+` counts as one marker). Sharing per face rather than
//! per parent is this project's reading of §7 at corners: there a particle's support misses
//! the regions beyond both walls and beyond the corner, and each needs a whole image (as
//! mirror images give it); shared per parent, the three would carry one image's mass.

use crate::boundary::images::Images;
use crate::boundary::tangents::{segments_cross, TangentWalls, Weighting};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::Pair;

/// The filter of one configuration.
pub struct TangentFilter<'a> {
    /// Marker data.
    pub walls: &'a TangentWalls,
    /// The images of the configuration.
    pub images: &'a Images,
    /// Number of fluid particles (searched points below it are fluid, the rest images).
    pub n: usize,
    /// The kernel.
    pub kernel: &'a CubicSpline,
    /// The periodic box.
    pub domain: &'a Domain,
    /// Volume of a fluid particle.
    pub volume: f64,
}

impl TangentFilter<'_> {
    /// Filters and weights the candidates `pairs` of the point `z` (`own`: its particle index,
    /// if it is a particle).
    pub fn apply(&self, z: [f64; 2], own: Option<usize>, pairs: &mut Vec<Pair>) {
        let support = self.kernel.support();
        let walls = self.walls;
        // markers near z, relative to z
        let mut near: Vec<(u32, Vec2)> = Vec::new();
        walls
            .cells
            .for_each_within(z, support + walls.spacing, |k, d| {
                near.push((k as u32, -Vec2::from(d)));
            });
        if near.is_empty() {
            pairs.retain(|p| (p.j as usize) < self.n);
            return;
        }
        let chords = self.chords_near(z, &near);
        let n = self.n;
        let blocked: Vec<u32> = pairs
            .iter()
            .filter(|p| (p.j as usize) < n)
            .filter(|p| {
                let xj = -Vec2::from(p.xij);
                chords
                    .iter()
                    .any(|c| segments_cross(Vec2::default(), xj, c[0], c[1]))
            })
            .map(|p| p.j)
            .collect();
        let seen = |j: u32| {
            own == Some(j as usize)
                || pairs
                    .iter()
                    .any(|p| p.j == j && !blocked.contains(&j) && (p.j as usize) < n)
        };
        let in_support = |k: u32| near.iter().any(|(m, d)| *m == k && d.norm() < support);
        let keep: Vec<bool> = pairs
            .iter()
            .map(|p| {
                let j = p.j as usize;
                if j < n {
                    return !blocked.contains(&p.j);
                }
                let k = self.images.line(j - n) as u32;
                in_support(k) && seen(self.images.parent[j - n] as u32)
            })
            .collect();
        let mut it = keep.iter();
        pairs.retain(|_| *it.next().expect("one flag per pair"));
        self.share_volumes(pairs);
    }

    /// The chords touching the markers near `z`, relative to `z`.
    fn chords_near(&self, z: [f64; 2], near: &[(u32, Vec2)]) -> Vec<[Vec2; 2]> {
        let walls = self.walls;
        let mut ids: Vec<u32> = near
            .iter()
            .flat_map(|(k, _)| walls.incident[*k as usize].iter().copied())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        let pts = walls.cells.points();
        ids.iter()
            .map(|&c| {
                let [a, b] = walls.chords[c as usize].map(|k| pts[k as usize]);
                let ra = Vec2::from(self.domain.min_image(a, z));
                [ra, ra + Vec2::from(self.domain.min_image(b, a))]
            })
            .collect()
    }

    /// Keeps the fluid neighbours not in `blocked` and the images `(parent, line)` listed in
    /// `chosen` (both sorted), then shares the volumes: the filters of a configuration applied
    /// to a nearby one, so that fields vary smoothly with the positions (outer iterations).
    pub fn apply_chosen(&self, chosen: &[(u32, u32)], blocked: &[u32], pairs: &mut Vec<Pair>) {
        let n = self.n;
        pairs.retain(|p| {
            let j = p.j as usize;
            if j < n {
                return blocked.binary_search(&p.j).is_err();
            }
            let m = j - n;
            let key = (self.images.parent[m] as u32, self.images.line(m) as u32);
            chosen.binary_search(&key).is_ok()
        });
        self.share_volumes(pairs);
    }

    /// Volumes of the kept images: each parent's volume shared among its images.
    fn share_volumes(&self, pairs: &mut [Pair]) {
        let n = self.n;
        let weight = |p: &Pair| {
            let m = p.j as usize - n;
            let w = self.walls.weight[self.images.line(m)];
            match self.walls.weighting {
                Weighting::Kernel => {
                    w * self
                        .kernel
                        .w((p.xij[0] * p.xij[0] + p.xij[1] * p.xij[1]).sqrt())
                }
                Weighting::Count => w,
            }
        };
        // the images of one parent across the markers of one face share its volume
        let key = |p: &Pair| {
            let m = p.j as usize - n;
            (self.images.parent[m], self.walls.face[self.images.line(m)])
        };
        let mut sums: Vec<((usize, u32), f64)> = Vec::new();
        for p in pairs.iter().filter(|p| p.j as usize >= n) {
            let k = key(p);
            match sums.iter_mut().find(|(q, _)| *q == k) {
                Some(s) => s.1 += weight(p),
                None => sums.push((k, weight(p))),
            }
        }
        for p in pairs.iter_mut().filter(|p| p.j as usize >= n) {
            let k = key(p);
            let total = sums.iter().find(|(q, _)| *q == k).expect("summed").1;
            p.v = self.volume * weight(p) / total;
        }
    }
}
