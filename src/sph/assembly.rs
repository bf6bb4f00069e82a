//! Sparse systems of METHOD.md §5 assembled straight from the neighbour list.
//!
//! Both systems have the form `alpha u_i + sum_j w_ij (u_j - u_i)` with `w_ij = gamma V_j F_ij`:
//! the viscous matrix `A` has `alpha = 1`, `gamma = dt/Re` (so `w_ij = a_ij`), the pressure matrix
//! `-B` has `alpha = 0`, `gamma = 2` (so `w_ij = -c_ij`). An image `j'` of parent `p` with value
//! `s u_p + c` adds `w s` to column `p` and moves `-w c` to the right-hand side.

use crate::boundary::conditions::VelocityMap;
use crate::boundary::images::{ImageValues, Images};
use crate::linalg::csr::Csr;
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

/// The pattern of a chunk of rows: row lengths, columns, pair slots, diagonal slots.
type ChunkPattern = (Vec<usize>, Vec<u32>, Vec<u32>, Vec<u32>);

/// The sparsity pattern of one configuration's systems, shared by all of them: for every
/// neighbour pair, the slot its coefficient goes to. Built once per configuration, it turns each
/// assembly into one allocation-light pass over the pairs.
#[derive(Debug, Clone)]
pub struct Pattern {
    /// CSR structure (values zero).
    structure: Csr,
    /// Slot of each pair, relative to its row's start, in neighbour-list order.
    slots: Vec<u32>,
    /// Slot of each row's diagonal, relative to the row's start.
    diag: Vec<u32>,
}

impl Pattern {
    /// The pattern of `list` with images folded into their parents.
    pub fn new(list: &NeighbourList, images: &Images) -> Self {
        let n = list.len();
        let col = |j: usize| if j < n { j } else { images.parent[j - n] } as u32;
        const CHUNK: usize = 256;
        let starts: Vec<usize> = (0..n).step_by(CHUNK).collect();
        let chunks: Vec<ChunkPattern> = starts
            .par_iter()
            .map(|&s| {
                let mut out = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                let mut cols: Vec<u32> = Vec::with_capacity(64);
                for i in s..(s + CHUNK).min(n) {
                    let pairs = list.row(i);
                    cols.clear();
                    cols.extend(pairs.iter().map(|p| col(p.j as usize)));
                    cols.push(i as u32);
                    cols.sort_unstable();
                    cols.dedup();
                    let find = |c: u32| cols.binary_search(&c).expect("column in row") as u32;
                    out.2.extend(pairs.iter().map(|p| find(col(p.j as usize))));
                    out.3.push(find(i as u32));
                    out.0.push(cols.len());
                    out.1.extend_from_slice(&cols);
                }
                out
            })
            .collect();
        let mut structure = Csr {
            offsets: Vec::with_capacity(n + 1),
            ..Default::default()
        };
        structure.offsets.push(0);
        let (mut slots, mut diag) = (Vec::with_capacity(list.n_pairs()), Vec::with_capacity(n));
        for (lens, c, s, d) in chunks {
            for l in lens {
                structure
                    .offsets
                    .push(structure.offsets.last().unwrap() + l);
            }
            structure.cols.extend_from_slice(&c);
            slots.extend_from_slice(&s);
            diag.extend_from_slice(&d);
        }
        structure.vals = vec![0.0; structure.cols.len()];
        Self {
            structure,
            slots,
            diag,
        }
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
        let n = list.len();
        let mut matrix = self.structure.clone();
        let mut rows: Vec<&mut [f64]> = Vec::with_capacity(n);
        let mut rest = matrix.vals.as_mut_slice();
        for i in 0..n {
            let (row, tail) =
                rest.split_at_mut(self.structure.offsets[i + 1] - self.structure.offsets[i]);
            rows.push(row);
            rest = tail;
        }
        let rhs_shift = rows
            .into_par_iter()
            .enumerate()
            .map(|(i, row)| {
                let start = list.row_start(i);
                let slots = &self.slots[start..start + list.row(i).len()];
                let mut shift = 0.0;
                row[self.diag[i] as usize] = alpha;
                let c = coefficients.map(|c| &c[start..start + slots.len()]);
                for (k, (p, &slot)) in list.row(i).iter().zip(slots).enumerate() {
                    let w = match c {
                        None => gamma * p.v * p.f,
                        Some(c) => -0.5 * gamma * c[k],
                    };
                    row[self.diag[i] as usize] -= w;
                    let j = p.j as usize;
                    if j < n {
                        row[slot as usize] += w;
                    } else {
                        row[slot as usize] += w * values.sign[j - n];
                        shift -= w * values.offset[j - n];
                    }
                }
                shift
            })
            .collect();
        System { matrix, rhs_shift }
    }
}

/// The right-hand side part of [`Pattern::assemble`] alone, `-sum_j w_ij c_j` over the images:
/// for a matrix kept from an earlier assembly of the same configuration (fixed particles),
/// whose images' signs are the same and only their offsets have changed.
pub fn rhs_shift(
    list: &NeighbourList,
    values: &ImageValues,
    gamma: f64,
    coefficients: Option<&[f64]>,
) -> Vec<f64> {
    let n = list.len();
    (0..n)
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
mod tests {
    use super::*;
    use crate::boundary::conditions::{Boundary, BoundaryKind, ScalarBc};
    use crate::geometry::domain::Domain;
    use crate::geometry::vec2::Vec2;
    use crate::sph::kernel::CubicSpline;
    use crate::sph::neighbours::CellList;
    use crate::sph::particles::Particles;

    /// The Poiseuille half channel at `n`: wall on top, symmetry at the bottom, periodic in x.
    fn half_channel(n: usize, k: f64) -> (NeighbourList, Images, Vec<Boundary>) {
        let dx = 1.0 / n as f64;
        let parts = Particles::lattice(n, n / 2, dx, [-1.0, 0.0]);
        let domain = Domain {
            lo: [-1.0, 0.0],
            hi: [0.0, 0.5],
            periodic: [true, false],
        };
        let kernel = CubicSpline::new(k * dx);
        let walls = vec![
            Boundary {
                name: "wall".into(),
                point: Vec2::new(0.0, 0.5),
                normal: Vec2::new(0.0, 1.0),
                kind: BoundaryKind::RigidWall {
                    motion: crate::geometry::walls::WallMotion::Translation(Vec2::default()),
                },
                weight: 1.0,
            },
            Boundary {
                name: "axis".into(),
                point: Vec2::new(0.0, 0.0),
                normal: Vec2::new(0.0, -1.0),
                kind: BoundaryKind::Symmetry,
                weight: 1.0,
            },
        ];
        let images = Images::build(&parts.pos, &walls, kernel.support());
        let mut points = parts.pos.clone();
        points.extend_from_slice(&images.pos);
        let cells = CellList::new(points, &domain, kernel.support());
        let list = NeighbourList::build(&cells, parts.len(), &kernel, |_| dx * dx);
        (list, images, walls)
    }

    fn quadratic_form(m: &Csr, x: &[f64]) -> f64 {
        m.mul(x).iter().zip(x).map(|(a, b)| a * b).sum()
    }

    #[test]
    fn viscous_matrix_is_symmetric_positive_definite_per_component() {
        for (n, k) in [(10, 3.0), (20, 1.52), (16, 2.2)] {
            let (list, images, walls) = half_channel(n, k);
            for comp in 0..2 {
                let vals = images.values(|b, _, _| {
                    walls[b].velocity_bc(
                        crate::boundary::conditions::FieldSet::Velocity,
                        Vec2::default(),
                        Vec2::default(),
                    )[comp]
                });
                let sys = assemble(&list, &images, &vals, 1.0, 0.05);
                let m = &sys.matrix;
                assert!(m.asymmetry() < 1e-12 * m.vals.iter().fold(0.0f64, |a, v| a.max(v.abs())));
                // strictly diagonally dominant with positive diagonal, hence positive definite
                for i in 0..m.n() {
                    let (c, v) = m.row(i);
                    let off: f64 = c
                        .iter()
                        .zip(v)
                        .filter(|(&j, _)| j as usize != i)
                        .map(|(_, a)| a.abs())
                        .sum();
                    assert!(m.get(i, i) > off);
                }
                for seed in 0..5 {
                    let x: Vec<f64> = (0..m.n())
                        .map(|i| ((i * 31 + seed * 17) % 13) as f64 - 6.0)
                        .collect();
                    assert!(quadratic_form(m, &x) > 0.0);
                }
            }
        }
    }

    /// The shift alone is the shift of a full assembly, for non-zero image offsets (the
    /// tangential `u*` of (§8) at the wall).
    #[test]
    fn the_kept_matrix_shift_equals_the_assembled_one() {
        let (list, images, walls) = half_channel(16, 1.52);
        let tangential = Vec2::new(0.7, 0.0);
        let vals = images.values(|b, _, _| {
            let set = crate::boundary::conditions::FieldSet::Intermediate;
            walls[b].velocity_bc(set, tangential, Vec2::default())[0]
        });
        assert!(vals.offset.iter().any(|o| *o != 0.0));
        let sys = assemble(&list, &images, &vals, 1.0, 0.05);
        let shift = rhs_shift(&list, &vals, 0.05, None);
        for (a, b) in shift.iter().zip(&sys.rhs_shift) {
            assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()));
        }
    }

    #[test]
    fn pressure_matrix_is_symmetric_semidefinite_with_constant_null_space() {
        let (list, images, _) = half_channel(20, 1.52);
        let vals = images.values(|_, _, _| ScalarBc::Neumann(0.0));
        let sys = assemble(&list, &images, &vals, 0.0, 2.0);
        let m = &sys.matrix;
        let scale = m.vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(m.asymmetry() < 1e-12 * scale);
        let ones = vec![1.0; m.n()];
        assert!(m.mul(&ones).iter().all(|v| v.abs() < 1e-10 * scale));
        for seed in 0..5 {
            let x: Vec<f64> = (0..m.n())
                .map(|i| ((i * 7 + seed * 3) % 11) as f64)
                .collect();
            assert!(quadratic_form(m, &x) > 0.0);
        }
        assert!(sys.rhs_shift.iter().all(|&s| s == 0.0));
    }

    /// The singular Neumann problem: a compatible right-hand side `b = L x_true` and one pinned
    /// diagonal entry give back `x_true` (shifted so that the pinned entry is 0).
    #[test]
    fn pinned_neumann_poisson_problem_recovers_the_manufactured_solution() {
        let (list, images, _) = half_channel(20, 1.52);
        let vals = images.values(|_, _, _| ScalarBc::Neumann(0.0));
        let mut m = assemble(&list, &images, &vals, 0.0, 2.0).matrix;
        let n = m.n();
        let raw: Vec<f64> = (0..n).map(|i| (i as f64 * 0.21).sin() + 0.5).collect();
        let x_true: Vec<f64> = raw.iter().map(|v| v - raw[0]).collect();
        let b = m.mul(&x_true);
        // compatibility holds for b = L x: its entries sum to zero
        assert!(b.iter().sum::<f64>().abs() < 1e-9 * b.iter().map(|v| v.abs()).sum::<f64>());
        m.add_to_diagonal(0, 1.0);
        let pre = crate::linalg::ic0::Ic0::new(&m).unwrap();
        let mut x = vec![0.0; n];
        let params = crate::linalg::solve::SolveParams {
            tolerance: 1e-12,
            max_iterations: 500,
        };
        let info =
            crate::linalg::pcg::solve(&m, |r, z| pre.apply(r, z), &b, &mut x, params).unwrap();
        assert!(info.iterations < 200, "{} iterations", info.iterations);
        let err = crate::linalg::csr::max_abs_diff(&x, &x_true);
        assert!(err < 1e-8, "error {err}");
    }

    /// One pattern serves systems with different image signs; the result equals a direct
    /// row-by-row assembly.
    #[test]
    fn shared_pattern_matches_direct_assembly() {
        let (list, images, walls) = half_channel(16, 2.2);
        let pattern = Pattern::new(&list, &images);
        for comp in 0..2 {
            let vals = images.values(|b, _, _| {
                walls[b].velocity_bc(
                    crate::boundary::conditions::FieldSet::Velocity,
                    Vec2::default(),
                    Vec2::default(),
                )[comp]
            });
            let sys = pattern.assemble(&list, &vals, 1.0, 0.05, None);
            let n = list.len();
            let rows: Vec<Vec<(u32, f64)>> = (0..n)
                .map(|i| {
                    let mut row = vec![(i as u32, 1.0)];
                    for p in list.row(i) {
                        let w = 0.05 * p.v * p.f;
                        row.push((i as u32, -w));
                        let j = p.j as usize;
                        let (c, s) = if j < n {
                            (j, 1.0)
                        } else {
                            (images.parent[j - n], vals.sign[j - n])
                        };
                        row.push((c as u32, w * s));
                    }
                    row
                })
                .collect();
            let direct = Csr::from_rows(rows);
            assert_eq!(direct.cols, sys.matrix.cols);
            assert!(crate::linalg::csr::max_abs_diff(&direct.vals, &sys.matrix.vals) < 1e-12);
        }
    }

    /// Inhomogeneous Dirichlet images move `-w c` to the right-hand side, so that the system
    /// applied to the field's values equals the operator on the extended field.
    #[test]
    fn inhomogeneous_images_move_to_the_rhs() {
        let (list, images, _) = half_channel(12, 1.52);
        let vals = images.values(|b, _, _| {
            if b == 0 {
                ScalarBc::Dirichlet(2.0)
            } else {
                ScalarBc::Neumann(0.0)
            }
        });
        let sys = assemble(&list, &images, &vals, 0.0, 2.0);
        let f: Vec<f64> = (0..list.len()).map(|i| (i as f64 * 0.37).cos()).collect();
        let ext = crate::boundary::images::Extended {
            real: &f,
            images: &images,
            values: &vals,
        };
        // -lap f = M f - shift
        let lap = crate::sph::operators::laplacian(&list, ext);
        let mf = sys.matrix.mul(&f);
        for i in 0..f.len() {
            assert!((mf[i] - sys.rhs_shift[i] + lap[i]).abs() < 1e-9 * lap[i].abs().max(1.0));
        }
    }

    /// The coupled system agrees with the explicit operators: with images across an inclined
    /// symmetry line (their velocity mixes the components), `A u + shift` equals
    /// `u - gamma/2 lap u` computed component by component with the images' known values.
    #[test]
    fn coupled_system_matches_the_explicit_laplacian_on_an_inclined_symmetry_line() {
        let dx = 0.1;
        let parts = Particles::lattice(10, 10, dx, [0.0, 0.0]);
        let domain = Domain {
            lo: [-1.0, -1.0],
            hi: [2.0, 2.0],
            periodic: [false, false],
        };
        let (a, b) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let line = Boundary {
            name: "inclined".into(),
            point: Vec2::new(0.0, -0.05),
            normal: Vec2::new(a, -b),
            kind: BoundaryKind::Symmetry,
            weight: 1.0,
        };
        let kernel = CubicSpline::new(1.5 * dx);
        let keep: Vec<[f64; 2]> = parts
            .pos
            .iter()
            .copied()
            .filter(|p| line.inside_distance(*p) > 0.0)
            .collect();
        let images = Images::build(&keep, std::slice::from_ref(&line), kernel.support());
        let mut points = keep.clone();
        points.extend_from_slice(&images.pos);
        let cells = CellList::new(points, &domain, kernel.support());
        let list = NeighbourList::build(&cells, keep.len(), &kernel, |_| dx * dx);
        let set = crate::boundary::conditions::FieldSet::Velocity;
        let maps = images.vector_values(|_, _, foot| line.velocity_map(set, Vec2::default(), foot));
        assert!(maps.iter().any(|m| m.mixes()));
        let n = keep.len();
        let u: Vec<[f64; 2]> = keep
            .iter()
            .map(|p| [1.0 + p[0] * p[1], p[0] - 2.0 * p[1]])
            .collect();
        let gamma = 0.3;
        let sys = assemble_coupled(&list, &images, &maps, 1.0, gamma, None);
        let x: Vec<f64> = (0..2 * n).map(|r| u[r % n][r / n]).collect();
        let ax = sys.matrix.mul(&x);
        for c in 0..2 {
            let real: Vec<f64> = u.iter().map(|v| v[c]).collect();
            let values: Vec<[f64; 2]> = maps
                .iter()
                .zip(&images.parent)
                .map(|(m, &p)| m.apply(u[p]))
                .collect();
            let vals = ImageValues {
                sign: vec![0.0; values.len()],
                offset: values.iter().map(|v| v[c]).collect(),
            };
            let ext = crate::boundary::images::Extended {
                real: &real,
                images: &images,
                values: &vals,
            };
            let lap = crate::sph::operators::laplacian(&list, ext);
            for i in 0..n {
                let expect = real[i] - 0.5 * gamma * lap[i];
                let got = ax[c * n + i] - sys.rhs_shift[c * n + i];
                assert!(
                    (got - expect).abs() < 1e-10 * (1.0 + expect.abs()),
                    "{c} {i}: {got} vs {expect}"
                );
            }
        }
    }
}
