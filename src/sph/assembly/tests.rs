//! The assembled matrices against the operators they discretise, images folded into parents.

use super::*;
use crate::boundary::conditions::{Boundary, ScalarBc};
use crate::geometry::domain::Domain;
use crate::geometry::vec2::Vec2;
use crate::geometry::walls::{WallCondition, WallMotion};
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::CellList;
use crate::sph::particles::Particles;

/// The Poiseuille half channel at `n`: wall on top, symmetry at the bottom, periodic in x.
fn half_channel(n: usize, k: f64) -> (NeighbourList, Images, Vec<Boundary>) {
    let dx = 1.0 / n as f64;
    let parts = Particles::lattice(n, n / 2, dx, Vec2::new(-1.0, 0.0));
    let domain = Domain {
        lo: Vec2::new(-1.0, 0.0),
        hi: Vec2::new(0.0, 0.5),
        periodic: [true, false],
    };
    let kernel = CubicSpline::new(k * dx);
    let walls = vec![
        Boundary {
            name: "wall".into(),
            point: Vec2::new(0.0, 0.5),
            normal: Vec2::new(0.0, 1.0),
            condition: WallCondition::NoSlip(WallMotion::Translation(Vec2::default())),
            weight: 1.0,
            circle: None,
        },
        Boundary {
            name: "axis".into(),
            point: Vec2::new(0.0, 0.0),
            normal: Vec2::new(0.0, -1.0),
            condition: WallCondition::Symmetry,
            weight: 1.0,
            circle: None,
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
                    crate::boundary::conditions::FieldSet::Velocity(0.0),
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
        let set = crate::boundary::conditions::FieldSet::Intermediate(0.0);
        walls[b].velocity_bc(set, tangential, Vec2::default())[0]
    });
    assert!(vals.offset.iter().any(|o| *o != 0.0));
    let sys = assemble(&list, &images, &vals, 1.0, 0.05);
    let shift = rhs_shift((&list, list.len()), &vals, 0.05, None);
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
    let info = crate::linalg::pcg::solve(&m, |r, z| pre.apply(r, z), &b, &mut x, params).unwrap();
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
                crate::boundary::conditions::FieldSet::Velocity(0.0),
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
    let parts = Particles::lattice(10, 10, dx, Vec2::new(0.0, 0.0));
    let domain = Domain {
        lo: Vec2::new(-1.0, -1.0),
        hi: Vec2::new(2.0, 2.0),
        periodic: [false, false],
    };
    let (a, b) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
    let line = Boundary {
        name: "inclined".into(),
        point: Vec2::new(0.0, -0.05),
        normal: Vec2::new(a, -b),
        condition: WallCondition::Symmetry,
        weight: 1.0,
        circle: None,
    };
    let kernel = CubicSpline::new(1.5 * dx);
    let keep: Vec<Vec2> = parts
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
    let set = crate::boundary::conditions::FieldSet::Velocity(0.0);
    let maps = images.vector_values(|_, _, foot| line.velocity_map(set, Vec2::default(), foot));
    assert!(maps.iter().any(|m| m.mixes()));
    let n = keep.len();
    let u: Vec<Vec2> = keep
        .iter()
        .map(|p| Vec2::new(1.0 + p.x * p.y, p.x - 2.0 * p.y))
        .collect();
    let gamma = 0.3;
    let sys = assemble_coupled(&list, &images, &maps, 1.0, gamma, None);
    let x: Vec<f64> = (0..2 * n).map(|r| u[r % n][r / n]).collect();
    let ax = sys.matrix.mul(&x);
    for c in 0..2 {
        let real: Vec<f64> = u.iter().map(|v| v[c]).collect();
        let values: Vec<Vec2> = maps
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

/// The pattern's transpose of a non-symmetric matrix on it (per-pair coefficients, pinned
/// diagonal) is `Csr::transpose`'s, bit for bit; a matrix off the pattern gets none.
#[test]
fn pattern_transpose_is_the_csr_transpose() {
    let (list, images, walls) = half_channel(16, 2.2);
    let pattern = Pattern::new(&list, &images);
    let vals = images.values(|b, _, _| walls[b].phi_bc());
    let c: Vec<f64> = (0..list.n_pairs()).map(|k| 1.0 + (k % 7) as f64).collect();
    let mut a = pattern.assemble(&list, &vals, 0.0, 2.0, Some(&c)).matrix;
    a.add_to_diagonal(0, 1.0);
    assert!(a.asymmetry() > 0.0);
    let t = pattern.transpose(&a).expect("on the pattern");
    let direct = a.transpose();
    assert_eq!((t.offsets, t.cols), (direct.offsets, direct.cols));
    assert!(t
        .vals
        .iter()
        .zip(&direct.vals)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(pattern
        .transpose(&Csr::from_rows(vec![vec![(0, 1.0)]]))
        .is_none());
}

/// A row's columns merged with its diagonal are the sorted distinct set, whether the pairs'
/// columns come increasing (no images) or not (folded images repeat and disorder them).
#[test]
fn row_columns_are_sorted_and_distinct() {
    let mut cols = Vec::new();
    for (pairs, i, want) in [
        (vec![1u32, 4, 9], 5u32, vec![1u32, 4, 5, 9]),
        (vec![1, 4, 9], 0, vec![0, 1, 4, 9]),
        (vec![1, 4, 9], 12, vec![1, 4, 9, 12]),
        (vec![1, 4, 9], 4, vec![1, 4, 9]),
        (vec![], 3, vec![3]),
        (vec![7, 2, 7, 5], 5, vec![2, 5, 7]),
    ] {
        super::sorted_columns(&pairs, i, &mut cols);
        assert_eq!(cols, want, "pairs {pairs:?}, diagonal {i}");
    }
}
