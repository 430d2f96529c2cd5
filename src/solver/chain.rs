//! The Newton system in chain coordinates: the accurate solve of long curves.
//!
//! In absolute coordinates `(x, y, theta)` per vertex, the tangent of a long
//! chain is hopeless to factor accurately: a vertex's lateral stiffness acts
//! on every rotation beyond it with a lever arm, so the round-off of any
//! elimination grows like `eps (L / l)^3` (L the curve's length, l a
//! segment's). At 100,000 unit segments that is of order one: the pivots are
//! wrong in their first digit, whatever the order of elimination.
//!
//! Chain coordinates remove the lever arms. The unknowns are, per vertex `v`,
//! its rotation `theta_v` and the chord `d_v = x_{v+1} - x_v` of the element
//! that leaves it, plus the position of vertex 0 (the base); then
//! `x_k = x_0 + sum_{e<k} d_e`. An element's energy depends only on its chord
//! and end rotations, so the tangent in these coordinates is again
//! block-tridiagonal in `(theta_v, d_v)` blocks, assembled straight from the
//! element Hessians (never from the absolute tangent), and its rigid rotation
//! is `theta += 1, d_e += J d_e`: bounded entries, no growth. Eliminated
//! from one end, every pivot is the stiffness of a few elements.
//!
//! Rotations prescribed in the curve (`theta` fixed) are eliminated as they
//! are. Prescribed positions become dense constraint rows (`x_0 + sum_{e<k}
//! d_e = x_k`) joined by Lagrange multipliers, with the base and, where no
//! rotation is held, one released rotation (`theta_0`, held in the factor
//! and freed again), through a small dense system: the bordered system
//!
//! ```text
//! [ K_NN  K_NR  -C_N^T ] [dz_N]   [ b_N ]
//! [ K_RN  K_RR  -C_R^T ] [dz_R] = [ b_R ]
//! [ -C_N  -C_R     0   ] [ l  ]   [ -g  ]
//! ```
//!
//! whose Schur complement `T` of `K_NN` is at most a few dozen rows. By
//! Haynsworth's inertia additivity the tangent on the free dofs has
//! `neg(K_NN) + neg(T) - |C|` negative eigenvalues, which tells a stable
//! equilibrium from a saddle as the plain factorisation does. A closed curve
//! adds the two closure rows `sum_e d_e = 0` and releases `theta_0`, which
//! also opens its cycle.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::blocks::{BlockTridiag, invert_pivot, put3, v3};

/// Constraint rows joined through the dense system at most; past this the
/// caller falls back to the plain elimination.
pub const MAX_ROWS: usize = 48;

/// The tangent in chain coordinates. An element joining `a` and `b` reads
/// only `theta_a`, its chord `d_a` and `theta_b`, so the tangent is, per
/// vertex, a symmetric 3x3 block over `(theta_v, d_v)`, coupled to the next
/// vertex only through `theta_{v+1}`: a vector per vertex, not a block.
/// A closed curve's closing element couples `theta_0` with the last block.
#[derive(Clone, Debug)]
pub struct ChainTangent {
    /// `diag[v]`: the block of `(theta_v, d_v)`.
    pub diag: Vec<Matrix3<f64>>,
    /// `link[v]`: the coupling of `theta_{v+1}` with the block of `v`.
    pub link: Vec<Vector3<f64>>,
    /// The coupling of `theta_0` with the block of `n - 1` (closed curves).
    pub corner: Option<Vector3<f64>>,
}

impl ChainTangent {
    pub fn zeros(n: usize, closed: bool) -> Self {
        ChainTangent {
            diag: vec![Matrix3::zeros(); n],
            link: vec![Vector3::zeros(); n.saturating_sub(1)],
            corner: closed.then(Vector3::zeros),
        }
    }

    pub fn n(&self) -> usize {
        self.diag.len()
    }

    /// Adds the core Hessian `h` (over `(theta_a, d, theta_b)`, see
    /// [`super::element::CORE`]) of the element joining `a` and `b`: either
    /// `b = a + 1`, or the closing element `a = n - 1, b = 0`.
    pub fn add_core(&mut self, a: usize, b: usize, h: &[[f64; 4]; 4]) {
        add_core_blocks(&mut self.diag[a], h);
        self.diag[b][(0, 0)] += h[3][3];
        let link = if b == a + 1 { &mut self.link[a] } else { self.corner.as_mut().expect("a closing element on a closed curve") };
        *link += Vector3::new(h[3][0], h[3][1], h[3][2]);
    }

    /// `y = K x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n();
        for v in 0..n {
            let mut acc = self.diag[v] * v3(x, v);
            if v + 1 < n {
                acc += self.link[v] * x[3 * (v + 1)];
            }
            if v > 0 {
                acc.x += self.link[v - 1].dot(&v3(x, v - 1));
            }
            if let Some(c) = &self.corner {
                if v == n - 1 {
                    acc += c * x[0];
                }
                if v == 0 {
                    acc.x += c.dot(&v3(x, n - 1));
                }
            }
            put3(y, v, acc);
        }
    }

    /// Largest absolute diagonal entry (NaN entries ignored).
    pub fn max_diag(&self) -> f64 {
        let bigger = |m: f64, v: f64| if v.abs() > m { v.abs() } else { m };
        self.diag.iter().fold(0.0, |m, d| bigger(bigger(bigger(m, d[(0, 0)]), d[(1, 1)]), d[(2, 2)]))
    }

    /// `y += s K e`, `e` the unit vector of `theta_v`: the column of a
    /// rotation has its block's first column, the link into it (from the
    /// block before) and the first entry of its own link (to the next
    /// rotation), or the corner's for the ends of a closed curve.
    pub fn add_theta_column(&self, v: usize, s: f64, y: &mut [f64]) {
        let n = self.n();
        for i in 0..3 {
            y[3 * v + i] += s * self.diag[v][(i, 0)];
        }
        if v > 0 {
            for i in 0..3 {
                y[3 * (v - 1) + i] += s * self.link[v - 1][i];
            }
        }
        if v + 1 < n {
            y[3 * (v + 1)] += s * self.link[v][0];
        }
        if let Some(c) = &self.corner {
            if v == 0 {
                for i in 0..3 {
                    y[3 * (n - 1) + i] += s * c[i];
                }
            }
            if v == n - 1 {
                y[0] += s * c[0];
            }
        }
    }

    /// The same matrix in the general block pattern (for references).
    pub fn to_blocks(&self) -> BlockTridiag {
        let n = self.n();
        let mut k = BlockTridiag::zeros(n, self.corner.is_some());
        k.diag.clone_from(&self.diag);
        for (v, c) in self.link.iter().enumerate() {
            k.lower[v].set_row(0, &c.transpose());
        }
        if let (Some(kc), Some(c)) = (k.corner.as_mut(), &self.corner) {
            kc.set_column(0, c);
        }
        k
    }
}

/// `block += h[0..3][0..3]`.
#[inline]
pub(crate) fn add_core_blocks(block: &mut Matrix3<f64>, h: &[[f64; 4]; 4]) {
    for i in 0..3 {
        for j in 0..3 {
            block[(i, j)] += h[i][j];
        }
    }
}

/// Why the chain factorisation did not apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainFactorError {
    /// A pivot block is singular (to the scale given).
    Singular { vertex: usize },
    /// A closed curve's `theta_0` is not masked: its cycle stays closed.
    Cycle,
}

/// `L D L^T` of a [`ChainTangent`] whose cycle (if any) the mask opens. Its
/// unit lower factor has a single nonzero row below each pivot, so one
/// pivot costs a 3x3 inverse and a rank-one update of one entry, and a solve
/// a 3x3 product and two 3-term dot products per vertex and right-hand side.
#[derive(Clone, Debug, Default)]
pub struct ChainFactor {
    /// Inverse pivot blocks `D_v^-1`.
    pinv: Vec<Matrix3<f64>>,
    /// `l[v] = D_v^-1 c_v`, `c_v` the (masked) link of `theta_{v+1}`.
    l: Vec<Vector3<f64>>,
    /// Number of negative eigenvalues of the (masked) matrix.
    pub negative: usize,
}

impl ChainFactor {
    /// Factors `k` with the masked dofs' rows and columns replaced by those
    /// of `scale` times the identity (`scale` is also the scale of the
    /// pivots' singularity test). On a closed curve `fixed[0]` (`theta_0`)
    /// must be set, else [`ChainFactorError::Cycle`].
    pub fn factor_masked(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64) -> Result<(), ChainFactorError> {
        self.factor_with(k, fixed, scale, false)
    }

    /// [`ChainFactor::factor_masked`] with negative pivot eigenvalues
    /// replaced by their magnitude (see [`invert_pivot`]): the factor of a
    /// positive definite matrix near the tangent, whose step is a descent
    /// direction; `negative` counts the negative pivot eigenvalues met.
    pub fn factor_masked_modified(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64) -> Result<(), ChainFactorError> {
        self.factor_with(k, fixed, scale, true)
    }

    fn factor_with(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64, modify: bool) -> Result<(), ChainFactorError> {
        let n = k.n();
        if k.corner.is_some() && !fixed[0] {
            return Err(ChainFactorError::Cycle);
        }
        self.pinv.clear();
        self.l.clear();
        self.negative = 0;
        let mut schur = 0.0;
        for v in 0..n {
            let f = [fixed[3 * v], fixed[3 * v + 1], fixed[3 * v + 2]];
            let mut d = k.diag[v];
            if f != [false; 3] {
                for i in 0..3 {
                    for j in 0..3 {
                        if f[i] || f[j] {
                            d[(i, j)] = if i == j { scale } else { 0.0 };
                        }
                    }
                }
            }
            d[(0, 0)] -= schur;
            let (pinv, neg, _) = invert_pivot(&d, scale, modify).ok_or(ChainFactorError::Singular { vertex: v })?;
            self.negative += neg;
            self.pinv.push(pinv);
            if v + 1 < n {
                let mut c = k.link[v];
                if fixed[3 * (v + 1)] {
                    c = Vector3::zeros();
                }
                for i in 0..3 {
                    if f[i] {
                        c[i] = 0.0;
                    }
                }
                let l = pinv * c;
                schur = c.dot(&l);
                self.l.push(l);
            }
        }
        Ok(())
    }

    pub fn solve_in_place(&self, x: &mut [f64]) {
        self.solve_many(&mut [x]);
    }

    /// Solves `K x = b` in place for several right-hand sides at once.
    pub fn solve_many(&self, xs: &mut [&mut [f64]]) {
        let n = self.pinv.len();
        // Vertex by vertex, every column at once: each column's pass is one
        // chain of dependent operations, so interleaving them overlaps the
        // chains.
        // forward, L z = b, then y = D^-1 z
        let mut prev = vec![0.0; xs.len()];
        for v in 0..n {
            let (pinv, l) = (&self.pinv[v], self.l.get(v));
            for (x, p) in xs.iter_mut().zip(prev.iter_mut()) {
                let mut z = v3(x, v);
                z.x -= *p;
                if let Some(l) = l {
                    *p = l.dot(&z);
                }
                put3(x, v, pinv * z);
            }
        }
        // back, x = L^-T y
        for v in (0..n.saturating_sub(1)).rev() {
            let l = self.l[v];
            for x in xs.iter_mut() {
                let next = x[3 * (v + 1)];
                let xi = v3(x, v) - l * next;
                put3(x, v, xi);
            }
        }
    }
}

/// A prescribed position (or a closure condition) as a constraint row.
#[derive(Clone, Copy, Debug)]
struct Row {
    /// Component: 0 for x, 1 for y.
    comp: usize,
    /// The row covers the chords `d_e`, `e < upto`.
    upto: usize,
    /// Whether the base appears in it (every row but the closure's).
    base: bool,
}

/// The chain dofs held in the factor for the absolute mask `fixed`:
/// prescribed rotations, the missing chord of an open curve's last vertex,
/// and the released rotation (`theta_0`, freed again through the dense
/// system; returned apart) where no rotation is held or the curve is closed.
pub fn chain_mask(fixed: &[bool], closed: bool) -> (Vec<bool>, Option<usize>) {
    let n = fixed.len() / 3;
    let any_rotation_held = (0..n).any(|v| fixed[3 * v + 2]);
    let released = (!fixed[2] && (closed || !any_rotation_held)).then_some(0usize);
    let mut zfixed = Vec::with_capacity(3 * n);
    for v in 0..n {
        let no_chord = !closed && v == n - 1;
        zfixed.extend([fixed[3 * v + 2] || released == Some(3 * v), no_chord, no_chord]);
    }
    (zfixed, released)
}

/// `sum_i a_i x_i` over the indices `nz` where `a` is nonzero.
fn sparse_dot(a: &[f64], nz: &[usize], x: &[f64]) -> f64 {
    nz.iter().map(|&i| a[i] * x[i]).sum()
}

/// Each row's product `C x` with a vector (the sum of its component over
/// the chords it covers), all in one pass over the chords.
fn row_dots(rows: &[Row], n: usize, x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by_key(|&c| rows[c].upto);
    let mut out = vec![0.0; rows.len()];
    let (mut acc, mut e) = ([0.0f64; 2], 0);
    for c in order {
        let upto = rows[c].upto.min(n);
        // four partial sums per component, so that the additions overlap
        let mut part = [0.0f64; 8];
        let quads = e + (upto - e) / 4 * 4;
        for q in x[3 * e..3 * quads].chunks_exact(12) {
            for k in 0..4 {
                part[2 * k] += q[3 * k + 1];
                part[2 * k + 1] += q[3 * k + 2];
            }
        }
        for k in 0..2 {
            acc[k] += (part[k] + part[2 + k]) + (part[4 + k] + part[6 + k]);
        }
        e = quads;
        while e < upto {
            acc[0] += x[3 * e + 1];
            acc[1] += x[3 * e + 2];
            e += 1;
        }
        out[c] = acc[rows[c].comp];
    }
    out
}

impl Row {
    /// The chain dofs the row's `C_N` holds a one at: its component of the
    /// chords it covers (on a curve of `n` vertices); the reference the
    /// one-pass products are tested against.
    #[cfg(test)]
    fn chords(&self, n: usize) -> impl Iterator<Item = usize> + use<> {
        let comp = self.comp;
        (0..self.upto.min(n)).map(move |e| 3 * e + 1 + comp)
    }
}

/// Working storage of the chain solve: the factor, what was prepared with
/// it for further right-hand sides, and vectors reused from call to call
/// (each overwritten whole, so never cleared).
#[derive(Clone, Debug, Default)]
pub struct ChainSolve {
    factor: ChainFactor,
    prepared: Option<Prepared>,
    b0: Vec<f64>,
    pool: Vec<Vec<f64>>,
}

/// Everything of one factorisation that does not depend on the right-hand
/// side: the constraint rows, the responses `Y = K^-1 K_NR` and `Z = K^-1
/// C_N^T`, and the dense system `T` (scaled, as its eigen-decomposition).
#[derive(Clone, Debug)]
struct Prepared {
    /// The mask it was prepared for.
    fixed: Vec<bool>,
    /// Whether its factor is of the modified (positive definite) tangent.
    modified: bool,
    rows: Vec<Row>,
    /// The chain dofs the factor holds (see [`chain_mask`]), as a list.
    zheld: Vec<usize>,
    /// The vertices whose rotation is prescribed, in order.
    turned: Vec<usize>,
    /// The prescribed dofs (of `fixed`), in order.
    held: Vec<usize>,
    released: Option<usize>,
    /// The released rotation's column of the tangent (off its own row) and
    /// its nonzero entries.
    kcol: Vec<f64>,
    knz: Vec<usize>,
    ycol: Option<Vec<f64>>,
    zcols: Vec<Option<Vec<f64>>>,
    /// `[base x, base y, released?]`: the first `nr` unknowns of `T`.
    nr: usize,
    /// Diagonal scaling of `T`.
    d: Vec<f64>,
    eig: nalgebra::SymmetricEigen<f64, nalgebra::Dyn>,
}

impl ChainSolve {
    /// The Newton step `dq` (absolute coordinates) for the residual `r`
    /// (zero on fixed dofs) with prescribed increments `g` on the fixed dofs
    /// (zero if `None`), from the chain tangent `krel`. Returns the number of
    /// negative eigenvalues of the tangent on the free dofs, filling `dq`
    /// only when it is zero; `None` when this solve does not apply (too many
    /// constraint rows, a singular factor or border), so that the caller
    /// falls back to the plain elimination.
    pub fn step(&mut self, krel: &ChainTangent, r: &[f64], g: Option<&[f64]>, fixed: &[bool], dq: &mut [f64]) -> Option<usize> {
        let negative = self.prepare(krel, fixed, false)?;
        if negative > 0 {
            return Some(negative);
        }
        self.solve_prepared(krel, r, g, dq, false)
    }

    /// A modified Newton step for an indefinite tangent: [`ChainSolve::step`]
    /// with `K_NN`'s negative pivot eigenvalues replaced by their magnitude,
    /// a descent direction for the constrained problem; `false` (nothing
    /// written) when the modified system is not positive definite on the
    /// constraints either (the released rotation's part) or the solve does
    /// not apply.
    pub fn step_modified(&mut self, krel: &ChainTangent, r: &[f64], fixed: &[bool], dq: &mut [f64]) -> bool {
        if self.prepare(krel, fixed, true) != Some(0) {
            return false;
        }
        // no refinement: it would pull the step back toward the true tangent's
        self.solve_prepared(krel, r, None, dq, false) == Some(0)
    }

    /// [`ChainSolve::step`] with the factor of the latest one that found the
    /// tangent positive definite, if it was for the same `fixed` mask:
    /// `None` if there is none. A step from a factor made at a nearby
    /// configuration (a predictor from the previous equilibrium, say); with
    /// `refine`, one step of iterative refinement against `krel` (which
    /// the factor is not of) follows whatever the cancellation.
    pub fn step_again(&mut self, krel: &ChainTangent, r: &[f64], g: Option<&[f64]>, fixed: &[bool], dq: &mut [f64], refine: bool) -> Option<usize> {
        if !self.prepared.as_ref().is_some_and(|p| !p.modified && p.fixed == fixed) {
            return None;
        }
        self.solve_prepared(krel, r, g, dq, refine)
    }

    /// Forgets the prepared factor (its tangent is no longer near).
    pub fn forget(&mut self) {
        self.prepared = None;
    }

    /// A fresh column for a solve (from the pool, not cleared).
    fn column(&mut self, n3: usize) -> Vec<f64> {
        let mut v = self.pool.pop().unwrap_or_default();
        v.resize(n3, 0.0);
        v
    }

    /// Factors `K_NN` for the mask `fixed` and prepares the dense system;
    /// returns the inertia of the tangent on the free dofs (a prepared factor
    /// is kept only when it is zero).
    fn prepare(&mut self, krel: &ChainTangent, fixed: &[bool], modify: bool) -> Option<usize> {
        let n = krel.n();
        let closed = krel.corner.is_some();
        let n3 = 3 * n;
        if let Some(old) = self.prepared.take() {
            self.pool.extend(old.ycol);
            self.pool.extend(old.zcols.into_iter().flatten());
        }

        // Constraint rows: prescribed positions, and closure.
        let mut rows: Vec<Row> = Vec::new();
        for k in 0..n {
            for comp in 0..2 {
                if fixed[3 * k + comp] {
                    rows.push(Row { comp, upto: k, base: true });
                }
            }
        }
        if closed {
            rows.extend((0..2).map(|comp| Row { comp, upto: n, base: false }));
        }
        if rows.len() > MAX_ROWS {
            return None;
        }

        let (zfixed, released) = chain_mask(fixed, closed);
        // The released rotation's column of the tangent (off its own row).
        let mut kcol = Vec::new();
        let mut k_released = 0.0;
        if let Some(z) = released {
            kcol.resize(n3, 0.0);
            krel.add_theta_column(z / 3, 1.0, &mut kcol);
            k_released = kcol[z];
            for i in 0..n3 {
                if zfixed[i] {
                    kcol[i] = 0.0;
                }
            }
        }
        let knz: Vec<usize> = (0..n3).filter(|&i| released.is_some() && kcol[i] != 0.0).collect();

        // Factor K_NN.
        let scale = krel.max_diag().max(f64::MIN_POSITIVE);
        if modify {
            self.factor.factor_masked_modified(krel, &zfixed, scale).ok()?;
        } else {
            self.factor.factor_masked(krel, &zfixed, scale).ok()?;
        }
        // One multi-column solve: Y = K^-1 K_NR and Z = K^-1 C_N^T (a row's
        // C_N: ones on its chords' component).
        let mut cols: Vec<Vec<f64>> = Vec::new();
        if released.is_some() {
            let mut y = self.column(n3);
            y.copy_from_slice(&kcol);
            cols.push(y);
        }
        let zrows: Vec<usize> = (0..rows.len()).filter(|&c| rows[c].upto > 0).collect();
        for &c in &zrows {
            let (comp, upto) = (rows[c].comp, rows[c].upto.min(n));
            let mut col = self.column(n3);
            col.fill(0.0);
            for v in 0..upto {
                let i = 3 * v + 1 + comp;
                if !zfixed[i] {
                    col[i] = 1.0;
                }
            }
            cols.push(col);
        }
        {
            let mut views: Vec<&mut [f64]> = cols.iter_mut().map(|c| c.as_mut_slice()).collect();
            self.factor.solve_many(&mut views);
        }
        let mut cols = cols.into_iter();
        let ycol = released.map(|_| cols.next().expect("Y"));
        let mut zcols: Vec<Option<Vec<f64>>> = vec![None; rows.len()];
        for &c in &zrows {
            zcols[c] = cols.next();
        }

        // The dense system: unknowns [base x, base y, released?, multipliers].
        let nr = 2 + usize::from(released.is_some());
        let nc = rows.len();
        let size = nr + nc;
        let mut t = DMatrix::<f64>::zeros(size, size);
        if let Some(y) = &ycol {
            t[(2, 2)] = k_released - sparse_dot(&kcol, &knz, y);
        }
        let ydots = ycol.as_ref().map(|y| row_dots(&rows, n, y));
        let zdots: Vec<Option<Vec<f64>>> = zcols.iter().map(|z| z.as_ref().map(|z| row_dots(&rows, n, z))).collect();
        for (c, row) in rows.iter().enumerate() {
            let ic = nr + c;
            if row.base {
                t[(ic, row.comp)] = -1.0;
                t[(row.comp, ic)] = -1.0;
            }
            if let Some(dots) = &ydots {
                t[(ic, 2)] = dots[c];
                t[(2, ic)] = dots[c];
            }
            for (c2, dots) in zdots.iter().enumerate() {
                if let Some(dots) = dots {
                    t[(ic, nr + c2)] = -dots[c];
                }
            }
        }
        // Symmetrise the compliance block (its two halves are computed apart).
        for i in nr..size {
            for j in nr..i {
                let m = 0.5 * (t[(i, j)] + t[(j, i)]);
                t[(i, j)] = m;
                t[(j, i)] = m;
            }
        }
        // Inertia and solve on the diagonally scaled system (a congruence).
        // The released rotation's row is scaled by its unreduced stiffness (its
        // Schur pivot is a round-off-sized zero when it is the rigid rotation);
        // the base rows, which have no diagonal, so that their largest scaled
        // coupling is one.
        let mut d: Vec<f64> = (0..size)
            .map(|i| {
                let tii = if released.is_some() && i == 2 { k_released } else { t[(i, i)] };
                if tii != 0.0 { 1.0 / tii.abs().sqrt() } else { 1.0 }
            })
            .collect();
        for comp in 0..2 {
            let m = (nr..size).map(|j| t[(comp, j)].abs() * d[j]).fold(0.0f64, f64::max);
            if m > 0.0 {
                d[comp] = 1.0 / m;
            }
        }
        let ts = DMatrix::from_fn(size, size, |i, j| d[i] * t[(i, j)] * d[j]);
        let eig = ts.symmetric_eigen();
        let top = eig.eigenvalues.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        if !top.is_finite() || eig.eigenvalues.iter().any(|l| l.abs() <= 1e-13 * top) {
            return None;
        }
        let neg_t = eig.eigenvalues.iter().filter(|&&l| l < 0.0).count();
        // (a modified factor is positive definite: only T's part counts)
        let neg_k = if modify { 0 } else { self.factor.negative };
        let negative = (neg_k + neg_t).checked_sub(nc)?;
        if negative == 0 {
            self.prepared = Some(Prepared {
                fixed: fixed.to_vec(),
                modified: modify,
                rows,
                zheld: (0..zfixed.len()).filter(|&i| zfixed[i]).collect(),
                turned: (0..n).filter(|&v| fixed[3 * v + 2]).collect(),
                held: (0..fixed.len()).filter(|&i| fixed[i]).collect(),
                released,
                kcol,
                knz,
                ycol,
                zcols,
                nr,
                d,
                eig,
            });
        }
        Some(negative)
    }

    /// The step for one right-hand side from the prepared factor.
    fn solve_prepared(&mut self, krel: &ChainTangent, r: &[f64], g: Option<&[f64]>, dq: &mut [f64], refine: bool) -> Option<usize> {
        let n = krel.n();
        let n3 = 3 * n;
        let mut y0 = self.column(n3);
        let mut rho = self.column(n3);
        let mut b0 = std::mem::take(&mut self.b0);
        let p = self.prepared.as_ref()?;
        let Prepared { fixed, rows, zheld, turned, held, released, kcol, knz, ycol, zcols, nr, d, eig, .. } = p;
        let (fixed, released, nr) = (fixed.as_slice(), *released, *nr);
        let size = nr + rows.len();
        let nc = rows.len();
        let factor = &self.factor;
        let g_at = |i: usize| g.map_or(0.0, |g| if fixed[i] { g[i] } else { 0.0 });
        let clear_fixed = |x: &mut [f64]| {
            for &i in zheld {
                x[i] = 0.0;
            }
        };
        let solve = |mut x: Vec<f64>| -> Vec<f64> {
            clear_fixed(&mut x);
            factor.solve_in_place(&mut x);
            x
        };
        // The rows' prescribed increments.
        let gr: Vec<f64> = rows.iter().map(|row| if row.base { g_at(3 * row.upto + row.comp) } else { 0.0 }).collect();

        // Right-hand side -(T^T r): rotations' residual as it is; a chord's,
        // the forces on every vertex past it; the base's, all of them.
        // (the last vertex's chord moves no vertex: its entries are zero)
        b0.resize(n3, 0.0);
        let mut suffix = [0.0f64; 2];
        for v in (0..n).rev() {
            b0[3 * v] = -r[3 * v + 2];
            b0[3 * v + 1] = -suffix[0];
            b0[3 * v + 2] = -suffix[1];
            suffix[0] += r[3 * v];
            suffix[1] += r[3 * v + 1];
        }
        let b_base = [-suffix[0], -suffix[1]];
        // The prescribed rotations move the right-hand side by -K_zF g_F.
        y0.copy_from_slice(&b0);
        for &v in turned {
            if g_at(3 * v + 2) != 0.0 {
                krel.add_theta_column(v, -g_at(3 * v + 2), &mut y0);
            }
        }
        let b_z = released.map_or(0.0, |z| y0[z]);
        clear_fixed(&mut y0);
        factor.solve_in_place(&mut y0);

        // The bordered system solved from y0 = K^-1 b, for the released
        // rotation's right-hand side `b_z`, the base's `bb` and the rows'
        // `gr`; the fixed chain dofs are zero in `dz`. Also returns how much
        // of y0 cancelled (max |y0| / max |dz|).
        let bordered = |y0: Vec<f64>, b_z: f64, bb: [f64; 2], gr: &[f64]| -> (Vec<f64>, Vec<f64>, f64) {
            let mut rhs = DVector::<f64>::zeros(size);
            rhs[0] = bb[0];
            rhs[1] = bb[1];
            if released.is_some() {
                rhs[2] = b_z - sparse_dot(kcol, knz, &y0);
            }
            for (c, dot) in row_dots(rows, n, &y0).into_iter().enumerate() {
                rhs[nr + c] = -gr[c] + dot;
            }
            let rs = DVector::from_fn(size, |i, _| d[i] * rhs[i]);
            let w = eig.eigenvectors.transpose() * rs;
            let w = DVector::from_fn(size, |i, _| w[i] / eig.eigenvalues[i]);
            let u = &eig.eigenvectors * w;
            let u: Vec<f64> = (0..size).map(|i| d[i] * u[i]).collect();
            // dz_N = y0 - Y dz_R + Z l; how much of y0 cancelled in it.
            let mut terms: Vec<(&[f64], f64)> = Vec::new();
            if let Some(y) = ycol {
                terms.push((y, -u[2]));
            }
            for (c, z) in zcols.iter().enumerate() {
                if let Some(z) = z {
                    terms.push((z, u[nr + c]));
                }
            }
            let mut dz = y0;
            let bigger = |m: f64, v: &f64| if v.abs() > m { v.abs() } else { m };
            // In blocks that stay in cache: the block's largest entry of y0,
            // every column's term (in the order of `terms`, as one pass per
            // column would add them), the block's largest entry of dz.
            let (mut y0_max, mut dz_max) = (0.0f64, 0.0f64);
            for start in (0..dz.len()).step_by(512) {
                let end = (start + 512).min(dz.len());
                let block = &mut dz[start..end];
                y0_max = block.iter().fold(y0_max, bigger);
                for &(col, coef) in &terms {
                    for (x, c) in block.iter_mut().zip(&col[start..end]) {
                        *x += c * coef;
                    }
                }
                dz_max = block.iter().fold(dz_max, bigger);
            }
            if let Some(z) = released {
                dz[z] = u[2];
                dz_max = dz_max.max(u[2].abs());
            }
            (dz, u, if y0_max == 0.0 { 0.0 } else { y0_max / dz_max.max(f64::MIN_POSITIVE) })
        };
        // Residual of the bordered system at (dz, u): the Schur complement
        // forms dz as a sum of large responses that nearly cancel on a long
        // soft curve (the free response y0 to the residual, less that to the
        // constraint forces), so when they do, one step of iterative
        // refinement follows: at 100,000 unit segments it takes the
        // linearised residual from 1e-11 to 1e-16. (It also corrects a
        // factor made at a nearby configuration toward this tangent.)
        let residual = |dz: &[f64], u: &[f64], b: &[f64], bb: [f64; 2], gr: &[f64], rho: &mut [f64]| -> ([f64; 2], Vec<f64>) {
            // rho = b - K dz + C^T l: the multipliers' forces on a chord are
            // those of the rows that cover it, summed from the last chord.
            krel.mul_vec(dz, rho);
            let mut order: Vec<usize> = (0..nc).collect();
            order.sort_by_key(|&c| std::cmp::Reverse(rows[c].upto.min(n)));
            let mut pending = order.into_iter().peekable();
            let mut force = [0.0f64; 2];
            for v in (0..n).rev() {
                while let Some(&c) = pending.peek() {
                    if rows[c].upto.min(n) <= v {
                        break;
                    }
                    force[rows[c].comp] += u[nr + c];
                    pending.next();
                }
                rho[3 * v] = b[3 * v] - rho[3 * v];
                rho[3 * v + 1] = b[3 * v + 1] - rho[3 * v + 1] + force[0];
                rho[3 * v + 2] = b[3 * v + 2] - rho[3 * v + 2] + force[1];
            }
            let mut rb = bb;
            let dots = row_dots(rows, n, dz);
            let mut rg = vec![0.0; nc];
            for (c, row) in rows.iter().enumerate() {
                let base = if row.base { u[row.comp] } else { 0.0 };
                if row.base {
                    rb[row.comp] += u[nr + c];
                }
                rg[c] = gr[c] - dots[c] - base;
            }
            (rb, rg)
        };
        let (mut dz, mut u, cancelled) = bordered(y0, b_z, b_base, &gr);
        for &v in turned {
            dz[3 * v] = g_at(3 * v + 2);
        }
        if refine || cancelled > 1e3 {
            let (rb, rg) = residual(&dz, &u, &b0, b_base, &gr, &mut rho);
            let rho_z = released.map_or(0.0, |z| rho[z]);
            let (cz, cu, _) = bordered(solve(rho), rho_z, rb, &rg);
            // (every dof but the held ones, the released rotation included)
            let kept: Vec<f64> = zheld.iter().map(|&i| dz[i]).collect();
            dz.iter_mut().zip(&cz).for_each(|(a, b)| *a += b);
            for (&i, &v) in zheld.iter().zip(&kept) {
                if Some(i) != released {
                    dz[i] = v;
                }
            }
            u.iter_mut().zip(&cu).for_each(|(a, b)| *a += b);
            rho = cz;
        }
        // Positions are the base plus the chords before them; prescribed
        // values exactly as given.
        let (mut x, mut y) = (u[0], u[1]);
        for (v, out) in dq.chunks_exact_mut(3).enumerate() {
            out.copy_from_slice(&[x, y, dz[3 * v]]);
            x += dz[3 * v + 1];
            y += dz[3 * v + 2];
        }
        for &i in held {
            dq[i] = g_at(i);
        }
        let finite = dq.iter().all(|v| v.is_finite());
        // The vectors go back for the next call.
        self.b0 = b0;
        self.pool.push(dz);
        self.pool.push(rho);
        finite.then_some(0)
    }
}

#[cfg(test)]
mod tests {
    use super::{Row, row_dots};

    /// The one-pass products against each row's sum written out, for row
    /// ends at every remainder modulo the four partial sums and past the end.
    #[test]
    fn row_dots_equal_the_sums_over_each_rows_chords() {
        let n = 23;
        let x: Vec<f64> = (0..3 * n).map(|i| ((i * 37 % 101) as f64 - 50.0) / 7.0).collect();
        let uptos = [0, 1, 2, 3, 4, 5, 9, 13, 22, 23, 40];
        let rows: Vec<Row> = uptos
            .iter()
            .rev()
            .enumerate()
            .map(|(k, &upto)| Row { comp: k % 2, upto, base: true })
            .collect();
        let dots = row_dots(&rows, n, &x);
        for (row, dot) in rows.iter().zip(dots) {
            let direct: f64 = row.chords(n).map(|i| x[i]).sum();
            assert!((dot - direct).abs() <= 1e-12 * (1.0 + direct.abs()), "upto {} comp {}: {dot} vs {direct}", row.upto, row.comp);
        }
    }
}
