//! The tangent of a chain of elements is block-tridiagonal in 3x3 vertex
//! blocks, plus one corner block when the curve is closed. This module stores
//! it in that pattern (built once per topology, refilled every iteration) and
//! factors it as `L D L^T` with unit block-lower `L` and symmetric 3x3
//! diagonal blocks `D`.
//!
//! For a closed curve the last vertex is treated as a border: eliminating the
//! band fills in the last block row (one extra block per vertex), so the cost
//! stays linear in the number of vertices.
//!
//! By Sylvester's law of inertia the number of negative eigenvalues of the
//! matrix is the sum of those of the `D` blocks: the factorisation tells
//! whether the tangent is positive definite, and a negative block yields a
//! direction of negative curvature (`d = L^-T w`, `d^T K d = w^T D_k w < 0`).

use nalgebra::{Matrix3, Vector3};

/// Symmetric block-tridiagonal matrix (with an optional corner block).
#[derive(Clone, Debug)]
pub struct BlockTridiag {
    /// `diag[i] = K[i][i]`.
    pub diag: Vec<Matrix3<f64>>,
    /// `lower[i] = K[i + 1][i]`.
    pub lower: Vec<Matrix3<f64>>,
    /// `K[n - 1][0]` for a closed curve.
    pub corner: Option<Matrix3<f64>>,
}

impl BlockTridiag {
    pub fn zeros(n: usize, closed: bool) -> Self {
        BlockTridiag {
            diag: vec![Matrix3::zeros(); n],
            lower: vec![Matrix3::zeros(); n.saturating_sub(1)],
            corner: closed.then(Matrix3::zeros),
        }
    }

    pub fn n(&self) -> usize {
        self.diag.len()
    }

    pub fn fill_zero(&mut self) {
        // whole blocks stored (one pass over the slice), not a fill per block
        self.diag.iter_mut().for_each(|m| *m = Matrix3::zeros());
        self.lower.iter_mut().for_each(|m| *m = Matrix3::zeros());
        if let Some(c) = self.corner.as_mut() {
            *c = Matrix3::zeros();
        }
    }

    /// Adds the 6x6 element matrix of the element joining vertices `a` and
    /// `b` (either `b = a + 1`, or the closing element `a = n - 1, b = 0`).
    pub fn add_element(&mut self, a: usize, b: usize, h: &nalgebra::SMatrix<f64, 6, 6>) {
        let haa = h.fixed_view::<3, 3>(0, 0);
        let hbb = h.fixed_view::<3, 3>(3, 3);
        let hba = h.fixed_view::<3, 3>(3, 0);
        self.diag[a] += haa;
        self.diag[b] += hbb;
        if b == a + 1 {
            self.lower[a] += hba;
        } else {
            // closing element: K[a][b] = K[n-1][0] = h_ab
            let hab = h.fixed_view::<3, 3>(0, 3);
            *self.corner.as_mut().expect("closing element on an open curve") += hab;
        }
    }

    /// `y = K x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n();
        for i in 0..n {
            let mut acc = self.diag[i] * v3(x, i);
            if i + 1 < n {
                acc += self.lower[i].transpose() * v3(x, i + 1);
            }
            if i > 0 {
                acc += self.lower[i - 1] * v3(x, i - 1);
            }
            if let Some(c) = &self.corner {
                if i == n - 1 {
                    acc += c * v3(x, 0);
                }
                if i == 0 {
                    acc += c.transpose() * v3(x, n - 1);
                }
            }
            put3(y, i, acc);
        }
    }

    /// Replaces the rows and columns of the masked dofs by those of a scaled
    /// identity (elimination of prescribed dofs, keeping the pattern).
    pub fn apply_dirichlet(&mut self, fixed: &[bool], scale: f64) {
        let n = self.n();
        for v in 0..n {
            for j in 0..3 {
                if !fixed[3 * v + j] {
                    continue;
                }
                for k in 0..3 {
                    self.diag[v][(j, k)] = 0.0;
                    self.diag[v][(k, j)] = 0.0;
                    if v + 1 < n {
                        self.lower[v][(k, j)] = 0.0; // K[v+1][v], column j
                    }
                    if v > 0 {
                        self.lower[v - 1][(j, k)] = 0.0; // K[v][v-1], row j
                    }
                    if let Some(c) = self.corner.as_mut() {
                        if v == n - 1 {
                            c[(j, k)] = 0.0;
                        }
                        if v == 0 {
                            c[(k, j)] = 0.0;
                        }
                    }
                }
                self.diag[v][(j, j)] = scale;
            }
        }
    }

    /// Adds `shift * max(|K_ii|, floor)` to every free diagonal entry.
    pub fn shift_diagonal(&mut self, fixed: &[bool], shift: f64, floor: f64) {
        for (v, d) in self.diag.iter_mut().enumerate() {
            for j in 0..3 {
                if !fixed[3 * v + j] {
                    d[(j, j)] += shift * d[(j, j)].abs().max(floor);
                }
            }
        }
    }

    /// Largest absolute diagonal entry.
    pub fn max_diag(&self) -> f64 {
        self.diag.iter().flat_map(|d| (0..3).map(move |j| d[(j, j)].abs())).fold(0.0, f64::max)
    }
}

#[inline]
pub(crate) fn v3(x: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2])
}

#[inline]
pub(crate) fn put3(y: &mut [f64], i: usize, v: Vector3<f64>) {
    y[3 * i] = v.x;
    y[3 * i + 1] = v.y;
    y[3 * i + 2] = v.z;
}

/// Why a factorisation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularBlock {
    /// Vertex whose pivot block is singular.
    pub vertex: usize,
}

/// `L D L^T` factors of a [`BlockTridiag`].
#[derive(Clone, Debug, Default)]
pub struct Factor {
    dinv: Vec<Matrix3<f64>>,
    /// `l[i] = L[i + 1][i]` (band part).
    l: Vec<Matrix3<f64>>,
    /// `w[i] = L[n - 1][i]` for a closed curve (border row).
    w: Vec<Matrix3<f64>>,
    closed: bool,
    /// Number of negative eigenvalues of the matrix.
    pub negative: usize,
    /// First pivot block with a negative eigenvalue, with its eigenvector.
    neg_block: Option<(usize, Vector3<f64>)>,
}

/// Inverse of a symmetric 3x3 block, counting its negative eigenvalues.
/// With `modify`, negative eigenvalues are replaced by their magnitude (a
/// modified Cholesky in the spirit of Gill and Murray): the factor is then of
/// a positive definite matrix close to the tangent, whose Newton step is a
/// descent direction. The count is of this block's negative eigenvalues;
/// over a factorisation, once a pivot is modified the later Schur
/// complements are of the modified matrix, so the total can exceed the
/// tangent's inertia (a reviewer's 2-vertex case: 2 against 1).
#[inline(always)]
pub(crate) fn invert_pivot(d: &Matrix3<f64>, scale: f64, modify: bool) -> Option<(Matrix3<f64>, usize, Option<Vector3<f64>>)> {
    // Fast path: positive definite by Sylvester's criterion (leading minors),
    // and well conditioned enough (det > c tr^3 implies lambda_min > c
    // lambda_max); then the inverse is the adjugate over the determinant.
    let (a, b, c) = (d[(0, 0)], d[(0, 1)], d[(0, 2)]);
    let (e, f, i) = (d[(1, 1)], d[(1, 2)], d[(2, 2)]);
    let (co00, co01, co02) = (e * i - f * f, c * f - b * i, b * f - c * e);
    let det = a * co00 + b * co01 + c * co02;
    let tr = a + e + i;
    let bound = if modify { 1e3 * PIVOT_FLOOR } else { 1e-15 };
    if a > 0.0 && a * e - b * b > 0.0 && det > bound * tr * tr * tr {
        let (co11, co12, co22) = (a * i - c * c, b * c - a * f, a * e - b * b);
        let inv = Matrix3::new(co00, co01, co02, co01, co11, co12, co02, co12, co22) / det;
        return Some((inv, 0, None));
    }
    invert_pivot_slow(d, scale, modify)
}

/// Pivot eigenvalues below this fraction of the block's largest are lost to
/// cancellation in the Schur complements of a long chain; with `modify` they
/// are raised to it, so the factor stays finite.
const PIVOT_FLOOR: f64 = 1e-12;

/// [`invert_pivot`] past its fast path: indefinite, singular or badly
/// conditioned blocks.
#[cold]
#[inline(never)]
fn invert_pivot_slow(d: &Matrix3<f64>, scale: f64, modify: bool) -> Option<(Matrix3<f64>, usize, Option<Vector3<f64>>)> {
    const FLOOR: f64 = PIVOT_FLOOR;
    if !modify {
        if let Some(ch) = d.cholesky() {
            return Some((ch.inverse(), 0, None));
        }
    }
    let eig = d.symmetric_eigen();
    let tiny = 1e-14 * scale.max(f64::MIN_POSITIVE);
    let top = eig.eigenvalues.amax();
    let mut negative = 0;
    let mut most_negative: Option<(f64, Vector3<f64>)> = None;
    for k in 0..3 {
        let lam = eig.eigenvalues[k];
        if !lam.is_finite() || (!modify && lam.abs() <= tiny) {
            return None;
        }
        if lam < -FLOOR * top {
            negative += 1;
            if most_negative.is_none_or(|(m, _)| lam < m) {
                most_negative = Some((lam, eig.eigenvectors.column(k).into_owned()));
            }
        }
    }
    if modify && top <= tiny {
        return None;
    }
    let mut inv = Matrix3::zeros();
    for k in 0..3 {
        let v = eig.eigenvectors.column(k);
        let lam = eig.eigenvalues[k];
        let lam = if modify { lam.abs().max(FLOOR * top) } else { lam };
        inv += v * v.transpose() / lam;
    }
    Some((inv, negative, most_negative.map(|(_, v)| v)))
}

impl Factor {
    /// Factors `k` (reusing this factor's storage) as an exact, possibly
    /// indefinite `L D L^T`.
    pub fn factor(&mut self, k: &BlockTridiag) -> Result<(), SingularBlock> {
        self.factor_with(k, false, None)
    }

    /// Factors `k` with the masked dofs' rows and columns replaced by those
    /// of `scale` times the identity (as [`BlockTridiag::apply_dirichlet`]
    /// would, without touching `k`); `scale` is also the scale of the
    /// pivots' singularity test (the largest diagonal entry, say).
    pub fn factor_masked(&mut self, k: &BlockTridiag, fixed: &[bool], scale: f64) -> Result<(), SingularBlock> {
        self.factor_with(k, false, Some((fixed, scale)))
    }

    /// Factors `k`, replacing negative pivot eigenvalues by their magnitude
    /// (see [`invert_pivot`]); `negative` counts the negative pivot
    /// eigenvalues met, which past a modified pivot may exceed the
    /// tangent's inertia.
    pub fn factor_modified(&mut self, k: &BlockTridiag) -> Result<(), SingularBlock> {
        self.factor_with(k, true, None)
    }

    fn factor_with(&mut self, k: &BlockTridiag, modify: bool, mask: Option<(&[bool], f64)>) -> Result<(), SingularBlock> {
        let n = k.n();
        let scale = match mask {
            Some((_, s)) => s,
            None => k.max_diag(),
        };
        // Blocks as read through the mask.
        let fixed3 = |v: usize| -> [bool; 3] {
            mask.map_or([false; 3], |(f, _)| [f[3 * v], f[3 * v + 1], f[3 * v + 2]])
        };
        let off = |b: &Matrix3<f64>, row: usize, col: usize| -> Matrix3<f64> {
            let (fr, fc) = (fixed3(row), fixed3(col));
            if fr == [false; 3] && fc == [false; 3] {
                return *b;
            }
            Matrix3::from_fn(|i, j| if fr[i] || fc[j] { 0.0 } else { b[(i, j)] })
        };
        let diag = |v: usize| -> Matrix3<f64> {
            let Some((_, s)) = mask else { return k.diag[v] };
            let f = fixed3(v);
            if f == [false; 3] {
                return k.diag[v];
            }
            Matrix3::from_fn(|i, j| {
                if f[i] || f[j] {
                    if i == j { s } else { 0.0 }
                } else {
                    k.diag[v][(i, j)]
                }
            })
        };
        let lower = |i: usize| off(&k.lower[i], i + 1, i);
        // A corner the mask empties leaves an open band (no border to fill).
        let closed = k.corner.is_some_and(|c| off(&c, n - 1, 0) != Matrix3::zeros());
        let m = if closed { n - 1 } else { n };
        self.closed = closed;
        self.negative = 0;
        self.neg_block = None;
        self.dinv.clear();
        self.l.clear();
        self.w.clear();

        let mut border_row: Vec<Matrix3<f64>> = Vec::new();
        let mut d_border = Matrix3::zeros();
        if closed {
            border_row = vec![Matrix3::zeros(); m];
            border_row[0] = off(&k.corner.unwrap(), n - 1, 0);
            border_row[m - 1] += lower(m - 1);
            d_border = diag(n - 1);
        }

        let mut d = diag(0);
        for i in 0..m {
            let (dinv, neg, vec) = invert_pivot(&d, scale, modify).ok_or(SingularBlock { vertex: i })?;
            self.note_negative(i, neg, vec);
            self.dinv.push(dinv);
            let b = if i + 1 < n { lower(i) } else { Matrix3::zeros() };
            if i + 1 < m {
                let li = b * dinv;
                d = diag(i + 1) - li * b.transpose();
                d = 0.5 * (d + d.transpose());
                self.l.push(li);
            }
            if closed {
                let e = border_row[i];
                let wi = e * dinv;
                d_border -= wi * e.transpose();
                if i + 1 < m {
                    border_row[i + 1] -= wi * b.transpose();
                }
                self.w.push(wi);
            }
        }
        if closed {
            d_border = 0.5 * (d_border + d_border.transpose());
            let (dinv, neg, vec) = invert_pivot(&d_border, scale, modify).ok_or(SingularBlock { vertex: n - 1 })?;
            self.note_negative(n - 1, neg, vec);
            self.dinv.push(dinv);
        }
        Ok(())
    }

    fn note_negative(&mut self, i: usize, neg: usize, vec: Option<Vector3<f64>>) {
        self.negative += neg;
        if self.neg_block.is_none() {
            if let Some(v) = vec {
                self.neg_block = Some((i, v));
            }
        }
    }

    pub fn is_positive_definite(&self) -> bool {
        self.negative == 0
    }

    fn n(&self) -> usize {
        self.dinv.len()
    }

    /// Solves `K x = b` in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        self.solve_many(&mut [x]);
    }

    /// Solves `K x = b` in place for several right-hand sides at once: two
    /// passes over the factor (forward with the diagonal, then back), each
    /// block read once for all of them, the columns' chains of dependent
    /// operations interleaved.
    pub fn solve_many(&self, xs: &mut [&mut [f64]]) {
        let n = self.n();
        let m = if self.closed { n - 1 } else { n };
        let mut zb: Vec<Vector3<f64>> = if self.closed { xs.iter().map(|x| v3(x, n - 1)).collect() } else { Vec::new() };
        // forward, L z = b, and y = D^-1 z as each z_i is final
        for i in 0..m {
            for (c, x) in xs.iter_mut().enumerate() {
                let zi = v3(x, i);
                if i + 1 < m {
                    let zn = v3(x, i + 1) - self.l[i] * zi;
                    put3(x, i + 1, zn);
                }
                if self.closed {
                    zb[c] -= self.w[i] * zi;
                }
                put3(x, i, self.dinv[i] * zi);
            }
        }
        if self.closed {
            for (c, x) in xs.iter_mut().enumerate() {
                put3(x, n - 1, self.dinv[n - 1] * zb[c]);
            }
        }
        // back, x = L^-T y
        for i in (0..m).rev() {
            for x in xs.iter_mut() {
                let mut xi = v3(x, i);
                if i + 1 < m {
                    xi -= self.l[i].transpose() * v3(x, i + 1);
                }
                if self.closed {
                    xi -= self.w[i].transpose() * v3(x, n - 1);
                }
                put3(x, i, xi);
            }
        }
    }

    /// `x <- L^-T x`.
    fn back_substitute(&self, x: &mut [f64]) {
        let n = self.n();
        let m = if self.closed { n - 1 } else { n };
        let xb = if self.closed { Some(v3(x, n - 1)) } else { None };
        for i in (0..m).rev() {
            let mut xi = v3(x, i);
            if i + 1 < m {
                xi -= self.l[i].transpose() * v3(x, i + 1);
            }
            if let Some(xb) = xb {
                xi -= self.w[i].transpose() * xb;
            }
            put3(x, i, xi);
        }
    }

    /// A direction of negative curvature when the matrix is indefinite.
    pub fn negative_direction(&self) -> Option<Vec<f64>> {
        let (k, w) = self.neg_block?;
        let mut x = vec![0.0; 3 * self.n()];
        put3(&mut x, k, w);
        self.back_substitute(&mut x);
        Some(x)
    }
}

