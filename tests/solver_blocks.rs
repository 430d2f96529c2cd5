//! The block L D L^T factorisation against a dense reference (nalgebra's LU
//! and symmetric eigenvalues): solutions and inertia of random symmetric
//! block-tridiagonal matrices, open and closed (corner block), definite and
//! indefinite.

mod support;

use flexcurve::solver::blocks::{BlockTridiag, Factor};
use flexcurve::solver::chain::{ChainFactor, ChainFactorError, ChainTangent};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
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

/// A random chain tangent: symmetric diagonal blocks with a shift, links
/// and, closed, a corner.
fn random_chain(rng: &mut Rng, n: usize, closed: bool, shift: f64) -> ChainTangent {
    let mut k = ChainTangent::zeros(n, closed);
    for d in k.diag.iter_mut() {
        let a = random_block(rng);
        *d = (a + a.transpose() + Matrix3::identity() * shift).into();
    }
    for l in k.link.iter_mut() {
        *l = Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    }
    if let Some(c) = k.corner.as_mut() {
        *c = Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    }
    k
}

/// The dense matrix of a chain tangent with masked rows and columns replaced
/// by `scale` times the identity, built entry by entry from the definition
/// (row `theta_{v+1}` couples with the block of `v` through `link[v]`).
fn dense_chain(k: &ChainTangent, fixed: &[bool], scale: f64) -> DMatrix<f64> {
    let n = k.n();
    let mut m = DMatrix::zeros(3 * n, 3 * n);
    for v in 0..n {
        for i in 0..3 {
            for j in 0..3 {
                m[(3 * v + i, 3 * v + j)] = k.diag[v][(i, j)];
            }
        }
        let coupled = if v + 1 < n { Some((3 * (v + 1), k.link[v])) } else { k.corner.map(|c| (0, c)) };
        if let Some((row, c)) = coupled {
            for j in 0..3 {
                m[(row, 3 * v + j)] += c[j];
                m[(3 * v + j, row)] += c[j];
            }
        }
    }
    for i in 0..3 * n {
        if fixed[i] {
            for j in 0..3 * n {
                m[(i, j)] = 0.0;
                m[(j, i)] = 0.0;
            }
            m[(i, i)] = scale;
        }
    }
    m
}

/// The chain factorisation (a 3x3 pivot and a rank-one link per vertex)
/// against nalgebra's dense LU and symmetric eigenvalues: solutions of
/// several right-hand sides, inertia, the product, and the general block
/// pattern it converts to; open and closed (cycle opened by masking
/// `theta_0`), definite and indefinite, random masks.
#[test]
fn chain_factor_solves_and_counts_inertia_like_a_dense_reference() {
    let mut rng = Rng::new(11);
    let mut checked = (0, 0);
    for case in 0..400 {
        let closed = case % 2 == 1;
        let n = 2 + case % 11;
        let shift = if case % 3 == 0 { 12.0 } else { rng.uniform(-2.0, 2.0) };
        let k = random_chain(&mut rng, n, closed, shift);
        let mut fixed: Vec<bool> = (0..3 * n).map(|_| rng.uniform(0.0, 1.0) < 0.25).collect();
        // the product and the block pattern, unmasked
        let none = vec![false; 3 * n];
        let full = dense_chain(&k, &none, 1.0);
        let x: Vec<f64> = (0..3 * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut kx = vec![0.0; 3 * n];
        k.mul_vec(&x, &mut kx);
        let prod = &full * DVector::from_vec(x.clone());
        // a rotation's column, added alone, is the product with its unit vector
        let v = case % n;
        let mut col = vec![0.5; 3 * n];
        k.add_theta_column(v, 2.0, &mut col);
        for i in 0..3 * n {
            assert!((col[i] - 0.5 - 2.0 * full[(i, 3 * v)]).abs() < 1e-12, "case {case}: column of theta_{v}, row {i}");
        }
        let blocks = dense(&k.to_blocks());
        for i in 0..3 * n {
            assert!((kx[i] - prod[i]).abs() < 1e-12, "case {case}: product");
            for j in 0..3 * n {
                assert_eq!(blocks[(i, j)], full[(i, j)], "case {case}: block pattern ({i}, {j})");
            }
        }
        let mut f = ChainFactor::default();
        if closed && case % 7 == 1 {
            fixed[0] = false;
            assert_eq!(f.factor_masked(&k, &fixed, 5.0), Err(ChainFactorError::Cycle), "case {case}");
            continue;
        }
        if closed {
            fixed[0] = true;
        }
        let d = dense_chain(&k, &fixed, 5.0);
        if f.factor_masked(&k, &fixed, 5.0).is_err() {
            continue; // a singular pivot: no unpivoted factorisation
        }
        let cols: Vec<Vec<f64>> =
            (0..3).map(|_| (0..3 * n).map(|i| if fixed[i] { 0.0 } else { rng.uniform(-1.0, 1.0) }).collect()).collect();
        let mut xs = cols.clone();
        {
            let mut views: Vec<&mut [f64]> = xs.iter_mut().map(|c| c.as_mut_slice()).collect();
            f.solve_many(&mut views);
        }
        let lu = d.clone().lu();
        for (b, x) in cols.iter().zip(&xs) {
            let reference = lu.solve(&DVector::from_vec(b.clone())).expect("nonsingular");
            let err = (DVector::from_vec(x.clone()) - &reference).amax();
            assert!(err < 1e-8 * reference.amax().max(1.0), "case {case}: solution off by {err}");
        }
        let negatives = d.symmetric_eigen().eigenvalues.iter().filter(|&&l| l < 0.0).count();
        assert_eq!(f.negative, negatives, "case {case}: inertia");
        checked.0 += 1;
        checked.1 += usize::from(negatives > 0);
    }
    assert!(checked.0 > 200 && checked.1 > 50, "too few cases checked: {checked:?}");
}
