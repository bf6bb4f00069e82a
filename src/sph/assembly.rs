//! Sparse systems of METHOD.md §5 assembled straight from the neighbour list.
//!
//! Both systems have the form `alpha u_i + sum_j w_ij (u_j - u_i)` with `w_ij = gamma V_j F_ij`:
//! the viscous matrix `A` has `alpha = 1`, `gamma = dt/Re` (so `w_ij = a_ij`), the pressure matrix
//! `-B` has `alpha = 0`, `gamma = 2` (so `w_ij = -c_ij`). An image `j'` of parent `p` with value
//! `s u_p + c` adds `w s` to column `p` and moves `-w c` to the right-hand side.

use crate::boundary::conditions::VelocityMap;
use crate::boundary::images::{ImageValues, Images};
use crate::linalg::csr::{Csr, ROWS_PER_TASK};
use crate::sph::neighbours::NeighbourList;
use rayon::prelude::*;

/// A matrix and the part of the right-hand side that its images' inhomogeneous values carry.
#[derive(Debug, Clone)]
pub struct System {
    /// The symmetric matrix.
    pub matrix: Csr,
    /// Add this to the right-hand side.
    pub rhs_shift: Vec<f64>,
}

thread_local! {
    /// Per thread: the slot of each column in the row being patterned (entries of other rows
    /// are stale, never read: only the row's own columns are written, then looked up).
    static SLOTS: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The pattern of a chunk of rows: row lengths, columns, diagonal slots.
type ChunkPattern = (Vec<usize>, Vec<u32>, Vec<u32>);

/// The sparsity pattern of one configuration's systems, shared by all of them. Built once per
/// configuration, it turns each assembly into one allocation-light pass over the pairs: a
/// pair's slot in its sorted row is found as the row is assembled (the fluid neighbours come in
/// column order, an image's parent by bisection), not stored (4 bytes a pair, issue 24 item 3).
#[derive(Debug, Clone)]
pub struct Pattern {
    /// CSR structure: offsets and columns, no values (each system's matrix has its own).
    structure: Csr,
    /// The column of each image (its parent).
    image_cols: Vec<u32>,
    /// Slot of each row's diagonal, relative to the row's start.
    diag: Vec<u32>,
    /// The entry `(j, i)` of each entry `(i, j)` (`Csr::transposed_entries`), on the first
    /// transpose.
    transposed: std::sync::OnceLock<Vec<u32>>,
    /// The fluid points: the neighbours below are columns, those from it on images.
    points: usize,
}

/// The sorted distinct columns of a row: its pairs' columns and its diagonal `i`. Without images
/// the pairs' columns are already increasing (rows are sorted by neighbour) and `i` is merged in
/// where it belongs; otherwise they are sorted.
fn sorted_columns(pair_cols: &[u32], i: u32, cols: &mut Vec<u32>) {
    cols.clear();
    if pair_cols.windows(2).all(|w| w[0] < w[1]) {
        let at = pair_cols.partition_point(|&c| c < i);
        cols.extend_from_slice(&pair_cols[..at]);
        if pair_cols.get(at) != Some(&i) {
            cols.push(i);
        }
        cols.extend_from_slice(&pair_cols[at..]);
        return;
    }
    cols.extend_from_slice(pair_cols);
    cols.push(i);
    cols.sort_unstable();
    cols.dedup();
}

impl Pattern {
    /// The pattern of `list` with images folded into their parents.
    pub fn new(list: &NeighbourList, images: &Images) -> Self {
        Self::with_points(list, list.len(), images)
    }

    /// [`Pattern::new`] for rows of the first of `points` fluid points (a rank's owned
    /// particles among its owned and ghost ones): columns `0..points`, images numbered from
    /// `points`.
    pub fn with_points(list: &NeighbourList, points: usize, images: &Images) -> Self {
        let (n, rows) = (points, list.len());
        let col = |j: usize| images.particle_of(j, n) as u32;
        const CHUNK: usize = 256;
        let starts: Vec<usize> = (0..rows).step_by(CHUNK).collect();
        let chunks: Vec<ChunkPattern> = starts
            .par_iter()
            .map(|&s| {
                let mut out = (Vec::new(), Vec::new(), Vec::new());
                let (mut cols, mut pair_cols) = (Vec::with_capacity(64), Vec::with_capacity(64));
                SLOTS.with_borrow_mut(|slot_of| {
                    slot_of.resize(slot_of.len().max(n), 0);
                    for i in s..(s + CHUNK).min(rows) {
                        let pairs = list.row(i);
                        pair_cols.clear();
                        pair_cols.extend(pairs.iter().map(|p| col(p.j as usize)));
                        sorted_columns(&pair_cols, i as u32, &mut cols);
                        // the diagonal's slot in the sorted row
                        for (k, &c) in cols.iter().enumerate() {
                            slot_of[c as usize] = k as u32;
                        }
                        out.2.push(slot_of[i]);
                        out.0.push(cols.len());
                        out.1.extend_from_slice(&cols);
                    }
                });
                out
            })
            .collect();
        let mut structure = Csr {
            offsets: Vec::with_capacity(rows + 1),
            ..Default::default()
        };
        structure.offsets.push(0);
        let mut diag = Vec::with_capacity(rows);
        for (lens, c, d) in chunks {
            for l in lens {
                structure
                    .offsets
                    .push(structure.offsets.last().unwrap() + l);
            }
            structure.cols.extend_from_slice(&c);
            diag.extend_from_slice(&d);
        }
        let image_cols = (0..images.len()).map(|m| col(n + m)).collect();
        Self {
            structure,
            image_cols,
            diag,
            transposed: std::sync::OnceLock::new(),
            points,
        }
    }

    /// `Csr::relative_asymmetry` of `a` (the same value) when `a` is on this pattern (through
    /// the entries' mirror positions when [`Pattern::transpose`] has found them; nothing kept
    /// otherwise); `None` otherwise.
    pub fn relative_asymmetry(&self, a: &Csr) -> Option<f64> {
        let s = &self.structure;
        if a.offsets != s.offsets || a.cols != s.cols {
            return None;
        }
        Some(match self.transposed.get() {
            Some(transposed) => a.relative_asymmetry_on(transposed),
            None => a.relative_asymmetry(),
        })
    }

    /// `a^T` (the same matrix as `Csr::transpose`, bit for bit) when `a` is on this pattern
    /// and the pattern is structurally symmetric: the structure of `a` with its values read
    /// through the entries' mirror positions, found once for the configuration; `None`
    /// otherwise.
    pub fn transpose(&self, a: &Csr) -> Option<Csr> {
        let s = &self.structure;
        if a.offsets != s.offsets || a.cols != s.cols {
            return None;
        }
        let transposed = self.transposed.get_or_init(|| a.transposed_entries());
        if transposed.contains(&u32::MAX) {
            return None;
        }
        Some(Csr {
            offsets: a.offsets.clone(),
            cols: a.cols.clone(),
            vals: transposed.iter().map(|&k| a.vals[k as usize]).collect(),
        })
    }

    /// Assembles `alpha I + sum_j gamma V_j F_ij (e_j - e_i)` on this pattern, or with the
    /// Laplacian coefficients `c_ij` of [`crate::sph::corrected`] in place of `2 V_j F_ij`:
    /// `alpha I - (gamma / 2) sum_j c_ij (e_j - e_i)` (not symmetric).
    pub fn assemble(
        &self,
        list: &NeighbourList,
        values: &ImageValues,
        alpha: f64,
        gamma: f64,
        coefficients: Option<&[f64]>,
    ) -> System {
        let n = self.points;
        let mut matrix = Csr {
            offsets: self.structure.offsets.clone(),
            cols: self.structure.cols.clone(),
            vals: vec![0.0; self.structure.cols.len()],
        };
        let mut rows: Vec<&mut [f64]> = Vec::with_capacity(list.len());
        let mut rest = matrix.vals.as_mut_slice();
        for i in 0..list.len() {
            let (row, tail) =
                rest.split_at_mut(self.structure.offsets[i + 1] - self.structure.offsets[i]);
            rows.push(row);
            rest = tail;
        }
        let rhs_shift = rows
            .into_par_iter()
            .with_min_len(ROWS_PER_TASK)
            .enumerate()
            .map(|(i, row)| {
                let (start, pairs) = (list.row_start(i), list.row(i));
                let cols = self.row_columns(i);
                let mut shift = 0.0;
                row[self.diag[i] as usize] = alpha;
                let c = coefficients.map(|c| &c[start..start + pairs.len()]);
                let mut next = 0;
                for (k, p) in pairs.iter().enumerate() {
                    let w = match c {
                        None => gamma * p.v * p.f,
                        Some(c) => -0.5 * gamma * c[k],
                    };
                    row[self.diag[i] as usize] -= w;
                    let j = p.j as usize;
                    if j < n {
                        row[fluid_slot(cols, j as u32, &mut next)] += w;
                    } else {
                        row[image_slot(cols, self.image_cols[j - n])] += w * values.sign[j - n];
                        shift -= w * values.offset[j - n];
                    }
                }
                shift
            })
            .collect();
        System { matrix, rhs_shift }
    }
}

impl Pattern {
    /// The sorted columns of row `i`.
    fn row_columns(&self, i: usize) -> &[u32] {
        let o = &self.structure.offsets;
        &self.structure.cols[o[i]..o[i + 1]]
    }
}

/// The slot of fluid column `col` in the sorted row `cols`, from `next` on (the fluid
/// neighbours of a row come in column order, each once per periodic copy); by bisection when
/// they do not (`next` past it).
fn fluid_slot(cols: &[u32], col: u32, next: &mut usize) -> usize {
    while *next < cols.len() && cols[*next] < col {
        *next += 1;
    }
    if cols.get(*next) == Some(&col) {
        return *next;
    }
    image_slot(cols, col)
}

/// The slot of column `col` in the sorted row `cols` (present: the pattern holds it).
fn image_slot(cols: &[u32], col: u32) -> usize {
    cols.binary_search(&col)
        .expect("a pair's column is in its row's pattern")
}

/// The right-hand side part of [`Pattern::assemble`] alone, `-sum_j w_ij c_j` over the images:
/// for a matrix kept from an earlier assembly of the same configuration (fixed particles),
/// whose images' signs are the same and only their offsets have changed. `n` is the number of
/// points images are numbered from (the rows', or on a rank its owned and ghost particles).
pub fn rhs_shift(
    (list, n): (&NeighbourList, usize),
    values: &ImageValues,
    gamma: f64,
    coefficients: Option<&[f64]>,
) -> Vec<f64> {
    (0..list.len())
        .into_par_iter()
        .map(|i| {
            let start = list.row_start(i);
            let mut shift = 0.0;
            for (k, p) in list.row(i).iter().enumerate() {
                let j = p.j as usize;
                if j < n {
                    continue;
                }
                let w = match coefficients {
                    None => gamma * p.v * p.f,
                    Some(c) => -0.5 * gamma * c[start + k],
                };
                shift -= w * values.offset[j - n];
            }
            shift
        })
        .collect()
}

/// The viscous system over both velocity components at once, for images whose velocity mixes
/// the components (symmetry on an inclined or curved wall): unknown `c n + i` is component `c`
/// of particle `i`, and an image `u' = m u_p + c` adds `w m_cd` to column `d n + p` of row
/// `c n + i` and moves `-w c_c` to the right-hand side. Otherwise as [`Pattern::assemble`].
pub fn assemble_coupled(
    list: &NeighbourList,
    images: &Images,
    maps: &[VelocityMap],
    alpha: f64,
    gamma: f64,
    coefficients: Option<&[f64]>,
) -> System {
    let n = list.len();
    let rows: Vec<(Vec<(u32, f64)>, f64)> = (0..2 * n)
        .into_par_iter()
        .map(|r| {
            let (c, i) = (r / n, r % n);
            let start = list.row_start(i);
            let mut row = Vec::with_capacity(2 * list.row(i).len() + 1);
            let mut diag = alpha;
            let mut shift = 0.0;
            for (k, p) in list.row(i).iter().enumerate() {
                let w = match coefficients {
                    None => gamma * p.v * p.f,
                    Some(cf) => -0.5 * gamma * cf[start + k],
                };
                diag -= w;
                let j = p.j as usize;
                if j < n {
                    row.push(((c * n + j) as u32, w));
                } else {
                    let (map, parent) = (&maps[j - n], images.parent[j - n]);
                    for d in 0..2 {
                        row.push(((d * n + parent) as u32, w * map.m[c][d]));
                    }
                    shift -= w * map.c[c];
                }
            }
            row.push(((c * n + i) as u32, diag));
            (row, shift)
        })
        .collect();
    let (rows, rhs_shift): (Vec<_>, Vec<_>) = rows.into_iter().unzip();
    System {
        matrix: Csr::from_rows(rows),
        rhs_shift,
    }
}

/// Assembles `alpha I + sum_j gamma V_j F_ij (e_j - e_i)` with images folded into their parents
/// (building the pattern on the way; use [`Pattern`] to share it between systems).
pub fn assemble(
    list: &NeighbourList,
    images: &Images,
    values: &ImageValues,
    alpha: f64,
    gamma: f64,
) -> System {
    Pattern::new(list, images).assemble(list, values, alpha, gamma, None)
}

#[cfg(test)]
mod tests;
