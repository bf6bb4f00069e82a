//! The per-particle filters and weights of the multiple-boundary-tangent images (METHOD.md §7,
//! steps 4 and 5), applied to one neighbour row.
//!
//! In the neighbourhood of a point `z` (a particle, or a trial position of §6), image `j_k` of
//! parent `j` across the tangent at marker `k` is kept only if
//! 1. it is within the support of `z` (the neighbour search);
//! 2. marker `k` is within the support of `z`;
//! 3. the parent `j` is within the support of `z` (or is the particle itself);
//! 4. the image is outside the fluid (checked once, when the image is made);
//! 5. a path from `z` to `j` exists inside the support and the fluid; otherwise `j` is dropped
//!    as a neighbour too (a parent seen across a thin plate or around a corner). The path
//!    tested is the straight segment, allowed to graze a convex wall: it may cross the wall
//!    chords where it stays within a quarter marker spacing of them (see `hidden`).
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
use crate::geometry::vec2::{distance_to_segment, Vec2};
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbourhood::RowChoices;
use crate::sph::neighbours::Pair;

/// A path dipping behind the wall outline by less than this many marker spacings is taken to
/// go round it inside the fluid (a convex wall seen along a chord), see [`hidden`].
const SHALLOW: f64 = 0.25;

/// True when the straight path from the origin to `xj` leaves the fluid: it crosses the chords
/// an odd number of times (it ends behind a wall), or one of its stretches behind the outline
/// reaches deeper than `depth` (a thin plate, or round a corner). A stretch that only grazes a
/// convex wall, whose chords it crosses twice close to the outline, keeps the pair: a path
/// round the wall inside the support exists there.
fn hidden(xj: Vec2, chords: &[[Vec2; 2]], depth: f64) -> bool {
    let mut ts: Vec<f64> = chords
        .iter()
        .filter(|c| segments_cross(Vec2::default(), xj, c[0], c[1]))
        .map(|c| {
            let (d, e) = (c[1] - c[0], xj);
            // origin + t e = c0 + s d
            c[0].cross(d) / e.cross(d)
        })
        .collect();
    if ts.len() % 2 == 1 {
        return true;
    }
    ts.sort_by(f64::total_cmp);
    ts.chunks(2).any(|w| {
        let mid = xj * (0.5 * (w[0] + w[1]));
        let nearest = chords
            .iter()
            .map(|c| distance_to_segment(mid, c[0], c[1]))
            .fold(f64::MAX, f64::min);
        nearest > depth
    })
}

/// An image a row keeps, `(parent, line)`, with its weight ([`TangentWalls::image_weight`]).
pub type ChosenImage = ((u32, u32), f64);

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
    /// Each fluid particle's own volume (ALE's transported volumes), if they differ.
    pub volumes: Option<&'a [f64]>,
}

impl TangentFilter<'_> {
    /// Filters and weights the candidates `pairs` of the point `z` (`own`: its particle index,
    /// if it is a particle). `pairs` is a neighbour row: sorted by neighbour, so its fluid
    /// neighbours come first. Returns its choices: the images kept with their weights, and the
    /// fluid neighbours rejected (path test) without `own`, each sorted, once each.
    pub fn apply(&self, z: Vec2, own: Option<usize>, pairs: &mut Vec<Pair>) -> RowChoices {
        let support = self.kernel.support();
        let walls = self.walls;
        // markers near z, relative to z
        let near = walls.markers_near(z, support);
        if near.is_empty() {
            pairs.retain(|p| (p.j as usize) < self.n);
            return RowChoices::default();
        }
        let chords = self.chords_near(z, &near);
        let n = self.n;
        let depth = SHALLOW * walls.spacing;
        debug_assert!(pairs.windows(2).all(|w| w[0].j <= w[1].j), "a sorted row");
        // the fluid neighbours (a sorted prefix), and those the path test rejects (sorted)
        let fluid = &pairs[..pairs.partition_point(|p| (p.j as usize) < n)];
        // a path shorter than the distance to the nearest chord crosses none: not hidden
        let reach = (chords.iter())
            .map(|c| distance_to_segment(Vec2::default(), c[0], c[1]))
            .fold(f64::MAX, f64::min)
            * (1.0 - 1e-9);
        let short = |p: &Pair| p.xij.norm_squared() < reach * reach;
        let blocked: Vec<u32> = fluid
            .iter()
            .filter(|p| !short(p) && hidden(-p.xij, &chords, depth))
            .map(|p| p.j)
            .collect();
        let is_blocked = |j: u32| blocked.binary_search(&j).is_ok();
        let seen = |j: u32| {
            own == Some(j as usize)
                || (!is_blocked(j) && fluid.binary_search_by_key(&j, |p| p.j).is_ok())
        };
        // the markers within the support of z: an image is kept if one that made it is
        let close = TangentWalls::within(&near, support);
        let keep: Vec<bool> = pairs
            .iter()
            .map(|p| {
                let j = p.j as usize;
                if j < n {
                    return !is_blocked(p.j);
                }
                let made = self.images.makers(j - n).iter().any(|k| close.contains(k));
                made && seen(self.images.parent[j - n] as u32)
            })
            .collect();
        let mut it = keep.iter();
        pairs.retain(|_| *it.next().expect("one flag per pair"));
        let weight = |m: usize| walls.image_weight(self.images, m, &close);
        self.share_volumes(pairs, weight);
        let images = &pairs[pairs.partition_point(|p| (p.j as usize) < n)..];
        let mut chosen: Vec<ChosenImage> = images
            .iter()
            .map(|p| {
                let m = p.j as usize - n;
                let key = (self.images.parent[m] as u32, self.images.line(m) as u32);
                (key, weight(m))
            })
            .collect();
        chosen.sort_unstable_by_key(|c| c.0);
        chosen.dedup_by_key(|c| c.0);
        let mut blocked = blocked;
        blocked.dedup();
        blocked.retain(|&j| Some(j as usize) != own);
        (chosen, blocked)
    }

    /// The chords touching the markers near `z`, relative to `z`.
    fn chords_near(&self, z: Vec2, near: &[(u32, Vec2)]) -> Vec<[Vec2; 2]> {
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
                let ra = self.domain.min_image(a, z);
                [ra, ra + self.domain.min_image(b, a)]
            })
            .collect()
    }

    /// Keeps the fluid neighbours not in `blocked` and the images `(parent, line)` listed in
    /// `chosen` (both sorted, each image with its weight), then shares the volumes: the filters
    /// of a configuration applied to a nearby one, so that fields vary smoothly with the
    /// positions (outer iterations).
    pub fn apply_chosen(&self, chosen: &[ChosenImage], blocked: &[u32], pairs: &mut Vec<Pair>) {
        let n = self.n;
        let find = |m: usize| {
            let key = (self.images.parent[m] as u32, self.images.line(m) as u32);
            chosen.binary_search_by_key(&key, |c| c.0).ok()
        };
        pairs.retain(|p| {
            let j = p.j as usize;
            if j < n {
                return blocked.binary_search(&p.j).is_err();
            }
            find(j - n).is_some()
        });
        self.share_volumes(pairs, |m| find(m).map_or(0.0, |c| chosen[c].1));
    }

    /// Volumes of the kept images: each parent's volume shared among its images, image `m`
    /// weighted by `weight_of(m)` (its markers' weights, [`TangentWalls::image_weight`]).
    fn share_volumes(&self, pairs: &mut [Pair], weight_of: impl Fn(usize) -> f64) {
        let n = self.n;
        let weight = |p: &Pair| {
            let m = p.j as usize - n;
            let w = weight_of(m);
            match self.walls.weighting {
                Weighting::Kernel => w * self.kernel.w(p.xij.norm()),
                Weighting::Count => w,
            }
        };
        // the images of one parent across the markers of one face share its volume
        let key = |p: &Pair| {
            let m = p.j as usize - n;
            (self.images.parent[m], self.walls.face[self.images.line(m)])
        };
        // the images: a suffix of the row (sorted by neighbour), with their keys and weights
        let first = pairs.partition_point(|p| (p.j as usize) < n);
        let images = &mut pairs[first..];
        let weighted: Vec<((usize, u32), f64)> =
            images.iter().map(|p| (key(p), weight(p))).collect();
        let mut sums: Vec<((usize, u32), f64)> = Vec::with_capacity(weighted.len());
        for &(k, w) in &weighted {
            match sums.iter_mut().find(|(q, _)| *q == k) {
                Some(s) => s.1 += w,
                None => sums.push((k, w)),
            }
        }
        for (p, (k, w)) in images.iter_mut().zip(&weighted) {
            let total = sums.iter().find(|(q, _)| q == k).expect("summed").1;
            let parent = self.volumes.map_or(self.volume, |v| v[k.0]);
            p.v = parent * w / total;
        }
    }
}

#[cfg(test)]
mod tests;
