//! The block L D L^T factorisation against a dense reference (nalgebra's LU
//! and symmetric eigenvalues): solutions and inertia of random symmetric
//! block-tridiagonal matrices, open and closed (corner block), definite and
//! indefinite.

mod support;

use flexcurve::solver::blocks::{AnchoredFactor, BlockTridiag, Factor};
use nalgebra::{DMatrix, DVector, Matrix3};
use support::Rng;

fn random_block(rng: &mut Rng) -> Matrix3<f64> {
    Matrix3::from_fn(|_, _| rng.uniform(-1.0, 1.0))
}

/// A random symmetric block-tridiagonal matrix with a diagonal shift.
fn random_matrix(rng: &mut Rng, n: usize, closed: bool, shift: f64) -> BlockTridiag {
    let mut k = BlockTridiag::zeros(n, closed);
    for i in 0..n {
        let a = random_block(rng);
        k.diag[i] = a + a.transpose() + Matrix3::identity() * shift;
    }
    for l in k.lower.iter_mut() {
        *l = random_block(rng);
    }
    if let Some(c) = k.corner.as_mut() {
        *c = random_block(rng);
    }
    k
}

fn dense(k: &BlockTridiag) -> DMatrix<f64> {
    let n = k.n();
    let mut m = DMatrix::zeros(3 * n, 3 * n);
    let mut put = |r: usize, c: usize, b: &Matrix3<f64>| {
        for i in 0..3 {
            for j in 0..3 {
                m[(3 * r + i, 3 * c + j)] += b[(i, j)];
            }
        }
    };
    for i in 0..n {
        put(i, i, &k.diag[i]);
        if i + 1 < n {
            put(i + 1, i, &k.lower[i]);
            put(i, i + 1, &k.lower[i].transpose());
        }
    }
    if let Some(c) = &k.corner {
        put(n - 1, 0, c);
        put(0, n - 1, &c.transpose());
    }
    m
}

#[test]
fn block_ldlt_solves_and_counts_inertia_like_a_dense_reference() {
    let mut rng = Rng::new(5);
    for case in 0..60 {
        let closed = case % 2 == 1;
        let n = 3 + case % 9;
        // large shifts: definite; small ones: indefinite
        let shift = if case % 3 == 0 { 12.0 } else { rng.uniform(-2.0, 2.0) };
        let k = random_matrix(&mut rng, n, closed, shift);
        let d = dense(&k);
        let mut f = Factor::default();
        if f.factor(&k).is_err() {
            continue; // a singular pivot block: no unpivoted factorisation
        }
        let b: Vec<f64> = (0..3 * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        let reference = d.clone().lu().solve(&DVector::from_vec(b.clone())).expect("nonsingular");
        let err = (DVector::from_vec(x.clone()) - &reference).amax();
        let cond_guard = reference.amax().max(1.0);
        assert!(err < 1e-8 * cond_guard, "case {case}: solution off by {err}");
        // K x = b through the block product too
        let mut kx = vec![0.0; 3 * n];
        k.mul_vec(&x, &mut kx);
        let prod = &d * DVector::from_vec(x);
        for i in 0..3 * n {
            assert!((kx[i] - prod[i]).abs() < 1e-10);
        }
        let negatives = d.clone().symmetric_eigen().eigenvalues.iter().filter(|&&l| l < 0.0).count();
        assert_eq!(f.negative, negatives, "case {case}: inertia");
        if negatives > 0 {
            let dir = f.negative_direction().expect("indefinite: a direction");
            let v = DVector::from_vec(dir);
            assert!((v.transpose() * &d * &v)[(0, 0)] < 0.0, "case {case}: not a direction of negative curvature");
        } else {
            assert!(f.negative_direction().is_none());
        }
    }
}

#[test]
fn prescribed_rows_become_identity() {
    let mut rng = Rng::new(9);
    let mut k = random_matrix(&mut rng, 5, true, 10.0);
    let mut fixed = vec![false; 15];
    fixed[0] = true;
    fixed[7] = true;
    fixed[14] = true;
    k.apply_dirichlet(&fixed, 3.0);
    let d = dense(&k);
    for i in 0..15 {
        for j in 0..15 {
            if fixed[i] || fixed[j] {
                let expect = if i == j { 3.0 } else { 0.0 };
                assert_eq!(d[(i, j)], expect, "({i}, {j})");
            }
        }
    }
}

/// The anchored factorisation solves the matrix with the anchor's rows and
/// columns taken out, and counts that matrix's negative eigenvalues, like
/// the dense reference; every anchor of open and closed curves.
#[test]
fn anchored_ldlt_solves_the_matrix_without_its_anchor() {
    let mut rng = Rng::new(8);
    for case in 0..60 {
        let closed = case % 2 == 1;
        let n = 3 + case % 8;
        let anchor = (case / 2) % n;
        let shift = if case % 3 == 0 { 12.0 } else { rng.uniform(-2.0, 2.0) };
        let k = random_matrix(&mut rng, n, closed, shift);
        let full = dense(&k);
        let keep: Vec<usize> = (0..3 * n).filter(|i| i / 3 != anchor).collect();
        let d = DMatrix::from_fn(keep.len(), keep.len(), |i, j| full[(keep[i], keep[j])]);
        let mut f = AnchoredFactor::default();
        if f.factor(&k, anchor).is_err() {
            continue;
        }
        let b: Vec<f64> = (0..3 * n).map(|i| if i / 3 == anchor { 0.0 } else { rng.uniform(-1.0, 1.0) }).collect();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        let bk = DVector::from_iterator(keep.len(), keep.iter().map(|&i| b[i]));
        let x_ref = d.clone().lu().solve(&bk).expect("nonsingular");
        for (row, &i) in keep.iter().enumerate() {
            assert!((x[i] - x_ref[row]).abs() <= 1e-8 * (1.0 + x_ref[row].abs()), "case {case}: x[{i}]");
        }
        let eig = d.symmetric_eigen();
        let neg = eig.eigenvalues.iter().filter(|&&l| l < 0.0).count();
        assert_eq!(f.negative, neg, "case {case}: inertia");
    }
}

/// On a clamped chain of 10,000 unit beam elements, a unit force at the free
/// tip deflects it by L^3 / 3EI (linear beam theory, exact for cubic
/// elements): the anchored elimination, from the tip toward the clamp, gets
/// it to round-off, where the plain one, ending on the tip's pivot, does not.
#[test]
fn anchored_ldlt_keeps_the_tip_stiffness_of_a_long_cantilever() {
    use flexcurve::model::{Curve, Material, ModelKind, Point, State};
    use flexcurve::solver::Solver;
    let n = 10_000;
    let curve = Curve::new((0..n).map(|i| Point::new(i as f64, 0.0)).collect(), false).unwrap();
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let k = solver.tangent(State::rest(&curve).as_slice());
    let mut f = AnchoredFactor::default();
    f.factor(&k, 0).unwrap();
    assert_eq!(f.negative, 0);
    let mut x = vec![0.0; 3 * n];
    x[3 * (n - 1) + 1] = 1.0;
    f.solve_in_place(&mut x);
    let len = (n - 1) as f64;
    let v_ref = len.powi(3) / 3.0;
    assert!((x[3 * (n - 1) + 1] - v_ref).abs() < 1e-9 * v_ref, "tip {} vs {v_ref}", x[3 * (n - 1) + 1]);
    // the tip rotation, L^2 / 2EI
    assert!((x[3 * (n - 1) + 2] - len * len / 2.0).abs() < 1e-9 * len * len);
}
