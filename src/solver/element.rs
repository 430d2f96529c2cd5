//! One co-rotational beam element described by natural deformation modes
//! (Zayer, "A nonlinear static approach for curve editing", sections 3.1-3.4).
//!
//! The element joins vertices 1 and 2, with unknowns
//! `q = (x1, y1, theta1, x2, y2, theta2)`. In the frame that rotates with its
//! chord, its three natural modes are
//!
//! ```text
//! r1 = l - l0              extension (l the current chord length)
//! r2 = tb2 - tb1           symmetric bending
//! r3 = tb1 + tb2           anti-symmetric bending
//! tbk = wrap(theta_k - alpha),  alpha = phi - phi0
//! ```
//!
//! where `phi` is the chord's angle and `phi0` its rest angle (`alpha`, the
//! chord's turn, is taken in `[-pi, pi]`: the wrap makes any multiple of
//! `2 pi` the same). The relative
//! rotations `tbk` are wrapped to `(-pi, pi]` so that a vertex rotation past
//! `2 pi` (loops) never shows up as strain. The strain energy is
//!
//! ```text
//! U = 1/2 EA/l0 e^2 + 1/2 EI/l0 r2^2 + 1/2 3EI/((1+Psi) l0) r3^2
//! e = r1 + l0 (r2^2/24 + r3^2/40)      (nonlinear model, eq. 16)
//! e = r1                               (co-rotational model)
//! ```
//!
//! Its Hessian in the modes contains `N l0 (1/12, 1/20) = 2 N l0 (1/24, 1/40)`,
//! the paper's nonlinearity correction (eq. 16), and for `Psi = 0` the end
//! moments are the textbook `EI/l0 (4 tb1 + 2 tb2)` and `EI/l0 (2 tb1 + 4 tb2)`.
//! Internal forces are the gradient of `U` and the tangent its Hessian, exact
//! and symmetric by construction.
//!
//! The linear model uses the same stiffness on the modes linearised about the
//! rest shape (the paper's eq. 2 rotated into the rest chord's frame).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

use nalgebra::{SMatrix, SVector, Vector2};
use wide::f64x4;

use crate::model::{Material, ModelKind, Theory};

pub type Vec6 = SVector<f64, 6>;
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Rest data and stiffness of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementRest {
    /// Rest chord length.
    pub l0: f64,
    /// Rest chord angle (radians, counter-clockwise from +x).
    pub phi0: f64,
    /// The rest chord's direction `(p2 - p1) / l0`, and the angle a chord
    /// makes with it at rest once rounded (a few `eps`, zero along an axis):
    /// the chord's turn `alpha` is its angle from this direction, less that.
    pub dir0: [f64; 2],
    pub turn0: f64,
    /// Axial stiffness `EA / l0`.
    pub ka: f64,
    /// Symmetric bending stiffness `EI / l0`.
    pub ks: f64,
    /// Anti-symmetric bending stiffness `3 EI / ((1 + Psi) l0)`.
    pub kb: f64,
}

impl ElementRest {
    pub fn new(p1: Vector2<f64>, p2: Vector2<f64>, material: &Material) -> Self {
        let d = p2 - p1;
        let l0 = d.norm();
        let phi0 = d.y.atan2(d.x);
        let dir0 = [d.x / l0, d.y / l0];
        let turn0 = turn_from(dir0[0], dir0[1], d.x, d.y);
        let (e, g, a, i) = (material.e, material.g, material.a, material.i);
        let psi = match material.theory {
            Theory::EulerBernoulli => 0.0,
            Theory::Timoshenko => 12.0 * e * i / (g * a * l0 * l0),
        };
        ElementRest { l0, phi0, dir0, turn0, ka: e * a / l0, ks: e * i / l0, kb: 3.0 * e * i / ((1.0 + psi) * l0) }
    }
}

/// The angle of the chord `(dx, dy)` from the unit direction `dir`, in
/// `[-pi, pi]` (`-pi` for a cross component of `-0`).
#[inline(always)]
fn turn_from<L: Lanes>(c: L, s: L, dx: L, dy: L) -> L {
    (c * dy - s * dx).atan2(c * dx + s * dy)
}

/// The arithmetic the element's formulas are written in: one element
/// (`f64`), or four side by side (`wide::f64x4`, what the assembly
/// evaluates). Both do the same operations in the same order (`+ - * /`
/// and `sqrt` round as IEEE says in either, and `atan2` is `wide`'s in
/// both, one lane used of four for one element), so an element's results
/// have the same bits whichever way it is evaluated: the residual's floors,
/// the line search's energies and the assembly agree to the last bit.
/// (`wide`'s `atan2`, a polynomial within two units in the last place,
/// evaluates four at once: the standard library's lane by lane took a
/// third of an element's time. It changes bits, and until sub-steps were
/// split past bifurcations, which branch a far one-step drag ended on, see
/// `Solver::substep`.)
pub trait Lanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> + AddAssign {
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    /// The angle of `(x, self)` in `[-pi, pi]` (`-pi` for `self` `-0` and
    /// `x` negative, as the standard library's).
    fn atan2(self, x: Self) -> Self;
    /// [`wrap_angle`] of each lane.
    fn wrap(self) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        // (wide's, in one lane: the same bits as the four lanes' below)
        f64x4::splat(self).atan2(f64x4::splat(x)).to_array()[0]
    }
    #[inline(always)]
    fn wrap(self) -> f64 {
        wrap_angle(self)
    }
}

impl Lanes for f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> f64x4 {
        f64x4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> f64x4 {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64x4) -> f64x4 {
        f64x4::atan2(self, x)
    }
    #[inline(always)]
    fn wrap(self) -> f64x4 {
        use std::f64::consts::PI;
        // (angles need wrapping only past a half turn: loops, rare)
        if (self.simd_gt(f64x4::splat(-PI)) & self.simd_le(f64x4::splat(PI))).all() {
            return self;
        }
        f64x4::from(self.to_array().map(wrap_angle))
    }
}

/// What the co-rotational formulas read of an element's rest data, in lanes.
#[derive(Clone, Copy, Debug)]
pub struct RestLanes<L> {
    pub l0: L,
    pub dir: [L; 2],
    pub turn0: L,
    pub ka: L,
    pub ks: L,
    pub kb: L,
}

impl RestLanes<f64> {
    #[inline(always)]
    pub fn of(r: &ElementRest) -> Self {
        RestLanes { l0: r.l0, dir: r.dir0, turn0: r.turn0, ka: r.ka, ks: r.ks, kb: r.kb }
    }
}

impl RestLanes<f64x4> {
    /// Four elements' rest data side by side.
    #[inline(always)]
    pub fn of4(r: [&ElementRest; 4]) -> Self {
        let lanes = |f: fn(&ElementRest) -> f64| f64x4::from([f(r[0]), f(r[1]), f(r[2]), f(r[3])]);
        RestLanes {
            l0: lanes(|e| e.l0),
            dir: [lanes(|e| e.dir0[0]), lanes(|e| e.dir0[1])],
            turn0: lanes(|e| e.turn0),
            ka: lanes(|e| e.ka),
            ks: lanes(|e| e.ks),
            kb: lanes(|e| e.kb),
        }
    }
}

/// Wraps an angle to `(-pi, pi]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Natural deformation modes `(r1, r2, r3)` of an element in a configuration
/// (of four, side by side, in `f64x4`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes<L = f64> {
    pub r1: L,
    pub r2: L,
    pub r3: L,
}

/// Co-rotational modes from the core unknowns `c = (theta1, dx, dy, theta2)`,
/// with the chord length and its square.
#[inline(always)]
fn corotational_modes<L: Lanes>(rest: &RestLanes<L>, c: &[L; 4]) -> (Modes<L>, L, L) {
    let (dx, dy) = (c[1], c[2]);
    let l2 = dx * dx + dy * dy;
    // The turn from the rest chord as one angle, `atan2` of the chord's
    // components along the rest direction and across it, rather than the
    // difference of the two chords' angles: the same up to a multiple of
    // 2 pi (which the wrap removes), and exactly zero at rest.
    let alpha = turn_from(rest.dir[0], rest.dir[1], dx, dy) - rest.turn0;
    let (tb1, tb2) = ((c[0] - alpha).wrap(), (c[3] - alpha).wrap());
    let l = l2.sqrt();
    (Modes { r1: l - rest.l0, r2: tb2 - tb1, r3: tb1 + tb2 }, l, l2)
}

/// Modes of the linear model, and its constant mode matrix `B` in the core
/// unknowns (`r = B (c - c0)`: the modes linearised about the rest chord).
#[inline]
fn linear_modes(rest: &ElementRest, c: &[f64; 4], c0: &[f64; 4]) -> (Modes, [[f64; 4]; 3]) {
    let u: [f64; 4] = std::array::from_fn(|k| c[k] - c0[k]);
    let (s, co) = rest.phi0.sin_cos();
    let (n0x, n0y) = (-s, co);
    let k = 2.0 / rest.l0;
    let b = [[0.0, co, s, 0.0], [-1.0, 0.0, 0.0, 1.0], [1.0, -k * n0x, -k * n0y, 1.0]];
    let r = |row: &[f64; 4]| row.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>();
    (Modes { r1: r(&b[0]), r2: r(&b[1]), r3: r(&b[2]) }, b)
}

/// Natural modes of the element for the given model. `q` are the current
/// unknowns and `q0` the rest ones (only the linear model uses them).
pub fn modes(model: ModelKind, rest: &ElementRest, q: &[f64; 6], q0: &[f64; 6]) -> Modes {
    match model {
        ModelKind::Linear => linear_modes(rest, &core_of(q), &core_of(q0)).0,
        _ => corotational_modes(&RestLanes::of(rest), &core_of(q)).0,
    }
}

/// Strain energy from the modes, with the axial strain `e` (with the
/// nonlinearity correction if `nonlinear`).
#[inline(always)]
fn mode_energy<L: Lanes>(nonlinear: bool, rest: &RestLanes<L>, m: &Modes<L>) -> (L, L) {
    let e = if nonlinear { m.r1 + rest.l0 * (m.r2 * m.r2 / L::splat(24.0) + m.r3 * m.r3 / L::splat(40.0)) } else { m.r1 };
    (L::splat(0.5) * (rest.ka * e * e + rest.ks * m.r2 * m.r2 + rest.kb * m.r3 * m.r3), e)
}

/// Strain energy of one element.
pub fn energy(model: ModelKind, rest: &ElementRest, q: &[f64; 6], q0: &[f64; 6]) -> f64 {
    mode_energy(model == ModelKind::Nonlinear, &RestLanes::of(rest), &modes(model, rest, q, q0)).0
}

/// Energy, gradient (internal forces) and Hessian (tangent stiffness) of one
/// element.
pub struct Evaluation {
    pub energy: f64,
    pub grad: Vec6,
    pub hess: Mat6,
}

/// Gradient `U_r` and Hessian `U_rr` of the energy with respect to the modes.
#[inline(always)]
fn mode_derivatives<L: Lanes>(nonlinear: bool, rest: &RestLanes<L>, m: &Modes<L>) -> (L, [L; 3], [[L; 3]; 3]) {
    let (u, e) = mode_energy(nonlinear, rest, m);
    let n = rest.ka * e;
    let zero = L::splat(0.0);
    // de/dr and d2e/dr2 (diagonal): the correction's terms
    let (er, err) = if nonlinear {
        let (h2, h3) = (L::splat(12.0), L::splat(20.0));
        ([L::splat(1.0), rest.l0 * m.r2 / h2, rest.l0 * m.r3 / h3], [zero, rest.l0 / h2, rest.l0 / h3])
    } else {
        ([L::splat(1.0), zero, zero], [zero; 3])
    };
    // (written out: array closures over f64x4 lanes are not inlined)
    let ur = [n * er[0], n * er[1] + rest.ks * m.r2, n * er[2] + rest.kb * m.r3];
    let k = |a: usize, b: usize| rest.ka * er[a] * er[b];
    let urr = [
        [k(0, 0) + n * err[0], k(0, 1), k(0, 2)],
        [k(1, 0), k(1, 1) + (n * err[1] + rest.ks), k(1, 2)],
        [k(2, 0), k(2, 1), k(2, 2) + (n * err[2] + rest.kb)],
    ];
    (u, ur, urr)
}

/// Energy, internal forces and tangent of one element.
pub fn evaluate(model: ModelKind, rest: &ElementRest, q: &[f64; 6], q0: &[f64; 6]) -> Evaluation {
    let c = evaluate_core(model, rest, &core_of(q), &core_of(q0));
    Evaluation { energy: c.energy, grad: Vec6::from_fn(|i, _| c.grad_at(i)), hess: c.full_hess() }
}

/// The element sees positions only through its chord `d = p2 - p1`, so its
/// derivatives are taken in the core unknowns `c = (theta1, dx, dy, theta2)`;
/// `q = (x1, y1, theta1, x2, y2, theta2)` reads core entry `CORE[i]` with
/// sign `SIGN[i]`.
pub const CORE: [usize; 6] = [1, 2, 0, 1, 2, 3];
pub const SIGN: [f64; 6] = [-1.0, -1.0, 1.0, 1.0, 1.0, 1.0];

/// The core unknowns `(theta1, dx, dy, theta2)` of element unknowns `q`.
#[inline]
pub fn core_of(q: &[f64; 6]) -> [f64; 4] {
    [q[2], q[3] - q[0], q[4] - q[1], q[5]]
}

/// Energy, gradient and Hessian of one element in its core unknowns
/// `c = (theta1, dx, dy, theta2)` (see [`CORE`]); `c0` are the rest ones.
/// (Of four elements, side by side, in `f64x4`.)
#[derive(Clone, Copy, Debug)]
pub struct CoreEvaluation<L = f64> {
    pub energy: L,
    pub grad: [L; 4],
    /// Symmetric, both halves filled.
    pub hess: [[L; 4]; 4],
}

impl CoreEvaluation {
    /// The Hessian in `(x1, y1, theta1, x2, y2, theta2)`.
    pub fn full_hess(&self) -> Mat6 {
        Mat6::from_fn(|i, j| SIGN[i] * SIGN[j] * self.hess[CORE[i]][CORE[j]])
    }
}

impl CoreEvaluation<f64x4> {
    /// The four elements' values, each lane as an array (entry `k` is
    /// element `k`'s): read through [`Evaluated`] with [`Lane`].
    #[inline(always)]
    pub fn arrays(&self) -> CoreEvaluation<[f64; 4]> {
        let rows = |v: &[f64x4; 4]| [v[0].to_array(), v[1].to_array(), v[2].to_array(), v[3].to_array()];
        CoreEvaluation { energy: self.energy.to_array(), grad: rows(&self.grad), hess: [rows(&self.hess[0]), rows(&self.hess[1]), rows(&self.hess[2]), rows(&self.hess[3])] }
    }
}

/// An element's energy and its derivatives in the core unknowns, however
/// they are stored.
pub trait Evaluated {
    fn energy(&self) -> f64;
    /// Entry `c` of the gradient in the core unknowns.
    fn grad(&self, c: usize) -> f64;
    /// Entry `(r, c)` of the core Hessian.
    fn hess(&self, r: usize, c: usize) -> f64;
    /// Entry `i` of the gradient in `(x1, y1, theta1, x2, y2, theta2)`.
    #[inline(always)]
    fn grad_at(&self, i: usize) -> f64 {
        SIGN[i] * self.grad(CORE[i])
    }
}

impl Evaluated for CoreEvaluation {
    #[inline(always)]
    fn energy(&self) -> f64 {
        self.energy
    }
    #[inline(always)]
    fn grad(&self, c: usize) -> f64 {
        self.grad[c]
    }
    #[inline(always)]
    fn hess(&self, r: usize, c: usize) -> f64 {
        self.hess[r][c]
    }
}

/// Element `.1` of four evaluated side by side (see
/// [`CoreEvaluation::arrays`]), read in place: making each its own
/// [`CoreEvaluation`] costs as much as a third of their evaluation.
pub struct Lane<'a>(pub &'a CoreEvaluation<[f64; 4]>, pub usize);

impl Evaluated for Lane<'_> {
    #[inline(always)]
    fn energy(&self) -> f64 {
        self.0.energy[self.1]
    }
    #[inline(always)]
    fn grad(&self, c: usize) -> f64 {
        self.0.grad[c][self.1]
    }
    #[inline(always)]
    fn hess(&self, r: usize, c: usize) -> f64 {
        self.0.hess[r][c][self.1]
    }
}

/// [`evaluate`] in the core unknowns: what the assembly uses, a 4x4 Hessian
/// instead of a 6x6 one.
#[inline(always)]
pub fn evaluate_core(model: ModelKind, rest: &ElementRest, c: &[f64; 4], c0: &[f64; 4]) -> CoreEvaluation {
    if model == ModelKind::Linear {
        let (m, b) = linear_modes(rest, c, c0);
        let (energy, ur, urr) = mode_derivatives(false, &RestLanes::of(rest), &m);
        let grad = std::array::from_fn(|i| (0..3).map(|a| b[a][i] * ur[a]).sum());
        let mut hess = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in i..4 {
                let h: f64 = (0..3).flat_map(|a| (0..3).map(move |e| (a, e))).map(|(a, e)| b[a][i] * urr[a][e] * b[e][j]).sum();
                hess[i][j] = h;
                hess[j][i] = h;
            }
        }
        return CoreEvaluation { energy, grad, hess };
    }
    corotational_core(model == ModelKind::Nonlinear, &RestLanes::of(rest), c)
}

/// [`evaluate_core`] of four elements of a co-rotational model
/// (`nonlinear` or `corotational`) side by side: the same bits as four
/// calls, in about half the time.
#[inline(always)]
pub fn evaluate_core4(nonlinear: bool, rest: [&ElementRest; 4], c: &[[f64; 4]; 4]) -> CoreEvaluation<f64x4> {
    corotational_core(nonlinear, &RestLanes::of4(rest), &to_lanes(c))
}

/// Four rows of four, as four lanes of four (entry `k` of each row in lane
/// `k`). (Written out: array closures over lanes are not inlined.)
#[inline(always)]
fn to_lanes(c: &[[f64; 4]; 4]) -> [f64x4; 4] {
    let lane = |k: usize| f64x4::from([c[0][k], c[1][k], c[2][k], c[3][k]]);
    [lane(0), lane(1), lane(2), lane(3)]
}

/// The co-rotational models' energy, gradient and core Hessian.
#[inline(always)]
fn corotational_core<L: Lanes>(nonlinear: bool, rest: &RestLanes<L>, c: &[L; 4]) -> CoreEvaluation<L> {
    let (dx, dy) = (c[1], c[2]);
    let (m, l, l2) = corotational_modes(rest, c);
    let (energy, ur, urr) = mode_derivatives(nonlinear, rest, &m);
    let two = L::splat(2.0);

    // From modes r to s = (l, tb1, tb2): r1 = l - l0, r2 = tb2 - tb1, r3 = tb1 + tb2.
    let us = [ur[0], ur[2] - ur[1], ur[1] + ur[2]];
    // U_ss = T^T U_rr T, T = [[1, 0, 0], [0, -1, 1], [0, 1, 1]] (U_rr symmetric).
    let (a00, a01, a02) = (urr[0][0], urr[0][1], urr[0][2]);
    let (a11, a12, a22) = (urr[1][1], urr[1][2], urr[2][2]);
    let uss = [
        [a00, a02 - a01, a01 + a02],
        [a02 - a01, a11 - two * a12 + a22, a22 - a11],
        [a01 + a02, a22 - a11, a11 + two * a12 + a22],
    ];

    let (cx, cy) = (dx / l, dy / l);
    let (gx, gy) = (-dy / l2, dx / l2); // gradient of phi with respect to d
    // The Jacobian of s = (l, tb1, tb2) with respect to c = (theta1, dx, dy,
    // theta2) has columns e_tb1, (cx, -gx, -gx), (cy, -gy, -gy), e_tb2: a
    // chord component d moves l by c_d and both tb by -g_d. Written out,
    // grad = J^T U_s and hess = J^T U_ss J + U_s . d2s/dc2.
    let wtb = us[1] + us[2];
    let grad = [us[1], cx * us[0] - gx * wtb, cy * us[0] - gy * wtb, us[2]];
    let (s1, s2) = (uss[1][1] + uss[1][2], uss[1][2] + uss[2][2]); // U_ss (e1 + e2)
    let (m0, ww) = (uss[0][1] + uss[0][2], s1 + s2); // e_l^T U_ss w, w^T U_ss w
    let (h0x, h0y) = (cx * uss[0][1] - gx * s1, cy * uss[0][1] - gy * s1);
    let (h3x, h3y) = (cx * uss[0][2] - gx * s2, cy * uss[0][2] - gy * s2);
    let a00 = uss[0][0];
    let dd = |ca: L, ga: L, cb: L, gb: L| ca * cb * a00 - (ca * gb + ga * cb) * m0 + ga * gb * ww;
    let (mut hxx, mut hxy, mut hyy) = (dd(cx, gx, cx, gx), dd(cx, gx, cy, gy), dd(cy, gy, cy, gy));
    // Geometric terms on the chord: d2l/dd2 = (I - c c^T) / l and
    // d2phi/dd2 = [[2 dx dy, dy^2 - dx^2], [dy^2 - dx^2, -2 dx dy]] / l^4,
    // both tb having d2tb/dd2 = -d2phi/dd2.
    let (one, l4) = (L::splat(1.0), l2 * l2);
    hxx += us[0] * (one - cx * cx) / l - wtb * two * dx * dy / l4;
    hxy += -us[0] * cx * cy / l - wtb * (dy * dy - dx * dx) / l4;
    hyy += us[0] * (one - cy * cy) / l + wtb * two * dx * dy / l4;
    let hess = [
        [uss[1][1], h0x, h0y, uss[1][2]],
        [h0x, hxx, hxy, h3x],
        [h0y, hxy, hyy, h3y],
        [uss[1][2], h3x, h3y, uss[2][2]],
    ];
    CoreEvaluation { energy, grad, hess }
}
