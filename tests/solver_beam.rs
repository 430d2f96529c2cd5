//! Validation against beam theory, each test naming its reference.

mod support;

use flexcurve::model::{Constraints, Dof, Load, Material, ModelKind, State, Theory, Vector};
use flexcurve::solver::{Solver, Step};
use std::f64::consts::{PI, TAU};
use support::{clamp, pinned_column, straight, sway};

fn solve_cantilever(n: usize, len: f64, mat: Material, model: ModelKind, load: Load) -> (State, Solver) {
    let curve = straight(n, len / (n - 1) as f64);
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    let mut solver = Solver::new(&curve, &mat, model).unwrap();
    let rest = State::rest(&curve);
    let eq = solver
        .solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &[load] })
        .expect("cantilever converges");
    assert!(eq.report.converged);
    (eq.state, solver)
}

/// Cantilever under a tip load P (Timoshenko 1955; Gere & Timoshenko,
/// Mechanics of Materials, table of cantilever deflections):
///
/// ```text
///  |=============================o  <- P (down)
///  clamp         L
///  tip deflection  v = P L^3 / (3 E I)  (+ P L / (G A) with shear, shear coefficient 1)
///  tip rotation    t = P L^2 / (2 E I)
/// ```
/// The natural-mode element reproduces the cubic beam exactly at the nodes,
/// so the linear model matches to round-off on any mesh; the nonlinear model
/// matches to first order under a small load.
#[test]
fn cantilever_small_tip_load_matches_linear_beam_theory() {
    let len = 10.0;
    for theory in [Theory::EulerBernoulli, Theory::Timoshenko] {
        let mat = Material { e: 1.0, g: 1.0, a: 3.0, i: 1.0, theory };
        let (ei, ga) = (mat.e * mat.i, mat.g * mat.a);
        let shear = if theory == Theory::Timoshenko { 1.0 / ga } else { 0.0 };
        for (model, p, tol) in [(ModelKind::Linear, 0.5, 1e-9), (ModelKind::Nonlinear, 1e-5, 1e-3)] {
            let n = 11;
            let load = Load { vertex: n - 1, force: Vector::new(0.0, -p), moment: 0.0 };
            let (st, _) = solve_cantilever(n, len, mat, model, load);
            let v_ref = p * len.powi(3) / (3.0 * ei) + p * len * shear;
            let t_ref = p * len * len / (2.0 * ei);
            let tip = st.point(n - 1);
            assert!(((-tip.y) - v_ref).abs() <= tol * v_ref, "{theory:?} {model:?}: deflection {} vs {v_ref}", -tip.y);
            assert!(((-st.theta(n - 1)) - t_ref).abs() <= tol * t_ref, "{theory:?} {model:?}: rotation");
            // every vertex on the textbook curve v(x) = P x^2 (3L - x) / (6EI) + P x / (GA)
            for i in 0..n {
                let x = i as f64 * len / (n - 1) as f64;
                let v = p * x * x * (3.0 * len - x) / (6.0 * ei) + p * x * shear;
                assert!((-st.point(i).y - v).abs() <= tol * v_ref, "{theory:?} {model:?}: vertex {i}");
            }
        }
    }
}

/// Pure bending (Euler 1744): an end moment M = 2 pi E I / L rolls a straight
/// cantilever into a full circle of radius L / (2 pi) whose end returns to the
/// clamp with a rotation of 2 pi.
#[test]
fn end_moment_rolls_a_cantilever_into_a_circle() {
    let len = 10.0;
    let n = 41;
    let mat = Material::default();
    let m = TAU * mat.e * mat.i / len;
    let load = Load { vertex: n - 1, force: Vector::zeros(), moment: m };
    let (st, solver) = solve_cantilever(n, len, mat, ModelKind::Nonlinear, load);
    let radius = len / TAU;
    let tip = st.point(n - 1);
    assert!(tip.coords.norm() < 1e-4 * len, "tip ends at {tip}, not at the clamp");
    assert!((st.theta(n - 1) - TAU).abs() < 1e-6, "tip rotation {}", st.theta(n - 1));
    for i in 0..n {
        let r = (st.point(i) - nalgebra::Point2::new(0.0, radius)).norm();
        assert!((r - radius).abs() < 1e-5 * radius, "vertex {i} at distance {r} from the centre, expected {radius}");
    }
    // The rod's length (bows included) is kept by the nonlinear model.
    assert!((solver.rod_length(&st) - len).abs() < 1e-5 * len);

    // Without the correction the chords keep their length, so the circle
    // through the vertices is larger by about (2 pi / n)^2 / 24.
    let (stc, _) = solve_cantilever(n, len, mat, ModelKind::Corotational, load);
    let rc = (stc.point(n / 2) - nalgebra::Point2::new(0.0, radius)).norm();
    let h = TAU / (n - 1) as f64;
    assert!(rc > radius * (1.0 + 0.5 * h * h / 24.0), "corotational circle radius {rc} should exceed {radius}");
}

/// Large deflection of a cantilever under a dead tip load P (the elastica;
/// Bisshopping & Drucker 1945), computed here independently by shooting on
/// the extensible elastica equations with a fourth-order Runge-Kutta scheme:
///
/// ```text
///  theta'' = P (1 + eps) cos(theta) / EI,  eps = -P sin(theta) / EA
///  x' = (1 + eps) cos(theta),  y' = (1 + eps) sin(theta)
///  theta(0) = 0, theta'(L) = 0
/// ```
/// The error of the discrete tip position falls as the curve is refined.
#[test]
fn large_tip_load_matches_the_elastica() {
    let len = 10.0;
    let mat = Material::default();
    let (ei, ea) = (mat.e * mat.i, mat.e * mat.a);
    let p = 3.0 * ei / (len * len); // P L^2 / EI = 3: tip rotation about 55 degrees
    let (xr, yr, tr) = elastica_tip(p, len, ei, ea);
    assert!(tr < -0.8, "reference tip rotation {tr} should be large");
    let mut errors = Vec::new();
    for n in [6, 11, 21, 41] {
        let load = Load { vertex: n - 1, force: Vector::new(0.0, -p), moment: 0.0 };
        let (st, _) = solve_cantilever(n, len, mat, ModelKind::Nonlinear, load);
        let tip = st.point(n - 1);
        let err = ((tip.x - xr).powi(2) + (tip.y - yr).powi(2)).sqrt();
        assert!((st.theta(n - 1) - tr).abs() < 0.05, "tip rotation {} vs {tr}", st.theta(n - 1));
        errors.push(err);
    }
    eprintln!("elastica tip ({xr}, {yr}, {tr}); errors {errors:?}");
    for w in errors.windows(2) {
        assert!(w[1] < 0.6 * w[0], "error must fall with refinement: {errors:?}");
    }
    assert!(errors[3] < 2e-3 * len, "finest error {errors:?}");
}

/// One classical fourth-order Runge-Kutta step of `y' = f(y)`.
fn rk4<const N: usize>(f: &impl Fn([f64; N]) -> [f64; N], y: [f64; N], h: f64) -> [f64; N] {
    let k1 = f(y);
    let k2 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
    let k3 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
    let k4 = f(std::array::from_fn(|i| y[i] + h * k3[i]));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Tip of the extensible elastica by shooting on theta'(0).
fn elastica_tip(p: f64, len: f64, ei: f64, ea: f64) -> (f64, f64, f64) {
    let integrate = |k0: f64| -> [f64; 4] {
        let steps = 4000;
        let h = len / steps as f64;
        let f = |s: [f64; 4]| -> [f64; 4] {
            let eps = -p * s[0].sin() / ea;
            [s[1], p * (1.0 + eps) * s[0].cos() / ei, (1.0 + eps) * s[0].cos(), (1.0 + eps) * s[0].sin()]
        };
        let mut y = [0.0, k0, 0.0, 0.0];
        for _ in 0..steps {
            y = rk4(&f, y, h);
        }
        y
    };
    // secant iteration on the free-end condition theta'(L) = 0
    let (mut a, mut b) = (-p * len / ei, -0.5 * p * len / ei);
    let (mut fa, mut fb) = (integrate(a)[1], integrate(b)[1]);
    for _ in 0..60 {
        if fb.abs() < 1e-13 {
            break;
        }
        let c = b - fb * (b - a) / (fb - fa);
        a = b;
        fa = fb;
        b = c;
        fb = integrate(b)[1];
    }
    let y = integrate(b);
    (y[2], y[3], y[0])
}

/// Pi is not a free parameter: a quarter-turn end rotation prescribed on a
/// cantilever gives a quarter circle (constant curvature under a pure moment).
#[test]
fn prescribed_end_rotation_bends_into_an_arc() {
    let len = 8.0;
    let n = 33;
    let curve = straight(n, len / (n - 1) as f64);
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::Theta, PI / 2.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let rest = State::rest(&curve);
    let eq = solver.solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &[] }).unwrap();
    let r = len / (PI / 2.0);
    let tip = eq.state.point(n - 1);
    assert!((tip.x - r).abs() < 1e-4 * len && (tip.y - r).abs() < 1e-4 * len, "tip {tip} should be at ({r}, {r})");
    assert_eq!(eq.state.theta(n - 1), PI / 2.0, "prescribed rotation holds exactly");
}

/// A long column clamped at one end and pinned at the other, its pinned end
/// pushed along the axis by a tenth of the length in one step, buckles into
/// its first elastica mode (Euler 1744; the clamped-pinned column buckles
/// first at P = 20.19 EI / L^2), computed here independently by shooting on
/// the inextensible elastica (the rod's EA / P is about 1e5, so its strain
/// is negligible):
///
/// ```text
///  EI theta'' = F_x sin(theta) - F_y cos(theta),  x' = cos(theta),  y' = sin(theta)
///  theta(0) = 0; at s = L: theta' = 0 (the pin carries no moment), y = 0, x = 0.9 L
/// ```
/// with Newton on `(theta'(0), F_x, F_y)` from the linear buckling mode.
/// On 1,000 vertices the plain elimination's round-off made up negative
/// pivots by the hundred, so the straight compressed column (a saddle with
/// 164 negative eigenvalues) was accepted: it shortened like a spring.
#[test]
fn a_long_column_pushed_along_its_axis_buckles_into_the_elastica() {
    let reference = clamped_pinned_elastica_sway(0.9);
    assert!((reference - 0.1895).abs() < 1e-3, "the reference is the first mode: {reference}");
    column_pushed_in_one_step_is_the_elastica(1000, &Material::default(), reference);
}

/// The same push on 30,000 vertices, in one step: the same elastica. Its
/// sub-steps used to be given up at a millionth of the motion, just before
/// one small enough to leave the straight shape (the strain at which a rod
/// first buckles falls with the square of its length): NotConverged.
#[test]
fn a_rod_of_30000_vertices_pushed_in_one_step_buckles_into_the_elastica() {
    column_pushed_in_one_step_is_the_elastica(30_000, &Material::default(), clamped_pinned_elastica_sway(0.9));
}

/// The same push on 10,000 vertices a hundred times softer in bending (I =
/// 0.01; the buckled rod's axial force is 20.2 EI / L^2 = 2e-9). Newton
/// makes slow progress down its very flat energy, and the stagnation rule
/// (no halving of the residual in three iterations, within 64 round-off
/// floors) used to stop it short: "converged" at a residual of 7.8e-11, the
/// sway 5e-4 of itself off the elastica's. Iterations that still lower the
/// energy by more than its rounding are progress now: it ends at a
/// residual of 6e-12, the sway 7e-6 off (4e-5 of itself; the tolerance
/// is 5e-5). (100,000 unit segments of the default
/// material, pushed alike, ended 1.7% off; now 0.35%.)
#[test]
fn a_soft_rod_pushed_in_one_step_is_not_stopped_short_of_the_elastica() {
    let soft = Material { i: 0.01, ..Material::default() };
    column_pushed_in_one_step_is_the_elastica(10_000, &soft, clamped_pinned_elastica_sway(0.9));
}

/// Pushes a clamped-pinned column of `n` unit segments to 0.9 of its length
/// in one step and checks the elastica's sway `reference` (over the
/// length), the length kept, and a stable equilibrium.
fn column_pushed_in_one_step_is_the_elastica(n: usize, material: &Material, reference: f64) {
    let (curve, cons) = pinned_column(n, 0.9);
    let len = (n - 1) as f64;
    let mut solver = Solver::new(&curve, material, ModelKind::Nonlinear).unwrap();
    let rest = State::rest(&curve);
    let eq = solver.solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &[] }).expect("the push converges");
    assert!(eq.report.converged);
    let sway = sway(&eq.state) / len;
    eprintln!("{n} vertices: sway / L {sway} (elastica {reference}); {:?}", eq.report);
    assert!((sway - reference).abs() < 5e-5, "{n} vertices: sway / L {sway} against the elastica's {reference}");
    assert!((solver.rod_length(&eq.state) / len - 1.0).abs() < 1e-4, "{n} vertices: the length is kept");
    assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "{n} vertices: a stable equilibrium");
}

/// Largest deflection over the length of the clamped-pinned inextensible
/// elastica whose ends are `ratio` of its length apart (unit length and EI).
fn clamped_pinned_elastica_sway(ratio: f64) -> f64 {
    // -> (theta'(1), y(1), x(1) - ratio, max |y|)
    let shoot = |u: [f64; 3]| -> ([f64; 3], f64) {
        let [k0, fx, fy] = u;
        let steps = 4000;
        let h = 1.0 / steps as f64;
        let f = |s: [f64; 4]| -> [f64; 4] { [s[1], fx * s[0].sin() - fy * s[0].cos(), s[0].cos(), s[0].sin()] };
        let (mut s, mut top) = ([0.0, k0, 0.0, 0.0], 0.0f64);
        for _ in 0..steps {
            s = rk4(&f, s, h);
            top = top.max(s[3].abs());
        }
        ([s[1], s[3], s[2] - ratio], top)
    };
    // The linear mode y = A (b - b x + sin(b x) - b cos(b x)), tan b = b,
    // with its amplitude A from the shortening (1 - ratio) = 1/2 int y'^2.
    let b = 4.493409457909064;
    let slope2: f64 = (0..1000)
        .map(|i| {
            let x = (i as f64 + 0.5) / 1000.0;
            (-b + b * (b * x).cos() + b * b * (b * x).sin()).powi(2)
        })
        .sum::<f64>()
        / 1000.0;
    let a = (2.0 * (1.0 - ratio) / slope2).sqrt();
    let mut u = [a * b.powi(3), -b * b, a * b.powi(3)];
    for _ in 0..30 {
        let (r, _) = shoot(u);
        if r.iter().all(|v| v.abs() < 1e-12) {
            break;
        }
        // Newton, the Jacobian by forward differences
        let mut jac = nalgebra::Matrix3::zeros();
        for j in 0..3 {
            let mut du = u;
            let e = 1e-7 * u[j].abs().max(1.0);
            du[j] += e;
            let (r2, _) = shoot(du);
            for i in 0..3 {
                jac[(i, j)] = (r2[i] - r[i]) / e;
            }
        }
        let step = jac.lu().solve(&-nalgebra::Vector3::from(r)).expect("a regular Jacobian");
        u = std::array::from_fn(|i| u[i] + step[i]);
    }
    let (r, top) = shoot(u);
    assert!(r.iter().all(|v| v.abs() < 1e-9), "the shooting converged: {r:?}");
    top
}
