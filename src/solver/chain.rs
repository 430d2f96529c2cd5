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
//! whose Schur complement `T` of `K_NN` has a row per constraint (at most
//! [`MAX_ROWS`], or [`MAX_LONG_ROWS`] beside a long free stretch). By
//! Haynsworth's inertia additivity the tangent on the free dofs has
//! `neg(K_NN) + neg(T) - |C|` negative eigenvalues, which tells a stable
//! equilibrium from a saddle as the plain factorisation does. A closed curve
//! adds the two closure rows `sum_e d_e = 0` and releases `theta_0`, which
//! also opens its cycle.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::blocks::{BlockTridiag, invert_pivot, put3, v3};

/// Constraint rows joined through the dense system at most where no stretch
/// of more than [`PlainLimits::run`] vertices is free; past this the caller
/// falls back to the plain elimination.
pub const MAX_ROWS: usize = 48;

/// Constraint rows joined through the dense system at most where some
/// stretch of more than [`PLAIN_RUN`] vertices is free, and the plain
/// elimination would not converge: each row costs a column solve per
/// factorisation, slow but sure. Measured: 30 pins in a 100,000-vertex
/// rod's first 1,000 vertices (62 rows), its end dragged: the plain
/// elimination did not converge in 585 iterations (4 minutes 48); the
/// chain solve took 2 iterations a step, 270-540 ms (100 pins in the first
/// 2,000, 202 rows: 2 iterations, 0.7-0.9 s a step). Memory bounds it: the
/// factor keeps a column of `3 n` entries per row, 2.4 MB per row at
/// 100,000 vertices (300 MB at this bound).
pub const MAX_LONG_ROWS: usize = 128;

/// Constraint rows past which the plain elimination is the cheaper solve
/// where it is accurate (see [`PLAIN_RUN`]): each row costs the chain solve
/// a column solved with every factorisation, and dot products with every
/// step. Not the default ([`PlainLimits::rows`] is [`MAX_ROWS`]): the plain
/// elimination lacks the chain solve's safeguards on indefinite tangents
/// (its inertia check, saddle splits, modified and shifted steps), and was
/// measured on drags only. Measured on rods of 10,000 and 100,000
/// vertices, clamped, with pins spread evenly and the end dragged (ms per
/// drag step, chain / plain): 6 pins (14 rows) 14-16 / 16-39 and 92-118 /
/// 117-157; 9 pins (20 rows) 16-20 / 15-22 and 130-190 / 140-166; 12 pins
/// (26 rows) 24-50 / 14-25 and 237-247 / 131-146; 15 pins (32 rows) 32-50
/// / 15-30 and 177-298 / 107-112. Every one 2 or 3 Newton iterations.
pub const PLAIN_ROWS: usize = 20;

/// Vertices without a prescribed position in a row, at most, for the plain
/// elimination to take a mask over from the chain solve: its factor in absolute
/// coordinates loses the accuracy Newton needs along long free stretches.
/// Measured with 12 pins in a rod's first 1,000 vertices and its end
/// dragged: a free tail of 9,000 vertices took 2 iterations as the chain
/// solve does, one of 29,000 2 or 3, and one of 99,000 did not converge
/// in 544 (the chain solve: 2).
pub const PLAIN_RUN: usize = 10_000;

/// When the plain elimination takes a mask from the chain solve: past
/// `rows` constraint rows (and never later than [`MAX_ROWS`]) where no
/// stretch of more than `run` vertices is free, and past [`MAX_LONG_ROWS`]
/// (whatever `rows` says) where one is. The default, `rows` at
/// [`MAX_ROWS`] and `run` at [`PLAIN_RUN`], leaves to it only what the
/// chain solve cannot take; [`PLAIN_ROWS`] rows would be faster on long
/// curves with many pins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlainLimits {
    pub rows: usize,
    pub run: usize,
}

impl Default for PlainLimits {
    fn default() -> Self {
        PlainLimits { rows: MAX_ROWS, run: PLAIN_RUN }
    }
}

/// The most vertices in a row without a prescribed position (x or y) in
/// the mask `fixed`, around the cycle of a closed curve.
fn longest_free_run(fixed: &[bool], closed: bool) -> usize {
    let n = fixed.len() / 3;
    let held = |v: usize| fixed[3 * v] || fixed[3 * v + 1];
    let Some(first) = (0..n).find(|&v| held(v)) else { return n };
    let (mut longest, mut run) = (if closed { 0 } else { first }, 0);
    for v in first + 1..n {
        if held(v) {
            longest = longest.max(run);
            run = 0;
        } else {
            run += 1;
        }
    }
    // the stretch after the last held vertex: to the end, or around to the first
    longest.max(if closed { run + first } else { run })
}

/// The tangent in chain coordinates. An element joining `a` and `b` reads
/// only `theta_a`, its chord `d_a` and `theta_b`, so the tangent is, per
/// vertex, a symmetric 3x3 block over `(theta_v, d_v)`, coupled to the next
/// vertex only through `theta_{v+1}`: a vector per vertex, not a block.
/// A closed curve's closing element couples `theta_0` with the last block.
#[derive(Clone, Debug)]
pub struct ChainTangent {
    /// `diag[v]`: the block of `(theta_v, d_v)` (symmetric: its upper
    /// triangle, a third less memory for every pass through the tangent).
    pub diag: Vec<Sym3>,
    /// `link[v]`: the coupling of `theta_{v+1}` with the block of `v`.
    pub link: Vec<Vector3<f64>>,
    /// The coupling of `theta_0` with the block of `n - 1` (closed curves).
    pub corner: Option<Vector3<f64>>,
}

impl ChainTangent {
    pub fn zeros(n: usize, closed: bool) -> Self {
        ChainTangent {
            diag: vec![Sym3::zeros(); n],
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
        for v in 0..self.n() {
            put3(y, v, self.row_times(v, x));
        }
    }

    /// The rows of vertex `v` of `K x`.
    #[inline(always)]
    pub fn row_times(&self, v: usize, x: &[f64]) -> Vector3<f64> {
        let n = self.n();
        let mut acc = self.diag[v].mul(&v3(x, v));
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
        acc
    }

    /// Largest absolute diagonal entry (NaN entries ignored).
    pub fn max_diag(&self) -> f64 {
        let bigger = |m: f64, v: f64| if v.abs() > m { v.abs() } else { m };
        let block_max = |m: f64, d: &Sym3| bigger(bigger(bigger(m, d[(0, 0)]), d[(1, 1)]), d[(2, 2)]);
        // Four running maxima, each block's three entries into its own: the
        // largest of a set does not depend on the order it is taken in, and
        // one chain of comparisons through 3 n entries took as long as a
        // tenth of the factorisation.
        let mut lanes = [0.0f64; 4];
        let mut blocks = self.diag.chunks_exact(4);
        for quad in &mut blocks {
            for (m, d) in lanes.iter_mut().zip(quad) {
                *m = block_max(*m, d);
            }
        }
        let m = blocks.remainder().iter().fold(lanes[0], block_max);
        lanes[1..].iter().fold(m, |m, &l| bigger(m, l))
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
        for (b, d) in k.diag.iter_mut().zip(&self.diag) {
            *b = d.full();
        }
        for (v, c) in self.link.iter().enumerate() {
            k.lower[v].set_row(0, &c.transpose());
        }
        if let (Some(kc), Some(c)) = (k.corner.as_mut(), &self.corner) {
            kc.set_column(0, c);
        }
        k
    }
}

/// `block += h[0..3][0..3]` (`h` symmetric).
#[inline]
pub(crate) fn add_core_blocks(block: &mut Sym3, h: &[[f64; 4]; 4]) {
    for i in 0..3 {
        for j in i..3 {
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
    /// Inverse pivot blocks `D_v^-1` (whole: an inverse from the Cholesky
    /// fallback of [`invert_pivot`] is symmetric only to round-off, and a
    /// reviewer's fuzzing showed its upper triangle alone changing results).
    pinv: Vec<Matrix3<f64>>,
    /// `l[v] = D_v^-1 c_v`, `c_v` the (masked) link of `theta_{v+1}`.
    l: Vec<Vector3<f64>>,
    /// Number of negative eigenvalues of the (masked) matrix.
    pub negative: usize,
    /// The negative pivots of a factor of the tangent itself (empty after a
    /// modified or shifted one): vertex, eigenvalue and unit eigenvector of each block's
    /// most negative eigenvalue. `L^-T e` placed at the vertex is a
    /// direction of curvature `lambda` of the matrix, and such directions
    /// from different pivots are conjugate.
    negative_pivots: Vec<(usize, f64, Vector3<f64>)>,
}

/// A symmetric 3x3 matrix as its upper triangle `[m00, m01, m02, m11, m12,
/// m22]`: a third less memory for the chain tangent's blocks, which the
/// assembly writes and every factorisation streams through. Indexing
/// `(i, j)` and `(j, i)` is the same entry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym3([f64; 6]);

impl Sym3 {
    pub fn zeros() -> Sym3 {
        Sym3([0.0; 6])
    }

    /// The upper triangle of `m` (symmetric, or taken as such).
    pub fn upper(m: &Matrix3<f64>) -> Sym3 {
        Sym3([m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]])
    }

    /// The full matrix.
    #[inline(always)]
    pub fn full(&self) -> Matrix3<f64> {
        let [a, b, c, e, f, i] = self.0;
        Matrix3::new(a, b, c, b, e, f, c, f, i)
    }

    /// `M z`, each entry summed in the order nalgebra's product of the full
    /// matrix sums it (column by column), so the same bits.
    #[inline(always)]
    pub fn mul(&self, z: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c, e, f, i] = self.0;
        Vector3::new(a * z.x + b * z.y + c * z.z, b * z.x + e * z.y + f * z.z, c * z.x + f * z.y + i * z.z)
    }

    #[inline(always)]
    fn slot(i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        [[0, 1, 2], [1, 3, 4], [2, 4, 5]][i][j]
    }
}

impl From<Matrix3<f64>> for Sym3 {
    fn from(m: Matrix3<f64>) -> Sym3 {
        Sym3::upper(&m)
    }
}

impl std::ops::Index<(usize, usize)> for Sym3 {
    type Output = f64;
    #[inline(always)]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.0[Sym3::slot(i, j)]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Sym3 {
    #[inline(always)]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.0[Sym3::slot(i, j)]
    }
}

/// Which matrix a factorisation is of: the tangent, the tangent with its
/// negative pivot eigenvalues replaced by their magnitude, or the tangent
/// shifted by `mu` times its diagonal's magnitude (a Levenberg-Marquardt
/// shift, scaled per dof as the chain's rotations and chords have different
/// units).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pivots {
    True,
    Modified,
    Shifted(f64),
}

impl ChainFactor {
    /// Factors `k` with the masked dofs' rows and columns replaced by those
    /// of `scale` times the identity (`scale` is also the scale of the
    /// pivots' singularity test). On a closed curve `fixed[0]` (`theta_0`)
    /// must be set, else [`ChainFactorError::Cycle`].
    pub fn factor_masked(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64) -> Result<(), ChainFactorError> {
        self.factor_with(k, fixed, scale, Pivots::True)
    }

    /// [`ChainFactor::factor_masked`] with negative pivot eigenvalues
    /// replaced by their magnitude (see [`invert_pivot`]): the factor of a
    /// positive definite matrix near the tangent, whose step is a descent
    /// direction; `negative` counts the negative pivot eigenvalues met.
    pub fn factor_masked_modified(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64) -> Result<(), ChainFactorError> {
        self.factor_with(k, fixed, scale, Pivots::Modified)
    }

    fn factor_with(&mut self, k: &ChainTangent, fixed: &[bool], scale: f64, pivots: Pivots) -> Result<(), ChainFactorError> {
        let n = k.n();
        if k.corner.is_some() && !fixed[0] {
            return Err(ChainFactorError::Cycle);
        }
        self.pinv.clear();
        self.l.clear();
        self.negative = 0;
        self.negative_pivots.clear();
        let mut schur = 0.0;
        for v in 0..n {
            let f = [fixed[3 * v], fixed[3 * v + 1], fixed[3 * v + 2]];
            let mut d = k.diag[v].full();
            if f != [false; 3] {
                for i in 0..3 {
                    for j in 0..3 {
                        if f[i] || f[j] {
                            d[(i, j)] = if i == j { scale } else { 0.0 };
                        }
                    }
                }
            }
            if let Pivots::Shifted(mu) = pivots {
                for i in (0..3).filter(|&i| !f[i]) {
                    d[(i, i)] += mu * k.diag[v][(i, i)].abs();
                }
            }
            d[(0, 0)] -= schur;
            let (pinv, neg, e) = invert_pivot(&d, scale, pivots == Pivots::Modified).ok_or(ChainFactorError::Singular { vertex: v })?;
            self.negative += neg;
            if let (Pivots::True, Some(e)) = (pivots, e) {
                self.negative_pivots.push((v, e.dot(&(d * e)), e));
            }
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

    /// `x = L^-T y` in place (the back substitution of a solve alone).
    fn back_substitute(&self, x: &mut [f64]) {
        for v in (0..self.pinv.len().saturating_sub(1)).rev() {
            let xi = v3(x, v) - self.l[v] * x[3 * (v + 1)];
            put3(x, v, xi);
        }
    }

    /// Solves `K x = b` in place for several right-hand sides at once.
    pub fn solve_many(&self, xs: &mut [&mut [f64]]) {
        // Four columns at a time side by side in the lanes of `f64x4`, the
        // same bits as one by one; the last one to three columns ride along
        // in the last group's pass (alone, one column is a chain of dependent
        // operations that costs nearly what a group of four does: measured at
        // 10,000 vertices, 4 columns 0.15 ms, 4 then 1 apart 0.27, 5 in one
        // pass 0.19).
        let count = xs.len();
        if count < 4 {
            return self.solve_each(xs);
        }
        let last = 4 * (count / 4 - 1);
        let (groups, tail) = xs.split_at_mut(last);
        for group in groups.chunks_exact_mut(4) {
            if let [a, b, c, d] = group {
                self.solve_four([a, b, c, d], &mut []);
            }
        }
        if let [a, b, c, d, rest @ ..] = tail {
            self.solve_four([a, b, c, d], rest);
        }
    }

    /// [`ChainFactor::solve_many`] of four columns in the lanes of `f64x4`,
    /// each lane the operations of [`ChainFactor::solve_each`] in its order,
    /// and of the columns `rest` as that does them, in the same pass.
    fn solve_four(&self, xs: [&mut &mut [f64]; 4], rest: &mut [&mut [f64]]) {
        use wide::f64x4;
        let n = self.pinv.len();
        // (the slices themselves in locals, their lengths checked once: the
        // loops then neither reload them nor check bounds entry by entry)
        let [a, b, c, d] = xs;
        let mut xs: [&mut [f64]; 4] = [&mut a[..3 * n], &mut b[..3 * n], &mut c[..3 * n], &mut d[..3 * n]];
        let gather = |xs: &[&mut [f64]; 4], i: usize| f64x4::from([xs[0][i], xs[1][i], xs[2][i], xs[3][i]]);
        let scatter = |xs: &mut [&mut [f64]; 4], i: usize, v: f64x4| {
            for (x, v) in xs.iter_mut().zip(v.to_array()) {
                x[i] = v;
            }
        };
        let mut prev = f64x4::ZERO;
        let mut prev_rest = vec![0.0; rest.len()];
        for v in 0..n {
            let (pinv, l) = (&self.pinv[v], self.l.get(v));
            let i = 3 * v;
            let zx = gather(&xs, i) - prev;
            let zy = gather(&xs, i + 1);
            let zz = gather(&xs, i + 2);
            if let Some(l) = l {
                prev = f64x4::splat(l.x) * zx + f64x4::splat(l.y) * zy + f64x4::splat(l.z) * zz;
            }
            let m = |r: usize, c: usize| f64x4::splat(pinv[(r, c)]);
            for r in 0..3 {
                scatter(&mut xs, i + r, m(r, 0) * zx + m(r, 1) * zy + m(r, 2) * zz);
            }
            for (x, p) in rest.iter_mut().zip(prev_rest.iter_mut()) {
                forward_one(x, v, pinv, l, p);
            }
        }
        for v in (0..n.saturating_sub(1)).rev() {
            let l = self.l[v];
            let i = 3 * v;
            let next = gather(&xs, i + 3);
            for k in 0..3 {
                let x = gather(&xs, i + k) - f64x4::splat(l[k]) * next;
                scatter(&mut xs, i + k, x);
            }
            for x in rest.iter_mut() {
                back_one(x, v, &l);
            }
        }
    }

    /// [`ChainFactor::solve_many`] column by column, interleaved.
    fn solve_each(&self, xs: &mut [&mut [f64]]) {
        let n = self.pinv.len();
        // Vertex by vertex, every column at once: each column's pass is one
        // chain of dependent operations, so interleaving them overlaps the
        // chains.
        // forward, L z = b, then y = D^-1 z
        let mut prev = vec![0.0; xs.len()];
        for v in 0..n {
            let (pinv, l) = (&self.pinv[v], self.l.get(v));
            for (x, p) in xs.iter_mut().zip(prev.iter_mut()) {
                forward_one(x, v, pinv, l, p);
            }
        }
        // back, x = L^-T y
        for v in (0..n.saturating_sub(1)).rev() {
            let l = self.l[v];
            for x in xs.iter_mut() {
                back_one(x, v, &l);
            }
        }
    }
}

/// One vertex of a column's forward pass: `z = b_v - prev`, where `prev`
/// carries the previous vertex's `l . z`, then `y_v = D_v^-1 z` (`prev`
/// updated for the next vertex unless `v` is the last).
#[inline(always)]
fn forward_one(x: &mut [f64], v: usize, pinv: &Matrix3<f64>, l: Option<&Vector3<f64>>, prev: &mut f64) {
    let mut z = v3(x, v);
    z.x -= *prev;
    if let Some(l) = l {
        *prev = l.dot(&z);
    }
    put3(x, v, pinv * z);
}

/// One vertex of a column's back substitution: `x_v -= l_v x_{v+1}` (the
/// next vertex's first entry).
#[inline(always)]
fn back_one(x: &mut [f64], v: usize, l: &Vector3<f64>) {
    let next = x[3 * (v + 1)];
    let xi = v3(x, v) - l * next;
    put3(x, v, xi);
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

/// Absolute increments `dq` from chain ones `dz`, the base moved by `base`:
/// rotations as they are, positions the base plus the chords before them.
/// Returns how many of the entries written are not finite.
#[inline]
fn chain_to_absolute(dz: &[f64], base: [f64; 2], dq: &mut [f64]) -> usize {
    let [mut x, mut y] = base;
    let mut non_finite = 0usize;
    for (v, out) in dq.chunks_exact_mut(3).enumerate() {
        let t = dz[3 * v];
        non_finite += usize::from(!x.is_finite()) + usize::from(!y.is_finite()) + usize::from(!t.is_finite());
        out.copy_from_slice(&[x, y, t]);
        x += dz[3 * v + 1];
        y += dz[3 * v + 2];
    }
    non_finite
}

/// A fresh column for a solve from `pool` (not cleared).
fn column(pool: &mut Vec<Vec<f64>>, n3: usize) -> Vec<f64> {
    let mut v = pool.pop().unwrap_or_default();
    v.resize(n3, 0.0);
    v
}

/// Working storage of the chain solve: the factor, what was prepared with
/// it for further right-hand sides, and vectors reused from call to call
/// (each overwritten whole, so never cleared).
#[derive(Clone, Debug, Default)]
pub struct ChainSolve {
    /// The masks left to the plain elimination (see
    /// [`ChainSolve::set_plain_limits`]).
    plain: PlainLimits,
    factor: ChainFactor,
    /// What the latest mask asks of the solve, kept while the mask stays.
    layout: Option<Layout>,
    prepared: Option<Prepared>,
    b0: Vec<f64>,
    pool: Vec<Vec<f64>>,
}

/// Everything of a mask that does not depend on the tangent: the constraint
/// rows and which chain dofs are held. A drag keeps its mask from step to
/// step, so this is built once for all of them, not with every
/// factorisation (its lists are passes over every dof).
#[derive(Clone, Debug)]
struct Layout {
    /// The mask (absolute dofs) and the curve's closure it is of.
    fixed: Vec<bool>,
    closed: bool,
    rows: Vec<Row>,
    /// The chain dofs the factor holds (see [`chain_mask`]), as a mask and
    /// as a list.
    zfixed: Vec<bool>,
    zheld: Vec<usize>,
    /// The vertices whose rotation is prescribed, in order.
    turned: Vec<usize>,
    /// The prescribed dofs (of `fixed`), in order.
    held: Vec<usize>,
    released: Option<usize>,
}

impl Layout {
    /// The layout of `fixed` on a curve of `n = fixed.len() / 3` vertices;
    /// `None` where `plain` leaves it to the plain elimination (see
    /// [`PlainLimits`]).
    fn new(fixed: &[bool], closed: bool, plain: PlainLimits) -> Option<Layout> {
        let n = fixed.len() / 3;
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
        // (the free stretches matter only past the short curves' bound, which
        // is below the long ones')
        if rows.len() > plain.rows.min(MAX_ROWS) && (rows.len() > MAX_LONG_ROWS || longest_free_run(fixed, closed) <= plain.run) {
            return None;
        }
        let (zfixed, released) = chain_mask(fixed, closed);
        Some(Layout {
            fixed: fixed.to_vec(),
            closed,
            rows,
            zheld: (0..zfixed.len()).filter(|&i| zfixed[i]).collect(),
            zfixed,
            turned: (0..n).filter(|&v| fixed[3 * v + 2]).collect(),
            held: (0..fixed.len()).filter(|&i| fixed[i]).collect(),
            released,
        })
    }
}

/// A step's right-hand side in chain coordinates: `b0` (`-(T^T r)`), `y0`
/// the same moved by the prescribed rotations with the held dofs zeroed
/// (to be solved), the released rotation's entry of it before that and the
/// base's.
struct RightHandSide {
    b0: Vec<f64>,
    y0: Vec<f64>,
    b_z: f64,
    b_base: [f64; 2],
}

/// Everything of one factorisation that does not depend on the right-hand
/// side: the responses `Y = K^-1 K_NR` and `Z = K^-1 C_N^T` to the rows of
/// the [`Layout`] it was made with (the solve's current one), and the dense
/// system `T` (scaled, as its eigen-decomposition).
#[derive(Clone, Debug)]
struct Prepared {
    /// Whether its factor is of another matrix than the tangent (modified
    /// or shifted, see [`Pivots`]).
    modified: bool,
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
        // The right-hand side is solved with the factor's columns, in the
        // same pass (one column alone is a chain of dependent operations:
        // solved apart it costs nearly what two together do).
        self.set_layout(fixed, krel.corner.is_some())?;
        let mut rhs = self.right_hand_side(krel, r, g);
        let negative = self.prepare_with(krel, fixed, Pivots::True, Some(&mut rhs.y0))?;
        if negative > 0 {
            self.pool.push(rhs.y0);
            self.b0 = rhs.b0;
            return Some(negative);
        }
        self.solve_prepared_from(krel, rhs, g, dq, false)
    }

    /// A modified Newton step for an indefinite tangent: [`ChainSolve::step`]
    /// with `K_NN`'s negative pivot eigenvalues replaced by their magnitude,
    /// a descent direction for the constrained problem; `false` (nothing
    /// written) when the modified system is not positive definite on the
    /// constraints either (the released rotation's part) or the solve does
    /// not apply.
    pub fn step_modified(&mut self, krel: &ChainTangent, r: &[f64], fixed: &[bool], dq: &mut [f64]) -> bool {
        if self.prepare(krel, fixed, Pivots::Modified) != Some(0) {
            return false;
        }
        // no refinement: it would pull the step back toward the true tangent's
        self.solve_prepared(krel, r, None, dq, false) == Some(0)
    }

    /// A Levenberg-Marquardt step for an indefinite tangent:
    /// [`ChainSolve::step`] with `K + mu |diag K|` (the released rotation's
    /// stiffness shifted alike); `false` (nothing written) unless that is
    /// positive definite on the constraints and the solve applies. Where the
    /// modified step fails: that one raises near-zero negative pivots to a
    /// floor, whose huge compliance can make the constraints' dense system
    /// singular. Its refinement, when the responses cancel, is against the
    /// tangent itself (measured: against the shifted matrix, the
    /// 6,000-vertex open scene took 2,122 iterations instead of 984), so the
    /// step is a descent direction only before it; the caller checks.
    pub fn step_shifted(&mut self, krel: &ChainTangent, r: &[f64], fixed: &[bool], mu: f64, dq: &mut [f64]) -> bool {
        if self.prepare(krel, fixed, Pivots::Shifted(mu)) != Some(0) {
            return false;
        }
        self.solve_prepared(krel, r, None, dq, false) == Some(0)
    }

    /// [`ChainSolve::step`] with the factor of the latest one that found the
    /// tangent positive definite, if it was for the same `fixed` mask:
    /// `None` if there is none. A step from a factor made at a nearby
    /// configuration (a predictor from the previous equilibrium, say); with
    /// `refine`, one step of iterative refinement against `krel` (which
    /// the factor is not of) follows whatever the cancellation.
    pub fn step_again(&mut self, krel: &ChainTangent, r: &[f64], g: Option<&[f64]>, fixed: &[bool], dq: &mut [f64], refine: bool) -> Option<usize> {
        let same_mask = self.layout.as_ref().is_some_and(|l| l.fixed == fixed);
        if !same_mask || !self.prepared.as_ref().is_some_and(|p| !p.modified) {
            return None;
        }
        self.solve_prepared(krel, r, g, dq, refine)
    }

    /// Forgets the prepared factor (its tangent is no longer near).
    pub fn forget(&mut self) {
        self.prepared = None;
    }

    /// Sets which masks are left to the plain elimination; where that
    /// changes, the layout and the prepared factor (made under the old
    /// limits) are dropped, so that no step reuses them.
    pub fn set_plain_limits(&mut self, plain: PlainLimits) {
        if self.plain != plain {
            self.plain = plain;
            self.layout = None;
            self.forget();
        }
    }

    /// A direction of negative curvature of the tangent `krel` on the
    /// constraints of the latest [`ChainSolve::step`], in absolute
    /// coordinates: zero on every prescribed dof (positions to round-off:
    /// they are the sums of the chords before them), a combination of the
    /// factor's negative pivot directions `w_i = L^-T e_i` whose constraint
    /// rows cancel. Those directions are conjugate (`w_i . K w_j = 0`), so
    /// any combination of them has curvature `sum a_i^2 lambda_i < 0`, and
    /// one more of them than there are rows always has a combination the
    /// rows do not see. It leaves a saddle where the plain elimination's
    /// direction cannot be trusted (on a long curve, its round-off makes up
    /// negative pivots by the hundred). `None` unless the latest step's
    /// factor is of `krel` itself and has enough negative pivots, or if
    /// round-off spoilt the curvature.
    pub fn negative_direction(&self, krel: &ChainTangent) -> Option<Vec<f64>> {
        let layout = self.layout.as_ref()?;
        let n = krel.n();
        // (a modified or shifted factor records no negative pivots; one that
        // failed part-way is short)
        if self.factor.pinv.len() != n {
            return None;
        }
        let rows: Vec<Row> = layout.rows.iter().copied().filter(|r| r.upto.min(n) > 0).collect();
        let mut pivots = self.factor.negative_pivots.clone();
        pivots.sort_by(|a, b| a.1.total_cmp(&b.1));
        if pivots.len() <= rows.len() {
            return None;
        }
        // The most negative pivots' directions, each scaled to a largest
        // entry of one, and what the rows make of them.
        let ws: Vec<Vec<f64>> = pivots[..rows.len() + 1]
            .iter()
            .map(|&(v, _, e)| {
                let mut w = vec![0.0; 3 * n];
                put3(&mut w, v, e);
                self.factor.back_substitute(&mut w);
                for &i in &layout.zheld {
                    w[i] = 0.0;
                }
                let top = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                w.iter_mut().for_each(|x| *x /= top);
                w
            })
            .collect();
        if ws.iter().flatten().any(|x| !x.is_finite()) {
            return None;
        }
        let m = ws.len();
        let seen: Vec<Vec<f64>> = ws.iter().map(|w| row_dots(&rows, n, w)).collect();
        // The combination the rows do not see: the null vector of the
        // rows' m x (m - 1) products, as the eigenvector of the smallest
        // eigenvalue of their Gram matrix.
        let gram = DMatrix::from_fn(m, m, |i, j| seen[i].iter().zip(&seen[j]).map(|(a, b)| a * b).sum::<f64>());
        let eig = gram.symmetric_eigen();
        let k = (0..m).min_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]))?;
        let a = eig.eigenvectors.column(k);
        let mut dz = vec![0.0; 3 * n];
        for (w, &ai) in ws.iter().zip(a.iter()) {
            dz.iter_mut().zip(w).for_each(|(d, x)| *d += ai * x);
        }
        let mut kdz = vec![0.0; 3 * n];
        krel.mul_vec(&dz, &mut kdz);
        let curvature: f64 = dz.iter().zip(&kdz).map(|(a, b)| a * b).sum();
        if !(curvature < 0.0) {
            return None;
        }
        // (the base does not move)
        let mut d = vec![0.0; 3 * n];
        (chain_to_absolute(&dz, [0.0, 0.0], &mut d) == 0).then_some(d)
    }

    /// Factors `K_NN` for the mask `fixed` and prepares the dense system;
    /// returns the inertia of the tangent on the free dofs (a prepared factor
    /// is kept only when it is zero).
    fn prepare(&mut self, krel: &ChainTangent, fixed: &[bool], pivots: Pivots) -> Option<usize> {
        self.prepare_with(krel, fixed, pivots, None)
    }

    /// Makes the layout that of the mask `fixed` (kept while the mask and
    /// the limits stay: [`ChainSolve::set_plain_limits`] drops it); `None`
    /// where [`Layout::new`] leaves the mask to the plain elimination.
    fn set_layout(&mut self, fixed: &[bool], closed: bool) -> Option<()> {
        if !self.layout.as_ref().is_some_and(|l| l.closed == closed && l.fixed == fixed) {
            self.layout = None;
            self.layout = Some(Layout::new(fixed, closed, self.plain)?);
        }
        Some(())
    }

    /// [`ChainSolve::prepare`], solving `extra` (in place) with the factor
    /// too, in the pass that solves for its columns.
    fn prepare_with(&mut self, krel: &ChainTangent, fixed: &[bool], pivots: Pivots, extra: Option<&mut Vec<f64>>) -> Option<usize> {
        let n = krel.n();
        let closed = krel.corner.is_some();
        let n3 = 3 * n;
        if let Some(old) = self.prepared.take() {
            self.pool.extend(old.ycol);
            self.pool.extend(old.zcols.into_iter().flatten());
        }
        self.set_layout(fixed, closed)?;
        let layout = self.layout.as_ref().expect("a layout for the mask");
        let (rows, zfixed, released) = (&layout.rows, &layout.zfixed, layout.released);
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
        let knz: Vec<usize> = (0..kcol.len()).filter(|&i| kcol[i] != 0.0).collect();

        // Factor K_NN.
        let scale = krel.max_diag().max(f64::MIN_POSITIVE);
        self.factor.factor_with(krel, zfixed, scale, pivots).ok()?;
        if let (Pivots::Shifted(mu), Some(_)) = (pivots, released) {
            k_released += mu * k_released.abs();
        }
        // One multi-column solve: Y = K^-1 K_NR and Z = K^-1 C_N^T (a row's
        // C_N: ones on its chords' component).
        let mut cols: Vec<Vec<f64>> = Vec::new();
        if released.is_some() {
            let mut y = column(&mut self.pool, n3);
            y.copy_from_slice(&kcol);
            cols.push(y);
        }
        let zrows: Vec<usize> = (0..rows.len()).filter(|&c| rows[c].upto > 0).collect();
        for &c in &zrows {
            let (comp, upto) = (rows[c].comp, rows[c].upto.min(n));
            let mut col = self.pool.pop().unwrap_or_default();
            col.clear();
            col.resize(n3, 0.0);
            for i in (1 + comp..3 * upto).step_by(3) {
                if !zfixed[i] {
                    col[i] = 1.0;
                }
            }
            cols.push(col);
        }
        {
            let mut views: Vec<&mut [f64]> = cols.iter_mut().map(|c| c.as_mut_slice()).collect();
            views.extend(extra.map(|x| x.as_mut_slice()));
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
        let neg_k = if pivots == Pivots::Modified { 0 } else { self.factor.negative };
        let negative = (neg_k + neg_t).checked_sub(nc)?;
        if negative == 0 {
            self.prepared = Some(Prepared {
                modified: pivots != Pivots::True,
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
        self.layout.as_ref()?;
        let mut rhs = self.right_hand_side(krel, r, g);
        self.factor.solve_in_place(&mut rhs.y0);
        self.solve_prepared_from(krel, rhs, g, dq, refine)
    }

    /// The right-hand side of the step for the residual `r` and the
    /// prescribed increments `g` in the current layout, unsolved.
    fn right_hand_side(&mut self, krel: &ChainTangent, r: &[f64], g: Option<&[f64]>) -> RightHandSide {
        let n = krel.n();
        let n3 = 3 * n;
        let mut y0 = column(&mut self.pool, n3);
        let mut b0 = std::mem::take(&mut self.b0);
        let layout = self.layout.as_ref().expect("a layout for the mask");
        let Layout { fixed, zheld, turned, released, .. } = layout;
        let g_at = |i: usize| g.map_or(0.0, |g| if fixed[i] { g[i] } else { 0.0 });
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
        for &i in zheld {
            y0[i] = 0.0;
        }
        RightHandSide { b0, y0, b_z, b_base }
    }

    /// The step from the right-hand side `rhs` whose `y0` the prepared
    /// factor has solved.
    fn solve_prepared_from(&mut self, krel: &ChainTangent, rhs: RightHandSide, g: Option<&[f64]>, dq: &mut [f64], refine: bool) -> Option<usize> {
        let n = krel.n();
        let n3 = 3 * n;
        let RightHandSide { b0, y0, b_z, b_base } = rhs;
        let mut rho = column(&mut self.pool, n3);
        let (p, layout) = (self.prepared.as_ref()?, self.layout.as_ref()?);
        let Layout { fixed, rows, zheld, turned, held, released, .. } = layout;
        let Prepared { kcol, knz, ycol, zcols, nr, d, eig, .. } = p;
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

        // The bordered system solved from y0 = K^-1 b, for the released
        // rotation's right-hand side `b_z`, the base's `bb` and the rows'
        // `gr`; the fixed chain dofs are zero in `dz`. Also returns how much
        // of y0 cancelled (max |y0| / max |dz|).
        let bordered = |y0: Vec<f64>, b_z: f64, bb: [f64; 2], gr: &[f64], mut into: Option<&mut [f64]>| -> (Vec<f64>, Vec<f64>, f64) {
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
            // column would add them), the block's largest entry of dz, and
            // dz added `into` a sum if asked (a refinement's correction).
            let (mut y0_max, mut dz_max) = (0.0f64, 0.0f64);
            let into_released = released.zip(into.as_deref()).map(|(z, sum)| sum[z]);
            for start in (0..dz.len()).step_by(512) {
                let end = (start + 512).min(dz.len());
                let block = &mut dz[start..end];
                y0_max = block.iter().fold(y0_max, bigger);
                // (four columns in one pass where there are: one load and
                // store of dz for four terms, each added in its order)
                let mut groups = terms.chunks_exact(4);
                for group in &mut groups {
                    let [(c0, k0), (c1, k1), (c2, k2), (c3, k3)] = [group[0], group[1], group[2], group[3]];
                    let (c0, c1, c2, c3) = (&c0[start..end], &c1[start..end], &c2[start..end], &c3[start..end]);
                    for ((((x, a), b), c), d) in block.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                        *x = (((*x + a * k0) + b * k1) + c * k2) + d * k3;
                    }
                }
                for &(col, coef) in groups.remainder() {
                    for (x, c) in block.iter_mut().zip(&col[start..end]) {
                        *x += c * coef;
                    }
                }
                dz_max = block.iter().fold(dz_max, bigger);
                if let Some(sum) = into.as_deref_mut() {
                    sum[start..end].iter_mut().zip(block.iter()).for_each(|(a, b)| *a += b);
                }
            }
            if let Some(z) = released {
                dz[z] = u[2];
                dz_max = dz_max.max(u[2].abs());
                if let (Some(sum), Some(before)) = (into, into_released) {
                    sum[z] = before + u[2];
                }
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
            // those of the rows that cover it, summed from the last chord
            // (K dz taken vertex by vertex in the same pass).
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
                let kdz = krel.row_times(v, dz);
                rho[3 * v] = b[3 * v] - kdz.x;
                rho[3 * v + 1] = b[3 * v + 1] - kdz.y + force[0];
                rho[3 * v + 2] = b[3 * v + 2] - kdz.z + force[1];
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
        let (mut dz, mut u, cancelled) = bordered(y0, b_z, b_base, &gr, None);
        for &v in turned {
            dz[3 * v] = g_at(3 * v + 2);
        }
        if refine || cancelled > 1e3 {
            let (rb, rg) = residual(&dz, &u, &b0, b_base, &gr, &mut rho);
            let rho_z = released.map_or(0.0, |z| rho[z]);
            // (every dof but the held ones, the released rotation included)
            let kept: Vec<f64> = zheld.iter().map(|&i| dz[i]).collect();
            let (cz, cu, _) = bordered(solve(rho), rho_z, rb, &rg, Some(&mut dz));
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
        // (counting the non-finite entries written, and those the
        // prescribed values replace)
        let mut non_finite = chain_to_absolute(&dz, [u[0], u[1]], dq);
        for &i in held {
            let g = g_at(i);
            non_finite = non_finite - usize::from(!dq[i].is_finite()) + usize::from(!g.is_finite());
            dq[i] = g;
        }
        let finite = non_finite == 0;
        // The vectors go back for the next call.
        self.b0 = b0;
        self.pool.push(dz);
        self.pool.push(rho);
        finite.then_some(0)
    }
}

#[cfg(test)]
mod tests {
    use super::{ChainSolve, ChainTangent, Layout, MAX_LONG_ROWS, MAX_ROWS, PLAIN_ROWS, PLAIN_RUN, PlainLimits, Row, Sym3, longest_free_run, row_dots};

    /// A mask holding `x` (and `y` if `both`) of the vertices `held`.
    fn mask(n: usize, held: &[usize], both: bool) -> Vec<bool> {
        let mut fixed = vec![false; 3 * n];
        for &v in held {
            fixed[3 * v] = true;
            fixed[3 * v + 1] = both;
        }
        fixed
    }

    /// Free stretches, counted by hand: a held x or y holds its vertex.
    #[test]
    fn the_longest_free_run_counts_the_vertices_between_held_ones() {
        assert_eq!(longest_free_run(&mask(10, &[], true), false), 10);
        assert_eq!(longest_free_run(&mask(10, &[0], true), false), 9);
        assert_eq!(longest_free_run(&mask(10, &[3, 5], false), false), 4);
        assert_eq!(longest_free_run(&mask(10, &[3, 5], true), true), 7);
        assert_eq!(longest_free_run(&mask(10, &[4, 9], true), false), 4);
        assert_eq!(longest_free_run(&mask(10, &[4, 9], true), true), 4);
        assert_eq!(longest_free_run(&mask(10, &[0, 3], true), true), 6);
        assert_eq!(longest_free_run(&mask(10, &[0], true), true), 9);
        let mut only_y = mask(10, &[], false);
        only_y[3 * 6 + 1] = true;
        assert_eq!(longest_free_run(&only_y, false), 6);
        assert_eq!(longest_free_run(&only_y, true), 9);
    }

    /// Past `plain.rows` (and [`MAX_ROWS`]) constraint rows a mask goes to
    /// the plain elimination, unless some free stretch is longer than
    /// `plain.run`; then past [`MAX_LONG_ROWS`] only. By default only what
    /// the chain solve cannot take.
    #[test]
    fn many_rows_go_to_the_plain_elimination_unless_a_long_stretch_is_free() {
        // a clamp at 0 and `k` pins (x and y) spread over the first `span` vertices
        let pinned = |n: usize, k: usize, span: usize| mask(n, &(0..=k).map(|j| j * span / (k + 1)).collect::<Vec<_>>(), true);
        let rows = |k: usize| 2 * (k + 1);
        let def = PlainLimits::default();
        let rows_up_to = |rows: usize| PlainLimits { rows, ..def };
        let fast = rows_up_to(PLAIN_ROWS);
        let few = (PLAIN_ROWS / 2) - 1;
        assert!(rows(few) <= PLAIN_ROWS && rows(12) > PLAIN_ROWS);
        assert!(Layout::new(&pinned(1000, few, 999), false, fast).is_some());
        assert!(Layout::new(&pinned(1000, 12, 999), false, fast).is_none());
        assert!(Layout::new(&pinned(1000, 12, 999), true, fast).is_none());
        assert!(Layout::new(&pinned(1000, 12, 999), false, def).is_some());
        let long = PLAIN_RUN + 1100;
        assert!(Layout::new(&pinned(long, 12, 1000), false, fast).is_some());
        assert!(Layout::new(&pinned(long, 12, long - 1), false, fast).is_none());
        // a free stretch of exactly `run` vertices is short; one more is long
        let tail = pinned(1000, 12, 120);
        let run = longest_free_run(&tail, false);
        assert!(Layout::new(&tail, false, PlainLimits { rows: PLAIN_ROWS, run }).is_none());
        assert!(Layout::new(&tail, false, PlainLimits { rows: PLAIN_ROWS, run: run - 1 }).is_some());
        // past MAX_ROWS: the plain elimination where every stretch is short
        // (whatever `rows` asks), the chain solve up to MAX_LONG_ROWS where
        // one is long
        let past = MAX_ROWS / 2;
        assert!(rows(past) > MAX_ROWS);
        assert!(Layout::new(&pinned(long, past, long - 1), false, rows_up_to(usize::MAX)).is_none());
        assert!(Layout::new(&pinned(long, past, 1000), false, def).is_some());
        assert!(Layout::new(&pinned(long, past, 1000), false, rows_up_to(0)).is_some());
        let too_many = MAX_LONG_ROWS / 2;
        assert!(rows(too_many) > MAX_LONG_ROWS);
        assert!(Layout::new(&pinned(long, too_many, 1000), false, def).is_none());
    }

    /// A step solves its right-hand side in the pass that solves the
    /// factor's columns; the same right-hand side solved alone from the
    /// same factor (as [`ChainSolve::step_again`] does) gives the same
    /// bits. On open and closed curves, with a rotation held or released,
    /// prescribed increments on positions and a rotation, and more rows
    /// than columns of one pass would hold alike.
    #[test]
    fn a_right_hand_side_solved_with_the_columns_gives_the_bits_it_gives_alone() {
        for (closed, hold_rotation, pins) in [(false, true, 1), (false, false, 3), (true, false, 2), (true, true, 6)] {
            let n = 40;
            let krel = bent_tangent(n, closed);
            let mut fixed = vec![false; 3 * n];
            fixed[0] = true;
            fixed[1] = true;
            fixed[2] = hold_rotation;
            for k in 1..=pins {
                let v = k * (n - 1) / pins;
                fixed[3 * v] = true;
                fixed[3 * v + 1] = true;
            }
            fixed[3 * (n / 2) + 2] = true;
            let r: Vec<f64> = (0..3 * n).map(|i| if fixed[i] { 0.0 } else { 1e-3 * ((i * 31 % 17) as f64 - 8.0) }).collect();
            let g: Vec<f64> = (0..3 * n).map(|i| if fixed[i] { 1e-2 * ((i % 5) as f64 - 2.0) } else { 0.0 }).collect();
            let mut chain = ChainSolve::default();
            let (mut with, mut alone) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
            assert_eq!(chain.step(&krel, &r, Some(&g), &fixed, &mut with), Some(0), "closed {closed}, pins {pins}");
            assert_eq!(chain.step_again(&krel, &r, Some(&g), &fixed, &mut alone, false), Some(0));
            assert!(with.iter().any(|&x| x != 0.0));
            for i in 0..3 * n {
                assert_eq!(with[i].to_bits(), alone[i].to_bits(), "closed {closed}, pins {pins}: dof {i}");
            }
        }
    }

    /// The chain tangent of a curve of `n` vertices (a ring of radius 6, or
    /// a zigzag line of unit steps) at a state perturbed from rest.
    fn bent_tangent(n: usize, closed: bool) -> ChainTangent {
        use crate::model::{Curve, Material, ModelKind, Point};
        let pts = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                if closed { Point::new(6.0 * a.cos(), 6.0 * a.sin()) } else { Point::new(i as f64, 0.1 * (i % 3) as f64) }
            })
            .collect();
        let curve = Curve::new(pts, closed).unwrap();
        let mut solver = crate::solver::Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        let mut q = crate::model::State::rest(&curve).as_slice().to_vec();
        for (i, v) in q.iter_mut().enumerate() {
            *v += 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
        }
        solver.chain_tangent(&q)
    }

    /// Columns solved together (four at a time side by side, the rest
    /// interleaved) give the bits each gives solved alone, also with zeros
    /// of either sign and entries of very different sizes.
    #[test]
    fn columns_solved_together_give_the_bits_they_give_alone() {
        for closed in [false, true] {
            let n = 37;
            let krel = bent_tangent(n, closed);
            let mut held = vec![false; 3 * n];
            held[..3].fill(true);
            let (fixed, _) = super::chain_mask(&held, closed);
            let mut factor = super::ChainFactor::default();
            factor.factor_masked(&krel, &fixed, krel.max_diag()).unwrap();
            let column = |c: usize| -> Vec<f64> {
                (0..3 * n)
                    .map(|i| match (i * 7 + c * 13) % 11 {
                        0 => 0.0,
                        1 => -0.0,
                        k => (k as f64 - 5.0) * 10f64.powi(((i + c) % 9) as i32 - 4),
                    })
                    .collect()
            };
            for count in 1..=9 {
                let mut cols: Vec<Vec<f64>> = (0..count).map(column).collect();
                {
                    let mut views: Vec<&mut [f64]> = cols.iter_mut().map(|c| c.as_mut_slice()).collect();
                    factor.solve_many(&mut views);
                }
                for (c, got) in cols.iter().enumerate() {
                    let mut alone = column(c);
                    factor.solve_in_place(&mut alone);
                    assert!(alone.iter().any(|x| x.abs() > 1e-3));
                    for i in 0..3 * n {
                        assert_eq!(got[i].to_bits(), alone[i].to_bits(), "closed {closed}, {count} columns: column {c}, dof {i}");
                    }
                }
            }
        }
    }

    /// A symmetric block's entries: `(i, j)` and `(j, i)` are one entry, a
    /// write shows in both, and the full matrix round-trips.
    #[test]
    fn symmetric_blocks_index_one_entry_both_ways() {
        let mut b = Sym3::zeros();
        let mut value = 1.0;
        for i in 0..3 {
            for j in i..3 {
                b[(i, j)] = value;
                value += 1.0;
            }
        }
        let m = b.full();
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(b[(i, j)], b[(j, i)]);
                assert_eq!(m[(i, j)], b[(i, j)]);
            }
        }
        assert_eq!(m, m.transpose());
        assert_eq!(Sym3::upper(&m), b);
        // six distinct entries: every slot written once
        let mut seen: Vec<f64> = (0..3).flat_map(|i| (i..3).map(move |j| (i, j))).map(|(i, j)| b[(i, j)]).collect();
        seen.dedup();
        assert_eq!(seen, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    /// The product with a symmetric matrix's upper triangle against
    /// nalgebra's product with the full matrix, bit for bit, on random
    /// entries of mixed magnitudes and signs, zeros of both signs included.
    #[test]
    fn symmetric_products_match_the_full_ones_bit_for_bit() {
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            match s % 11 {
                0 => 0.0,
                1 => -0.0,
                _ => x * 10f64.powi((s % 9) as i32 - 4),
            }
        };
        for _ in 0..20000 {
            let u: [f64; 6] = std::array::from_fn(|_| next());
            let m = nalgebra::Matrix3::new(u[0], u[1], u[2], u[1], u[3], u[4], u[2], u[4], u[5]);
            let z = nalgebra::Vector3::new(next(), next(), next());
            let (full, sym) = (m * z, Sym3::upper(&m).mul(&z));
            for k in 0..3 {
                assert_eq!(full[k].to_bits(), sym[k].to_bits(), "{m} times {z}");
            }
        }
    }

    /// The four-lane largest diagonal entry against one pass over every
    /// entry, on every length up to 11 (each remainder of the lanes), with
    /// NaN, infinite and negative entries placed on each lane in turn.
    #[test]
    fn max_diag_is_the_largest_finite_or_infinite_magnitude_on_the_diagonal() {
        let specials = [f64::NAN, -7.5, f64::INFINITY, -0.0, 1e300];
        for n in 1..12 {
            for (k, &special) in specials.iter().enumerate() {
                for at in 0..3 * n {
                    let mut t = ChainTangent::zeros(n, false);
                    for (v, d) in t.diag.iter_mut().enumerate() {
                        for j in 0..3 {
                            d[(j, j)] = ((v * 3 + j) * 37 % 11) as f64 - 5.0 + k as f64 * 0.25;
                        }
                    }
                    t.diag[at / 3][(at % 3, at % 3)] = special;
                    let direct = t.diag.iter().flat_map(|d| [d[(0, 0)], d[(1, 1)], d[(2, 2)]]).filter(|v| !v.is_nan()).fold(0.0, |m: f64, v| m.max(v.abs()));
                    assert_eq!(t.max_diag().to_bits(), direct.to_bits(), "n {n}, {special} at {at}");
                }
            }
        }
    }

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
