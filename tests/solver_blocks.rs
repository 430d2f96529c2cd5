//! The block L D L^T factorisation against a dense reference (nalgebra's LU
//! and symmetric eigenvalues): solutions and inertia of random symmetric
//! block-tridiagonal matrices, open and closed (corner block), definite and
//! indefinite.

mod support;

use flexcurve::solver::blocks::{BlockTridiag, Factor};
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

/// Factoring through a mask equals factoring the matrix with the masked rows
/// and columns replaced by the identity (`apply_dirichlet`), which it leaves
/// untouched: same solutions, same inertia.
#[test]
fn masked_factor_equals_the_factor_of_the_masked_matrix() {
    let mut rng = Rng::new(8);
    for case in 0..40 {
        let closed = case % 2 == 1;
        let n = 3 + case % 8;
        let shift = if case % 3 == 0 { 12.0 } else { rng.uniform(-2.0, 2.0) };
        let k = random_matrix(&mut rng, n, closed, shift);
        let fixed: Vec<bool> = (0..3 * n).map(|_| rng.uniform(0.0, 1.0) < 0.3).collect();
        let mut masked = k.clone();
        masked.apply_dirichlet(&fixed, 7.0);
        let (mut f1, mut f2) = (Factor::default(), Factor::default());
        let (r1, r2) = (f1.factor(&masked), f2.factor_masked(&k, &fixed, 7.0));
        assert_eq!(r1.is_ok(), r2.is_ok(), "case {case}");
        if r1.is_err() {
            continue;
        }
        assert_eq!(f1.negative, f2.negative, "case {case}: inertia");
        let b: Vec<f64> = (0..3 * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let (mut x1, mut x2) = (b.clone(), b);
        f1.solve_in_place(&mut x1);
        f2.solve_in_place(&mut x2);
        for i in 0..3 * n {
            assert!((x1[i] - x2[i]).abs() <= 1e-12 * (1.0 + x1[i].abs()), "case {case}: x[{i}]");
        }
    }
}
