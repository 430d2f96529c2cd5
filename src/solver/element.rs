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
//! chord's turn, is taken in `(-pi, pi]`: the wrap makes any multiple of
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

use nalgebra::{SMatrix, SVector, Vector2};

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
        let turn0 = turn_from(dir0, d.x, d.y);
        let (e, g, a, i) = (material.e, material.g, material.a, material.i);
        let psi = match material.theory {
            Theory::EulerBernoulli => 0.0,
            Theory::Timoshenko => 12.0 * e * i / (g * a * l0 * l0),
        };
        ElementRest { l0, phi0, dir0, turn0, ka: e * a / l0, ks: e * i / l0, kb: 3.0 * e * i / ((1.0 + psi) * l0) }
    }
}

/// The angle of the chord `(dx, dy)` from the unit direction `dir`, in
/// `(-pi, pi]`.
#[inline(always)]
fn turn_from(dir: [f64; 2], dx: f64, dy: f64) -> f64 {
    let [c, s] = dir;
    (c * dy - s * dx).atan2(c * dx + s * dy)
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

/// Natural deformation modes `(r1, r2, r3)` of an element in a configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes {
    pub r1: f64,
    pub r2: f64,
    pub r3: f64,
}

/// Co-rotational modes from the core unknowns `c = (theta1, dx, dy, theta2)`,
/// with the chord length and its square.
#[inline]
fn corotational_modes(rest: &ElementRest, c: &[f64; 4]) -> (Modes, f64, f64) {
    let (dx, dy) = (c[1], c[2]);
    let l2 = dx * dx + dy * dy;
    // The turn from the rest chord as one angle, `atan2` of the chord's
    // components along the rest direction and across it, rather than the
    // difference of the two chords' angles: the same up to a multiple of
    // 2 pi (which the wrap removes), exactly zero at rest, bit for bit the
    // old value for a rest chord along +x, and glibc's atan2 takes its short
    // path for the small angles a chord turns by in most elements (measured
    // on a circle of 100,000 elements: an assembly 7% faster).
    let alpha = turn_from(rest.dir0, dx, dy) - rest.turn0;
    let (tb1, tb2) = (wrap_angle(c[0] - alpha), wrap_angle(c[3] - alpha));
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
        _ => corotational_modes(rest, &core_of(q)).0,
    }
}

/// Strain energy from the modes, with `de/dr` and `e`.
#[inline]
fn mode_energy(model: ModelKind, rest: &ElementRest, m: &Modes) -> (f64, f64) {
    let e = match model {
        ModelKind::Nonlinear => m.r1 + rest.l0 * (m.r2 * m.r2 / 24.0 + m.r3 * m.r3 / 40.0),
        _ => m.r1,
    };
    (0.5 * (rest.ka * e * e + rest.ks * m.r2 * m.r2 + rest.kb * m.r3 * m.r3), e)
}

/// Strain energy of one element.
pub fn energy(model: ModelKind, rest: &ElementRest, q: &[f64; 6], q0: &[f64; 6]) -> f64 {
    mode_energy(model, rest, &modes(model, rest, q, q0)).0
}

/// Energy, gradient (internal forces) and Hessian (tangent stiffness) of one
/// element.
pub struct Evaluation {
    pub energy: f64,
    pub grad: Vec6,
    pub hess: Mat6,
}

/// Gradient `U_r` and Hessian `U_rr` of the energy with respect to the modes.
#[inline]
fn mode_derivatives(model: ModelKind, rest: &ElementRest, m: &Modes) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let (u, e) = mode_energy(model, rest, m);
    let n = rest.ka * e;
    let (er, err) = match model {
        ModelKind::Nonlinear => ([1.0, rest.l0 * m.r2 / 12.0, rest.l0 * m.r3 / 20.0], [0.0, rest.l0 / 12.0, rest.l0 / 20.0]),
        _ => ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
    };
    let stiff = [0.0, rest.ks, rest.kb];
    let r = [m.r1, m.r2, m.r3];
    let ur: [f64; 3] = std::array::from_fn(|a| n * er[a] + stiff[a] * r[a]);
    let mut urr = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            urr[a][b] = rest.ka * er[a] * er[b];
        }
        urr[a][a] += n * err[a] + stiff[a];
    }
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
#[derive(Clone, Copy, Debug)]
pub struct CoreEvaluation {
    pub energy: f64,
    pub grad: [f64; 4],
    /// Symmetric, both halves filled.
    pub hess: [[f64; 4]; 4],
}

impl CoreEvaluation {
    /// Entry `i` of the gradient in `(x1, y1, theta1, x2, y2, theta2)`.
    #[inline]
    pub fn grad_at(&self, i: usize) -> f64 {
        SIGN[i] * self.grad[CORE[i]]
    }

    /// The Hessian in `(x1, y1, theta1, x2, y2, theta2)`.
    pub fn full_hess(&self) -> Mat6 {
        Mat6::from_fn(|i, j| SIGN[i] * SIGN[j] * self.hess[CORE[i]][CORE[j]])
    }
}

/// [`evaluate`] in the core unknowns: what the assembly uses, a 4x4 Hessian
/// instead of a 6x6 one.
#[inline(always)]
pub fn evaluate_core(model: ModelKind, rest: &ElementRest, c: &[f64; 4], c0: &[f64; 4]) -> CoreEvaluation {
    if model == ModelKind::Linear {
        let (m, b) = linear_modes(rest, c, c0);
        let (energy, ur, urr) = mode_derivatives(model, rest, &m);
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

    let (dx, dy) = (c[1], c[2]);
    let (m, l, l2) = corotational_modes(rest, c);
    let (energy, ur, urr) = mode_derivatives(model, rest, &m);

    // From modes r to s = (l, tb1, tb2): r1 = l - l0, r2 = tb2 - tb1, r3 = tb1 + tb2.
    let us = [ur[0], ur[2] - ur[1], ur[1] + ur[2]];
    // U_ss = T^T U_rr T, T = [[1, 0, 0], [0, -1, 1], [0, 1, 1]] (U_rr symmetric).
    let (a00, a01, a02) = (urr[0][0], urr[0][1], urr[0][2]);
    let (a11, a12, a22) = (urr[1][1], urr[1][2], urr[2][2]);
    let uss = [
        [a00, a02 - a01, a01 + a02],
        [a02 - a01, a11 - 2.0 * a12 + a22, a22 - a11],
        [a01 + a02, a22 - a11, a11 + 2.0 * a12 + a22],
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
    let dd = |ca: f64, ga: f64, cb: f64, gb: f64| ca * cb * a00 - (ca * gb + ga * cb) * m0 + ga * gb * ww;
    let (mut hxx, mut hxy, mut hyy) = (dd(cx, gx, cx, gx), dd(cx, gx, cy, gy), dd(cy, gy, cy, gy));
    // Geometric terms on the chord: d2l/dd2 = (I - c c^T) / l and
    // d2phi/dd2 = [[2 dx dy, dy^2 - dx^2], [dy^2 - dx^2, -2 dx dy]] / l^4,
    // both tb having d2tb/dd2 = -d2phi/dd2.
    let l4 = l2 * l2;
    hxx += us[0] * (1.0 - cx * cx) / l - wtb * 2.0 * dx * dy / l4;
    hxy += -us[0] * cx * cy / l - wtb * (dy * dy - dx * dx) / l4;
    hyy += us[0] * (1.0 - cy * cy) / l + wtb * 2.0 * dx * dy / l4;
    let hess = [
        [uss[1][1], h0x, h0y, uss[1][2]],
        [h0x, hxx, hxy, h3x],
        [h0y, hxy, hyy, h3y],
        [uss[1][2], h3x, h3y, uss[2][2]],
    ];
    CoreEvaluation { energy, grad, hess }
}
