//! The paper's figures as scenes (scenes/figN.json): each test loads the
//! scene, performs the figure's edit through the solver API as a sequence
//! of steps (each from the previous equilibrium, as the editor does), and
//! asserts the physical point of the figure. Lengths are the rod's length,
//! bows of bent segments included (`Solver::rod_length`).

mod support;
use support::{correlation, turning};
use std::f64::consts::{PI, TAU};
use std::path::Path;

use flexcurve::model::{Constraints, Dof, ModelKind, Point, State};
use flexcurve::scene::{Loaded, Scene};
use flexcurve::solver::{Solver, Step};

fn open(name: &str) -> (Scene, Loaded) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scene::open(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs `steps` solves; `at(k, t)` gives the constraints of step k (t = k / steps).
fn drive(
    loaded: &Loaded,
    model: ModelKind,
    steps: usize,
    at: impl Fn(usize, f64, &Constraints) -> Constraints,
) -> (Solver, State) {
    let p = &loaded.problem;
    let mut solver = Solver::new(&p.curve, &p.material, model).unwrap();
    let mut st = loaded.state.clone();
    for k in 1..=steps {
        let c = at(k, k as f64 / steps as f64, &p.constraints);
        let eq = solver
            .solve(Step {
                from: &st,
                from_loads: &p.loads,
                constraints: &c,
                loads: &p.loads,
            })
            .unwrap_or_else(|e| panic!("{model:?} step {k}: {e}"));
        assert!(eq.report.converged);
        st = eq.state;
    }
    (solver, st)
}

fn with_position(base: &Constraints, v: usize, p: Point) -> Constraints {
    let mut c = base.clone();
    c.set(v, Dof::X, p.x);
    c.set(v, Dof::Y, p.y);
    c
}


/// Figure 1: a straight thread, clamped at one end, its free end brought
/// up and back: it bends in one smooth arc like a real thread, keeps its
/// length and settles in a stable equilibrium.
#[test]
fn fig1_a_straight_thread_bends_smoothly_and_keeps_its_length() {
    let (_, l) = open("fig1.json");
    let len = l.problem.curve.length();
    let target = Point::new(12.0, 24.0);
    let start = Point::new(40.0, 0.0);
    let (mut solver, st) = drive(&l, ModelKind::Nonlinear, 20, |_, t, base| {
        with_position(base, 40, start + (target - start) * t)
    });
    assert_eq!(st.point(0), Point::new(0.0, 0.0));
    assert_eq!(st.theta(0), 0.0);
    assert_eq!(st.point(40), target);
    let rod = solver.rod_length(&st);
    assert!((rod - len).abs() < 0.005 * len, "rod length {rod} of {len}");
    let turns = turning(&st.points(), false);
    let max = turns.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(
        max < 15f64.to_radians(),
        "a smooth bend: largest turn {max} rad"
    );
    let kink = turns
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(
        kink < 2f64.to_radians(),
        "no kink: neighbouring turns differ by up to {kink} rad"
    );
    let total: f64 = turns.iter().sum();
    // The clamp holds the first segment along +x; the free end is brought
    // above and behind: the thread curls up (its tangent turns past
    // vertical somewhere) rather than going straight to the end.
    let steepest = (1..40)
        .map(|i| turns[..i].iter().sum::<f64>())
        .fold(0.0f64, |m, a| m.max(a));
    assert!(
        steepest > PI / 2.0,
        "the thread curls up: its tangent turns by at most {steepest} rad"
    );
    let _ = total;
    assert_eq!(
        solver.negative_eigenvalues(&st, &with_position(&l.problem.constraints, 40, target)),
        Ok(0)
    );
}

/// Figure 2: a sine curve, clamped at its left end, its right end lifted:
/// the curve bends as a whole and its wave is kept (the turning angles
/// still follow the rest wave), its length too.
#[test]
fn fig2_an_edited_sine_curve_keeps_its_wave() {
    let (_, l) = open("fig2.json");
    let rest: Vec<Point> = l.problem.curve.points().to_vec();
    let end = rest[80];
    let target = end + flexcurve::model::Vector::new(-12.0, 30.0);
    let (solver, st) = drive(&l, ModelKind::Nonlinear, 20, |_, t, base| {
        with_position(base, 80, end + (target - end) * t)
    });
    let len = l.problem.curve.length();
    let rod = solver.rod_length(&st);
    assert!((rod - len).abs() < 0.005 * len, "rod length {rod} of {len}");
    let t0 = turning(&rest, false);
    let t1 = turning(&st.points(), false);
    // The edit adds a slow bend; the wave (the rest's turning) stays.
    let c = correlation(&t0, &t1);
    assert!(c > 0.95, "wave kept: correlation of turning angles {c}");
    let moved = (0..81)
        .map(|i| (st.point(i) - rest[i]).norm())
        .fold(0.0, f64::max);
    assert!(moved > 20.0, "and the edit is not small: {moved}");
}

/// Figure 3: the free end of a clamped straight curve dragged twice around a
/// circle while its rotation is prescribed up to 4 pi: loops form, every step
/// converges, the end's rotation passes 2 pi without a jump, the curve's
/// tangent turns by 4 pi in all, and the length is kept.
#[test]
fn fig3_loops_and_large_rotations() {
    let (_, l) = open("fig3.json");
    let n = 120;
    let len = l.problem.curve.length();
    let centre = Point::new(0.45 * len, 0.0);
    let r = 0.15 * len;
    let (solver, st) = drive(&l, ModelKind::Nonlinear, 64, |_, t, base| {
        let ang = TAU * t;
        let mut c = with_position(
            base,
            n - 1,
            centre + flexcurve::model::Vector::new(r * ang.cos(), r * ang.sin()),
        );
        c.set(n - 1, Dof::Theta, 2.0 * TAU * t);
        c
    });
    assert_eq!(st.theta(n - 1), 2.0 * TAU);
    let total: f64 = turning(&st.points(), false).iter().sum();
    assert!(
        (total - 2.0 * TAU).abs() < 0.1,
        "the tangent turns by {total} rad, expected 4 pi"
    );
    let rod = solver.rod_length(&st);
    assert!((rod - len).abs() < 0.01 * len, "rod length {rod} of {len}");
}

/// Knots made by twisting both ends a full turn each while bringing them
/// together, then pulled apart (the protocol of figures 6 and 7).
fn knot_and_pull(l: &Loaded, model: ModelKind, last: usize, twist: f64) -> (Solver, State) {
    // The gap between the ends, from their rest distance (the rod's length
    // for a straight rod) down to 0.4 of it and back up to 0.7.
    let p = l.problem.curve.points();
    let len = (p[last] - p[0]).norm();
    drive(l, model, 40, move |_, t, _| {
        let gap = if t < 0.5 {
            len * (1.0 - 1.2 * t)
        } else {
            len * (0.4 + 0.6 * (t - 0.5))
        };
        let turn = twist * (2.0 * t).min(1.0);
        let mut c = Constraints::new();
        c.set(0, Dof::X, 0.0);
        c.set(0, Dof::Y, 0.0);
        c.set(0, Dof::Theta, -turn);
        c.set(last, Dof::X, gap);
        c.set(last, Dof::Y, 0.0);
        c.set(last, Dof::Theta, turn);
        c
    })
}

/// Figure 6: knots pulled. Without the nonlinearity correction the bent
/// segments keep their chords and the rod grows markedly; with it the rod
/// keeps its length.
#[test]
fn fig6_knots_pulled_corotational_grows_nonlinear_keeps_length() {
    let (scene, l) = open("fig6.json");
    assert_eq!(scene.model, "nonlinear");
    let len = l.problem.curve.length();
    let mut growth = Vec::new();
    for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
        let (solver, st) = knot_and_pull(&l, model, 19, TAU);
        growth.push(solver.rod_length(&st) / len - 1.0);
    }
    assert!(
        growth[0].abs() < 0.01,
        "nonlinear: the rod's length changed by {:.2}%",
        100.0 * growth[0]
    );
    assert!(
        growth[1] > 0.03,
        "corotational: the rod grew only {:.2}%",
        100.0 * growth[1]
    );
}

/// Corner angles of the rest polyline (turns above 45 degrees) and the
/// change of each in a deformed state.
fn corner_changes(rest: &[Point], st: &[Point], closed: bool) -> Vec<f64> {
    let t0 = turning(rest, closed);
    let t1 = turning(st, closed);
    t0.iter()
        .zip(&t1)
        .filter(|(a, _)| a.abs() > PI / 4.0)
        .map(|(a, b)| (b - a).abs())
        .collect()
}

/// Figure 7: a non-smooth (crenellated) curve, knotted and pulled as in
/// figure 6. Without the correction the bent segments keep their chords and
/// the rod grows markedly (more than 1 %, and more than ten times as much as
/// with it); with the correction it keeps its length within 0.5 %. Every
/// corner is a vertex held as a rigid joint by both models.
#[test]
fn fig7_non_smooth_curve_with_and_without_the_correction() {
    let (_, l) = open("fig7.json");
    let rest: Vec<Point> = l.problem.curve.points().to_vec();
    let n = rest.len();
    assert_eq!(
        corner_changes(&rest, &rest, false).len(),
        16,
        "the crenellation's 16 corners"
    );
    let len = l.problem.curve.length();
    let mut growth = Vec::new();
    for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
        let (solver, st) = knot_and_pull(&l, model, n - 1, TAU);
        growth.push(solver.rod_length(&st) / len - 1.0);
    }
    assert!(
        growth[0].abs() < 0.005,
        "nonlinear: the rod's length changed by {:.2}%",
        100.0 * growth[0]
    );
    assert!(
        growth[1] > 0.01,
        "corotational: the rod grew only {:.2}%",
        100.0 * growth[1]
    );
    assert!(growth[1] > 10.0 * growth[0].abs(), "growth {growth:?}");
}

/// Figure 8: a closed star, its bottom inner corner clamped, its top tip
/// dragged up and aside: the shape deforms, its ten corners keep their
/// angles (within 8 degrees, measured on the chords) and the perimeter its
/// length.
#[test]
fn fig8_a_closed_non_smooth_shape_keeps_its_corners() {
    let (_, l) = open("fig8.json");
    let rest: Vec<Point> = l.problem.curve.points().to_vec();
    let len = l.problem.curve.length();
    // Vertex 0 is the top tip (rotation pi/2); drag it up and to the side.
    let start = rest[0];
    let target = start + flexcurve::model::Vector::new(5.0, 6.0);
    let (solver, st) = drive(&l, ModelKind::Nonlinear, 10, |_, t, base| {
        with_position(base, 0, start + (target - start) * t)
    });
    assert_eq!(st.point(0), target);
    let moved = (0..80)
        .map(|i| (st.point(i) - rest[i]).norm())
        .fold(0.0, f64::max);
    assert!(moved > 7.5, "moved {moved}");
    let ch = corner_changes(&rest, &st.points(), true);
    assert_eq!(ch.len(), 10, "five tips and five inner corners");
    let worst = ch.iter().fold(0.0f64, |m, c| m.max(*c));
    assert!(
        worst < 8f64.to_radians(),
        "corners kept: worst change {worst} rad"
    );
    let rod = solver.rod_length(&st);
    assert!((rod - len).abs() < 0.01 * len, "perimeter {rod} of {len}");
}

/// Figure 10: an arc with its first vertex pinned and the free end dragged
/// horizontally away: the arc opens without shrinking (as-rigid-as-possible
/// editing shrinks it severely here); the polyline's length is kept.
#[test]
fn fig10_an_arc_dragged_horizontally_keeps_its_length() {
    let (_, l) = open("fig10.json");
    let rest: Vec<Point> = l.problem.curve.points().to_vec();
    let len = l.problem.curve.length();
    let start = rest[30];
    let (solver, st) = drive(&l, ModelKind::Nonlinear, 20, |_, t, base| {
        with_position(
            base,
            30,
            start + flexcurve::model::Vector::new(5.0 * t, 0.0),
        )
    });
    assert_eq!(st.point(30).y, start.y, "dragged horizontally");
    assert_eq!(st.point(0), rest[0], "the pinned vertex stays");
    let poly = st.length(false);
    let rod = solver.rod_length(&st);
    assert!(
        (poly - len).abs() < 0.005 * len,
        "polyline length {poly} of {len}"
    );
    assert!((rod - len).abs() < 0.005 * len, "rod length {rod} of {len}");
    let chord0 = (rest[30] - rest[0]).norm();
    let chord1 = (st.point(30) - st.point(0)).norm();
    assert!(
        chord1 > chord0 + 4.9,
        "the arc opened: chord {chord0} -> {chord1}"
    );
}

/// Figure 3's rod after its loops (as the editor leaves it at 100x30), its
/// tip's rotation then set 15 degrees further: the path of that rotation has
/// a limit point (a snap). Newton from the last equilibrium before it had
/// found nothing within its budget on any sub-step, down to 1e-6 of the
/// turn; given longer on such tiny sub-steps, it lands on a stable
/// equilibrium past the snap, with the rod's length kept.
#[test]
fn fig3_loop_turns_past_a_snap() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fig3_loop_turned.json");
    let (_, loaded) = Scene::open(&path).unwrap_or_else(|e| panic!("{e}"));
    let p = &loaded.problem;
    let mut solver = Solver::new(&p.curve, &p.material, p.model).unwrap();
    let eq = solver
        .solve(Step { from: &loaded.state, from_loads: &p.loads, constraints: &p.constraints, loads: &p.loads })
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(eq.state.theta(119), p.constraints.get(119, Dof::Theta).unwrap());
    let len = p.curve.length();
    assert!((solver.rod_length(&eq.state) - len).abs() < 0.01 * len);
    assert_eq!(solver.negative_eigenvalues(&eq.state, &p.constraints), Ok(0));
}
