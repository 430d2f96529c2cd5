//! Robustness of the equilibrium search: huge drags in one step, loops,
//! buckling into the stable branch, free rigid motions, exact constraints,
//! failures as values, ill-conditioned long chains, snap-through.

mod support;

use flexcurve::model::{Constraints, Curve, Dof, Load, Material, ModelError, ModelKind, Point, State, Vector};
use flexcurve::solver::{SolveError, Solver, SolverOptions, Step};
use std::f64::consts::TAU;
use support::{apart, clamp, pinned_column, straight, sway};

fn step<'a>(from: &'a State, constraints: &'a Constraints) -> Step<'a> {
    Step { from, from_loads: &[], constraints, loads: &[] }
}

fn max_residual_free(solver: &mut Solver, st: &State, cons: &Constraints) -> f64 {
    let g = solver.internal_forces(st.as_slice());
    g.iter()
        .enumerate()
        .filter(|(i, _)| !cons.is_set(i / 3, [Dof::X, Dof::Y, Dof::Theta][i % 3]))
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max)
}

/// The free end of a straight clamped 100-vertex curve moved by the curve's
/// full length in ONE solve converges, to the same equilibrium as the same
/// drag made in 50 small steps; constraints hold exactly.
#[test]
fn full_length_drag_in_one_step_converges() {
    let n = 100;
    let curve = straight(n, 1.0);
    let len = curve.length();
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    let target = Point::new(len * 0.3, len * 0.9);
    cons.set(n - 1, Dof::X, target.x);
    cons.set(n - 1, Dof::Y, target.y);
    let rest = State::rest(&curve);
    let one = solver.solve(step(&rest, &cons)).expect("one-step drag converges");
    assert!(one.report.converged);
    assert_eq!(one.state.point(n - 1), target, "prescribed position must hold exactly");
    assert_eq!(one.state.point(0), Point::new(0.0, 0.0));
    assert_eq!(one.state.theta(0), 0.0);
    assert!(max_residual_free(&mut solver, &one.state, &cons) < 1e-8);

    let mut st = rest.clone();
    let start = Point::new(len, 0.0);
    for k in 1..=50 {
        let t = k as f64 / 50.0;
        let mut c = Constraints::new();
        clamp(&mut c, &curve, 0);
        c.set(n - 1, Dof::X, start.x + t * (target.x - start.x));
        c.set(n - 1, Dof::Y, start.y + t * (target.y - start.y));
        st = solver.solve(step(&st, &c)).expect("small steps converge").state;
    }
    let diff = apart(&st, &one.state);
    assert!(diff < 1e-6 * len, "one-step and incremental drags differ by {diff}");
    // a stable equilibrium, and the rod kept its length
    assert_eq!(solver.negative_eigenvalues(&one.state, &cons), Ok(0));
    assert!((solver.rod_length(&one.state) - len).abs() < 1e-2 * len);
}

/// Pushing the free end of a straight clamped curve toward its clamp buckles
/// it sideways (Euler): it never shortens like a spring, and the result is a
/// minimum of the energy, not the straight saddle.
#[test]
fn pushing_toward_the_clamp_buckles_sideways() {
    let n = 41;
    let curve = straight(n, 0.25);
    let len = curve.length();
    // A slender rod (EA / EI = 100 per unit length squared): buckling needs
    // an axial strain of P_cr / EA = 0.2%, so a spring-like shortening of 20%
    // would show plainly.
    let mat = Material { a: 100.0, ..Material::default() };
    for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
        let mut solver = Solver::new(&curve, &mat, model).unwrap();
        let mut cons = Constraints::new();
        clamp(&mut cons, &curve, 0);
        cons.set(n - 1, Dof::X, 0.8 * len);
        cons.set(n - 1, Dof::Y, 0.0);
        let rest = State::rest(&curve);
        let eq = solver.solve(step(&rest, &cons)).expect("buckling converges");
        let sway = sway(&eq.state);
        assert!(sway > 0.2 * len, "{model:?}: the column must buckle sideways (max |y| = {sway})");
        assert!((solver.rod_length(&eq.state) - len).abs() < 0.01 * len, "{model:?}: length must be kept");
        assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "{model:?}: stable equilibrium");
        assert!(eq.report.escapes >= 1, "the straight compressed state is a saddle that must be left");
    }
}

/// The same push, larger and in one move (a third of a 120-vertex rod): the
/// linear predictor lands exactly on the straight compressed state, a saddle
/// that a stable predictor says nothing about; the solver still finds the
/// buckled minimum.
#[test]
fn a_third_of_the_length_in_one_push_buckles() {
    let n = 120;
    let curve = straight(n, 0.25);
    let len = curve.length();
    let mat = Material { a: 100.0, ..Material::default() };
    let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::X, len * 2.0 / 3.0);
    cons.set(n - 1, Dof::Y, 0.0);
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("one push converges");
    let sway = sway(&eq.state);
    assert!(sway > 0.2 * len, "max |y| = {sway}");
    assert!((solver.rod_length(&eq.state) - len).abs() < 0.01 * len);
    assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0));
}

/// Both ends clamped at full length, one end twisted by a full turn: past a
/// limit point the rod throws a loop (a snap); the solve takes the stable
/// equilibrium beyond it instead of stalling.
#[test]
fn a_full_twist_between_two_clamps_throws_a_loop() {
    let n = 40;
    let curve = straight(n, 5.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    clamp(&mut cons, &curve, n - 1);
    cons.set(n - 1, Dof::Theta, TAU);
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("the twist converges");
    assert_eq!(eq.state.theta(n - 1), TAU);
    assert!(max_residual_free(&mut solver, &eq.state, &cons) < 1e-8);
    assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0));
    // the rod left its straight line: it looped out of it
    let sway = sway(&eq.state);
    assert!(sway > 1.0, "max |y| = {sway}");
}

/// A prescribed rotation of 4 pi at the free end of a clamped curve whose end
/// is also dragged in a circle ties loops (the paper's figure 3): every step
/// converges and the rotation passes 2 pi without a jump.
#[test]
fn twisting_and_circular_drags_tie_loops() {
    let n = 120;
    let curve = straight(n, 0.25);
    let len = curve.length();
    let mat = Material { a: 100.0, ..Material::default() };
    let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
    let mut st = State::rest(&curve);
    let steps = 64;
    for k in 1..=steps {
        let t = k as f64 / steps as f64;
        let mut c = Constraints::new();
        clamp(&mut c, &curve, 0);
        let ang = TAU * t;
        let centre = Point::new(0.45 * len, 0.0);
        let r = 0.15 * len;
        c.set(n - 1, Dof::X, centre.x + r * ang.cos());
        c.set(n - 1, Dof::Y, centre.y + r * ang.sin());
        c.set(n - 1, Dof::Theta, 2.0 * TAU * t);
        st = solver.solve(step(&st, &c)).unwrap_or_else(|e| panic!("step {k}: {e}")).state;
        assert!(max_residual_free(&mut solver, &st, &c) < 1e-7);
    }
    assert_eq!(st.theta(n - 1), 2.0 * TAU);
    eprintln!("loops: rod length {} of {len}", solver.rod_length(&st));
    assert!((solver.rod_length(&st) - len).abs() < 0.01 * len);
}

/// Knots pulled tight (the paper's figure 6): the co-rotational model without
/// the correction lets the bent segments' rods grow, the nonlinear one keeps
/// the rod's length.
#[test]
fn nonlinear_keeps_the_length_of_a_knotted_curve_corotational_does_not() {
    let n = 20;
    let curve = straight(n, 1.5);
    let len = curve.length();
    let mut growth = Vec::new();
    let mat = Material { a: 100.0, ..Material::default() };
    for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
        let mut solver = Solver::new(&curve, &mat, model).unwrap();
        let mut st = State::rest(&curve);
        // twist both ends by a full turn each while bringing them together,
        // then pull them apart again
        for k in 1..=40 {
            let t = k as f64 / 40.0;
            let gap = if t < 0.5 { len * (1.0 - 1.2 * t) } else { len * (0.4 + 0.6 * (t - 0.5)) };
            let mut c = Constraints::new();
            c.set(0, Dof::X, 0.0);
            c.set(0, Dof::Y, 0.0);
            c.set(0, Dof::Theta, -TAU * t.min(0.5) * 2.0);
            c.set(n - 1, Dof::X, gap);
            c.set(n - 1, Dof::Y, 0.0);
            c.set(n - 1, Dof::Theta, TAU * t.min(0.5) * 2.0);
            st = solver.solve(step(&st, &c)).unwrap_or_else(|e| panic!("{model:?} step {k}: {e}")).state;
        }
        growth.push(solver.rod_length(&st) / len - 1.0);
    }
    eprintln!("rod length growth {growth:?}");
    assert!(growth[0].abs() < 0.01, "nonlinear rod length changed by {:.2}%", 100.0 * growth[0]);
    assert!(growth[1] > 0.03, "corotational rod should grow markedly, grew {:.2}%", 100.0 * growth[1]);
}

/// Only the dragged vertex held: the rotation about it is free. The solve
/// still succeeds, stays where the curve was, and the curve moves rigidly.
#[test]
fn free_rigid_motions_do_not_fail() {
    for closed in [false, true] {
        let pts: Vec<Point> = if closed {
            (0..12).map(|i| Point::new((i as f64 * TAU / 12.0).cos(), (i as f64 * TAU / 12.0).sin())).collect()
        } else {
            (0..12).map(|i| Point::new(i as f64, 0.0)).collect()
        };
        let curve = Curve::new(pts, closed).unwrap();
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        let rest = State::rest(&curve);
        let mut c = Constraints::new();
        let p = curve.points()[5];
        c.set(5, Dof::X, p.x + 3.0);
        c.set(5, Dof::Y, p.y - 1.0);
        let eq = solver.solve(step(&rest, &c)).expect("free rotation must not fail");
        for i in 0..12 {
            let moved = curve.points()[i] + Vector::new(3.0, -1.0);
            assert!((eq.state.point(i) - moved).norm() < 1e-9, "closed={closed}: vertex {i} should translate rigidly");
            assert!(eq.state.theta(i).abs() < 1e-9);
        }
        // no constraint at all: nothing moves, nothing fails
        let none = Constraints::new();
        let eq = solver.solve(step(&rest, &none)).expect("unconstrained rest state is an equilibrium");
        assert_eq!(eq.state, rest);
    }
}

/// Loads that push along a free rigid motion have no equilibrium: refused
/// with a reason, not a NaN.
#[test]
fn unbalanced_loads_are_refused() {
    let curve = straight(5, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let rest = State::rest(&curve);
    let cons = Constraints::new();
    let loads = [Load { vertex: 4, force: Vector::new(1.0, 0.0), moment: 0.0 }];
    let err = solver.solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &loads }).unwrap_err();
    assert_eq!(err, SolveError::Unbalanced { motion: "translation" });
    assert!(err.to_string().contains("free rigid translation"));
}

/// Failures are values: invalid input is named, a solve that cannot converge
/// says so with its iterations and residual, and never yields NaN.
#[test]
fn failures_are_values() {
    let curve = straight(10, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let rest = State::rest(&curve);
    let mut c = Constraints::new();
    c.set(20, Dof::X, 1.0);
    assert!(matches!(
        solver.solve(step(&rest, &c)),
        Err(SolveError::Invalid(ModelError::VertexOutOfRange { vertex: 20, .. }))
    ));
    let mut c = Constraints::new();
    c.set(3, Dof::Y, f64::NAN);
    assert!(matches!(solver.solve(step(&rest, &c)), Err(SolveError::Invalid(ModelError::NonFinite { .. }))));

    // two neighbours held at one point: the segment between them would
    // shrink to nothing (found by a newcomer: the solve "converged" on a
    // state that no later solve accepts); not two vertices apart, and on
    // a closed curve the last and the first are neighbours too
    let mut c = Constraints::new();
    for v in [3, 4] {
        c.set(v, Dof::X, 2.5);
        c.set(v, Dof::Y, 0.0);
    }
    assert!(matches!(solver.solve(step(&rest, &c)), Err(SolveError::Invalid(ModelError::CoincidentConstraints { from: 3, to: 4 }))));
    c.remove(4, Dof::X);
    c.set(5, Dof::X, 2.5);
    c.set(5, Dof::Y, 0.0);
    assert!(solver.solve(step(&rest, &c)).is_ok(), "vertices 3 and 5 are not joined");
    let ring = Curve::new((0..6).map(|i| Point::new((i as f64).cos(), (i as f64).sin())).collect(), true).unwrap();
    let mut c = Constraints::new();
    for v in [0, 5] {
        c.set(v, Dof::X, 1.0);
        c.set(v, Dof::Y, 1.0);
    }
    let mut on_ring = Solver::new(&ring, &Material::default(), ModelKind::Nonlinear).unwrap();
    assert!(matches!(on_ring.solve(step(&State::rest(&ring), &c)), Err(SolveError::Invalid(ModelError::CoincidentConstraints { from: 0, to: 5 }))));

    solver.options = SolverOptions { max_iterations: 1, max_substeps: 3, ..SolverOptions::default() };
    let mut c = Constraints::new();
    clamp(&mut c, &curve, 0);
    c.set(9, Dof::X, -5.0);
    c.set(9, Dof::Y, 7.0);
    match solver.solve(step(&rest, &c)) {
        Err(SolveError::NotConverged { iterations, .. }) => assert!(iterations >= 1),
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

/// A long, badly conditioned chain (EA = 100, EI = 1, 10,000 vertices;
/// condition number near 1e17): the solve converges on the true residual,
/// down to the floor that the resolution of the stored coordinates allows,
/// and its answer agrees with the same rod solved on a 10x coarser chain
/// (the discretisation error of the coarse chain bounds the difference),
/// in a few iterations: the predictor's rotations follow its chords (a
/// linear predictor's are off by about slope^3 / 3, which against the
/// bending stiffness of short segments made the predicted state's tangent
/// indefinite; it took 71 iterations at 10,000 vertices).
/// (100,000 vertices of this rod, segments a thousandth of its thickness,
/// take about 90 iterations and reach a relative residual near 1e-3 only:
/// see the issue notes.)
#[test]
fn long_chain_converges_on_the_true_residual() {
    let len = 100.0;
    let mat = Material { e: 1.0, g: 1.0, a: 100.0, i: 1.0, theory: flexcurve::model::Theory::EulerBernoulli };
    let mut profiles = Vec::new();
    for n in [1_001, 10_001] {
        let curve = straight(n, len / (n - 1) as f64);
        let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let mut c = Constraints::new();
        clamp(&mut c, &curve, 0);
        clamp(&mut c, &curve, n - 1);
        let mid = n / 2;
        c.set(mid, Dof::Y, 2.0);
        let rest = State::rest(&curve);
        let eq = solver.solve(step(&rest, &c)).unwrap_or_else(|e| panic!("{n} vertices: {e}"));
        assert!(eq.report.iterations <= 12, "{n} vertices: {} iterations", eq.report.iterations);
        assert_eq!(eq.state.point(mid).y, 2.0);
        let g = solver.internal_forces(eq.state.as_slice());
        let reaction = g[3 * mid + 1].abs();
        assert!(reaction > 1e-3, "the drag needs a force");
        assert!(eq.report.residual < 1e-5 * reaction, "{n}: residual {} vs reaction {reaction}", eq.report.residual);
        // symmetric problem, symmetric answer
        let quarter = (n - 1) / 4;
        let (a, b) = (eq.state.point(quarter).y, eq.state.point(n - 1 - quarter).y);
        assert!((a - b).abs() < 1e-9, "{n}: {a} vs {b}");
        profiles.push(((1..8).map(|k| eq.state.point(k * (n - 1) / 8).y).collect::<Vec<_>>(), reaction));
    }
    let (coarse, fine) = (&profiles[0], &profiles[1]);
    for (a, b) in coarse.0.iter().zip(&fine.0) {
        assert!((a - b).abs() < 1e-3, "profiles differ: {a} vs {b}");
    }
    assert!((coarse.1 - fine.1).abs() < 1e-3 * fine.1, "reactions differ: {} vs {}", coarse.1, fine.1);
}

/// Snap-through of a shallow arch under a central dead load larger than its
/// limit load (Williams' toggle; Crisfield 1981): there is no nearby
/// equilibrium, the solver passes the limit point and lands on the inverted,
/// stable branch.
#[test]
fn shallow_arch_snaps_through_past_its_limit_point() {
    let n = 41;
    let span = 10.0;
    let rise = 0.5;
    let pts: Vec<Point> = (0..n)
        .map(|i| {
            let x = span * i as f64 / (n - 1) as f64;
            Point::new(x, rise * (std::f64::consts::PI * x / span).sin())
        })
        .collect();
    let curve = Curve::new(pts, false).unwrap();
    let mat = Material { e: 1.0, g: 1.0, a: 50.0, i: 0.05, theory: flexcurve::model::Theory::EulerBernoulli };
    let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
    let mut c = Constraints::new();
    for v in [0, n - 1] {
        let p = curve.points()[v];
        c.set(v, Dof::X, p.x);
        c.set(v, Dof::Y, p.y);
    }
    let rest = State::rest(&curve);
    let loads = [Load { vertex: n / 2, force: Vector::new(0.0, -0.2), moment: 0.0 }];
    let eq = solver
        .solve(Step { from: &rest, from_loads: &[], constraints: &c, loads: &loads })
        .expect("snap-through converges");
    assert!(eq.state.point(n / 2).y < -0.5 * rise, "apex at {} should be inverted", eq.state.point(n / 2).y);
    assert_eq!(solver.negative_eigenvalues(&eq.state, &c), Ok(0));
    let g = solver.internal_forces(eq.state.as_slice());
    assert!((g[3 * (n / 2) + 1] + 0.2).abs() < 1e-8, "equilibrium with the load");
}

/// A raised cancel flag stops a solve at its next iteration with
/// `Cancelled`; with the flag lowered the same solve succeeds.
#[test]
fn a_raised_cancel_flag_stops_the_solve() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let curve = straight(50, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let flag = Arc::new(AtomicBool::new(true));
    solver.set_cancel(Some(flag.clone()));
    let mut c = Constraints::new();
    clamp(&mut c, &curve, 0);
    c.set(49, Dof::Y, 20.0);
    let rest = State::rest(&curve);
    assert_eq!(solver.solve(step(&rest, &c)), Err(SolveError::Cancelled));
    flag.store(false, Ordering::Relaxed);
    let eq = solver.solve(step(&rest, &c)).expect("converges once the flag is down");
    assert_eq!(eq.state.point(49).y, 20.0);
}

/// Cantilevers of 10,000 and 100,000 unit segments (slenderness L /
/// sqrt(I/A) up to 170,000) under a tip load that deflects them by a
/// thousandth of their length: linear beam theory (v = P L^3 / 3EI,
/// rotation P L^2 / 2EI, the cubic along the span), whose geometric
/// nonlinearity is of relative order (P L^2 / EI)^2 / 3 = 3e-6 here. In
/// absolute coordinates the free tip's stiffness, 3EI/L^3 = 3e-15 against
/// entries of order 10 in the tangent, is lost to cancellation by any
/// elimination (a plain one from the clamp was off by a third already at
/// 10,000); the solver's chain coordinates keep it. At 100,000 the load,
/// 3e-13, is only thirty times the residual floor (16 eps EA = 1e-14), which
/// bounds the agreement there to 2e-4.
#[test]
fn long_cantilevers_under_a_tip_load_match_beam_theory() {
    for (n, tol) in [(10_001, 2e-5), (100_001, 2e-4)] {
        let len = (n - 1) as f64;
        let curve = straight(n, 1.0);
        let mat = Material::default();
        let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let mut c = Constraints::new();
        clamp(&mut c, &curve, 0);
        let v_ref = len / 1000.0;
        let p = 3.0 * mat.e * mat.i * v_ref / len.powi(3);
        let loads = [Load { vertex: n - 1, force: Vector::new(0.0, p), moment: 0.0 }];
        let rest = State::rest(&curve);
        let eq = solver
            .solve(Step { from: &rest, from_loads: &[], constraints: &c, loads: &loads })
            .unwrap_or_else(|e| panic!("{n}: {e}"));
        let v = eq.state.point(n - 1).y;
        assert!((v - v_ref).abs() < tol * v_ref, "{n}: tip deflection {v} vs {v_ref}");
        let t = eq.state.theta(n - 1);
        let t_ref = p * len * len / (2.0 * mat.e * mat.i);
        assert!((t - t_ref).abs() < tol * t_ref, "{n}: tip rotation {t} vs {t_ref}");
        for k in 1..8 {
            let i = k * (n - 1) / 8;
            let x = i as f64;
            let w = p * x * x * (3.0 * len - x) / (6.0 * mat.e * mat.i);
            assert!((eq.state.point(i).y - w).abs() < tol * v_ref, "{n}: vertex {i}: {} vs {w}", eq.state.point(i).y);
        }
    }
}

/// The tips of the same cantilevers dragged sideways by half a unit (y
/// prescribed, x free to slide): linear beam theory gives the cubic w = v
/// x^2 (3L - x) / 2L^3. The pin is joined to the chain by a Lagrange
/// multiplier; the step that does it is refined once against the
/// cancellation of the free and constrained responses.
#[test]
fn long_cantilevers_dragged_at_the_tip_bend_into_the_cubic() {
    for n in [10_001, 100_001] {
        let len = (n - 1) as f64;
        let curve = straight(n, 1.0);
        let mat = Material::default();
        let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let mut c = Constraints::new();
        clamp(&mut c, &curve, 0);
        let v = 0.5;
        c.set(n - 1, Dof::Y, v);
        let rest = State::rest(&curve);
        let eq = solver.solve(step(&rest, &c)).unwrap_or_else(|e| panic!("{n}: {e}"));
        for k in 1..8 {
            let i = k * (n - 1) / 8;
            let x = i as f64;
            let w = v * x * x * (3.0 * len - x) / (2.0 * len.powi(3));
            assert!((eq.state.point(i).y - w).abs() < 1e-6 * v, "{n}: vertex {i}: {} vs {w}", eq.state.point(i).y);
        }
        if n == 10_001 {
            // The end force, 1.5e-12 here, is a hundred times the solver's
            // absolute residual floor (16 eps EA = 1e-14): it matches to that.
            let g = solver.internal_forces(eq.state.as_slice());
            let f_ref = 3.0 * mat.e * mat.i * v / len.powi(3);
            assert!((g[3 * (n - 1) + 1] - f_ref).abs() < 1e-2 * f_ref, "end force {} vs {f_ref}", g[3 * (n - 1) + 1]);
        }
    }
}

/// A moment far beyond anything the rod can follow (it would roll the rod
/// into millions of turns) fails as a value that says how far the loads were
/// followed, never with a NaN in its message.
#[test]
fn an_unreachable_load_says_how_far_it_got() {
    let n = 20;
    let curve = straight(n, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut c = Constraints::new();
    clamp(&mut c, &curve, 0);
    let rest = State::rest(&curve);
    let loads = [Load { vertex: n - 1, force: Vector::zeros(), moment: 99_999_999.0 }];
    let err = solver.solve(Step { from: &rest, from_loads: &[], constraints: &c, loads: &loads }).unwrap_err();
    match err {
        SolveError::Unreached { what, reached, .. } => {
            assert_eq!(what, "loads");
            assert!((0.0..1.0).contains(&reached), "reached {reached}");
        }
        other => panic!("expected Unreached, got {other:?}"),
    }
    let text = err.to_string();
    assert!(text.starts_with("could not follow the loads past ") && text.contains("%") && !text.contains("NaN"), "{text}");
}

/// The same 100,000-segment cantilever clamped at its last vertex instead
/// of its first, loaded at vertex 0: the same answer (linear beam theory).
/// The chain coordinates run from vertex 0 either way, so here the pinned
/// far end is a constraint row with a compliance of L^3 / 3EI; a scaling of
/// the dense system that made it look singular once sent this case to the
/// absolute factorisation, which reported a tip deflection of 5 for 100.
#[test]
fn a_long_cantilever_clamped_at_its_last_vertex_matches_beam_theory() {
    let n = 100_001;
    let len = (n - 1) as f64;
    let curve = straight(n, 1.0);
    let mat = Material::default();
    let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
    let mut c = Constraints::new();
    clamp(&mut c, &curve, n - 1);
    let v_ref = len / 1000.0;
    let p = 3.0 * mat.e * mat.i * v_ref / len.powi(3);
    let loads = [Load { vertex: 0, force: Vector::new(0.0, p), moment: 0.0 }];
    let rest = State::rest(&curve);
    let eq = solver
        .solve(Step { from: &rest, from_loads: &[], constraints: &c, loads: &loads })
        .unwrap_or_else(|e| panic!("{e}"));
    let v = eq.state.point(0).y;
    assert!((v - v_ref).abs() < 2e-4 * v_ref, "tip deflection {v} vs {v_ref}");
    assert_eq!(eq.report.escapes, 0, "no saddle on the way");
}

/// A model switch starts a solve from another model's equilibrium, which
/// can be far from one of this model (the linear model's answer to a full
/// twist stretches the rod several times over) with nothing to split into
/// sub-steps: Newton still gets there, and the nonlinear rod keeps its length.
#[test]
fn a_solve_from_another_models_equilibrium_converges() {
    let n = 40;
    let curve = straight(n, 5.0);
    let mat = Material::default();
    let mut c = Constraints::new();
    clamp(&mut c, &curve, 0);
    c.set(n - 1, Dof::Theta, TAU);
    let rest = State::rest(&curve);
    let mut nonlinear = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
    let twisted = nonlinear.solve(step(&rest, &c)).unwrap().state;
    let mut linear = Solver::new(&curve, &mat, ModelKind::Linear).unwrap();
    let lin = linear.solve(step(&twisted, &c)).unwrap().state;
    let len = 5.0 * (n - 1) as f64;
    assert!(nonlinear.rod_length(&lin) > 1.5 * len, "the linear state is far from the nonlinear rod");
    let back = nonlinear.solve(step(&lin, &c)).unwrap_or_else(|e| panic!("{e}"));
    assert!((nonlinear.rod_length(&back.state) - len).abs() < 0.01 * len);
    assert_eq!(nonlinear.negative_eigenvalues(&back.state, &c), Ok(0));
}

/// The inertia query (the chain solve's count) against nalgebra's dense
/// eigenvalues of the tangent restricted to the free dofs: a clamped rod
/// held straight and compressed by a prescribed end position has more and
/// more negative eigenvalues (its buckling modes) as the compression grows;
/// and a circle pinned at one vertex and squeezed at the opposite one.
#[test]
fn inertia_query_counts_like_dense_eigenvalues() {
    let state_of = |pts: &[Point], thetas: &[f64]| -> State {
        State::from_vec(pts.iter().zip(thetas).flat_map(|(p, &t)| [p.x, p.y, t]).collect()).unwrap()
    };
    let dense_count = |solver: &mut Solver, st: &State, cons: &Constraints| -> usize {
        let k = solver.tangent(st.as_slice());
        let n = k.n();
        let free: Vec<usize> = (0..3 * n).filter(|&i| !cons.is_set(i / 3, [Dof::X, Dof::Y, Dof::Theta][i % 3])).collect();
        let entry = |i: usize, j: usize| -> f64 {
            let (a, b) = (i / 3, j / 3);
            let block = if a == b {
                k.diag[a]
            } else if a == b + 1 {
                k.lower[b]
            } else if b == a + 1 {
                k.lower[a].transpose()
            } else if let Some(c) = k.corner.filter(|_| a == n - 1 && b == 0) {
                c
            } else if let Some(c) = k.corner.filter(|_| a == 0 && b == n - 1) {
                c.transpose()
            } else {
                return 0.0;
            };
            block[(i % 3, j % 3)]
        };
        let m = nalgebra::DMatrix::from_fn(free.len(), free.len(), |r, c| entry(free[r], free[c]));
        m.symmetric_eigen().eigenvalues.iter().filter(|&&l| l < 0.0).count()
    };
    // open: compressed straight rods
    let n = 40;
    let curve = straight(n, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut counts = Vec::new();
    for squeeze in [0.0, 0.002, 0.01, 0.04, 0.1] {
        let pts: Vec<Point> = (0..n).map(|i| Point::new(i as f64 * (1.0 - squeeze), 0.0)).collect();
        let st = state_of(&pts, &vec![0.0; n]);
        let mut cons = Constraints::new();
        clamp(&mut cons, &curve, 0);
        cons.set(n - 1, Dof::X, pts[n - 1].x);
        cons.set(n - 1, Dof::Y, 0.0);
        let dense = dense_count(&mut solver, &st, &cons);
        assert_eq!(solver.negative_eigenvalues(&st, &cons), Ok(dense), "squeeze {squeeze}");
        counts.push(dense);
    }
    assert!(counts[0] == 0 && counts.windows(2).all(|w| w[0] <= w[1]) && counts[4] >= 3, "counts {counts:?}");
    // closed: a circle squeezed across
    let m = 32;
    let r = m as f64 / TAU;
    let pts: Vec<Point> = (0..m).map(|i| Point::new(r * (i as f64 / m as f64 * TAU).cos(), r * (i as f64 / m as f64 * TAU).sin())).collect();
    let circle = Curve::new(pts.clone(), true).unwrap();
    let mut solver = Solver::new(&circle, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut circle_counts = Vec::new();
    for squeeze in [0.0, 0.05, 0.2] {
        let st_pts: Vec<Point> = pts.iter().map(|p| Point::new(p.x * (1.0 - squeeze), p.y)).collect();
        let thetas = vec![0.0; m];
        let st = state_of(&st_pts, &thetas);
        let mut cons = Constraints::new();
        cons.set(0, Dof::X, st_pts[0].x);
        cons.set(0, Dof::Y, st_pts[0].y);
        cons.set(0, Dof::Theta, 0.0);
        cons.set(m / 2, Dof::X, st_pts[m / 2].x);
        cons.set(m / 2, Dof::Y, st_pts[m / 2].y);
        let dense = dense_count(&mut solver, &st, &cons);
        assert_eq!(solver.negative_eigenvalues(&st, &cons), Ok(dense), "circle squeeze {squeeze}");
        circle_counts.push(dense);
    }
    assert!(circle_counts[0] == 0 && circle_counts[2] > 0, "circle counts {circle_counts:?}");
}

/// A clamped rod held compressed and slightly bent, its far end pinned: the
/// solver, its configuration, the mask, the chain tangent and the residual
/// (zero on fixed dofs).
fn compressed_rod() -> (Solver, State, Constraints, Vec<bool>, flexcurve::solver::chain::ChainTangent, Vec<f64>) {
    let n = 60;
    let curve = straight(n, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let q: Vec<f64> = (0..n)
        .flat_map(|i| {
            let x = i as f64 / (n - 1) as f64;
            [i as f64 * 0.9, 0.3 * (std::f64::consts::PI * x).sin() * (1.0 - x), 0.02 * (7.0 * x).sin()]
        })
        .collect();
    let st = State::from_vec(q.clone()).unwrap();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::X, st.point(n - 1).x);
    cons.set(n - 1, Dof::Y, st.point(n - 1).y);
    let fixed: Vec<bool> = (0..3 * n).map(|i| cons.is_set(i / 3, [Dof::X, Dof::Y, Dof::Theta][i % 3])).collect();
    let kc = solver.chain_tangent(&q);
    let mut r = solver.internal_forces(&q);
    for i in 0..3 * n {
        if fixed[i] {
            r[i] = 0.0;
        }
    }
    (solver, st, cons, fixed, kc, r)
}

/// `dq` leaves the fixed dofs where they are and descends: the directional
/// derivative `r . dq` is negative and agrees with central differences of
/// the energy at `st`.
fn assert_descends(solver: &Solver, st: &State, fixed: &[bool], r: &[f64], dq: &[f64]) {
    for i in 0..dq.len() {
        if fixed[i] {
            assert_eq!(dq[i], 0.0, "prescribed dof {i} moved");
        }
    }
    let q = st.as_slice();
    let slope: f64 = r.iter().zip(dq).map(|(a, b)| a * b).sum();
    let h = 1e-6 / dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let at = |t: f64| solver.strain_energy(&q.iter().zip(dq).map(|(a, b)| a + t * b).collect::<Vec<_>>());
    let fd = (at(h) - at(-h)) / (2.0 * h);
    assert!(slope < 0.0, "not a descent direction: slope {slope}");
    assert!((fd - slope).abs() <= 1e-4 * slope.abs(), "slope {slope} but the energy's is {fd}");
}

/// On an indefinite tangent (the compressed rod) the chain solve refuses
/// the plain Newton step, reporting the inertia, and its modified step is a
/// descent direction of the energy that leaves the prescribed dofs where
/// they are.
#[test]
fn modified_chain_step_descends_on_an_indefinite_tangent() {
    use flexcurve::solver::chain::ChainSolve;
    let (mut solver, st, cons, fixed, kc, r) = compressed_rod();
    let mut chain = ChainSolve::default();
    let mut dq = vec![0.0; r.len()];
    let negative = chain.step(&kc, &r, None, &fixed, &mut dq).expect("the chain solve applies");
    assert!(negative > 0, "the compressed rod's tangent must be indefinite");
    assert_eq!(solver.negative_eigenvalues(&st, &cons), Ok(negative));
    assert!(chain.step_modified(&kc, &r, &fixed, &mut dq), "a modified step exists");
    assert_descends(&solver, &st, &fixed, &r, &dq);
}

/// The same compressed rod: the shifted (Levenberg-Marquardt) chain step
/// refuses a zero shift (the tangent itself is indefinite), and with one
/// that makes it positive definite is a descent direction that leaves the
/// prescribed dofs where they are.
#[test]
fn shifted_chain_step_descends_on_an_indefinite_tangent() {
    use flexcurve::solver::chain::ChainSolve;
    let (solver, st, _, fixed, kc, r) = compressed_rod();
    let mut chain = ChainSolve::default();
    let mut dq = vec![0.0; r.len()];
    assert!(!chain.step_shifted(&kc, &r, &fixed, 0.0, &mut dq), "no shift: the tangent itself, indefinite");
    let mu = (-6..=0).map(|k| 10f64.powi(k)).find(|&mu| chain.step_shifted(&kc, &r, &fixed, mu, &mut dq)).expect("a shift makes it positive definite");
    assert!(mu > 0.0);
    assert_descends(&solver, &st, &fixed, &r, &dq);
}

/// The same compressed rod: after the chain solve has reported the
/// tangent indefinite, its direction of negative curvature leaves the
/// prescribed dofs where they are (the clamp exactly, the pinned end's
/// position to round-off: the combination cancels the constraint rows) and
/// the energy curves down along it, as its second central differences say
/// (an independent reference), by as much as the chain tangent predicts.
#[test]
fn the_chain_direction_of_negative_curvature_keeps_the_constraints() {
    use flexcurve::solver::chain::ChainSolve;
    let (mut solver, st, _, fixed, kc, r) = compressed_rod();
    let mut chain = ChainSolve::default();
    let mut dq = vec![0.0; r.len()];
    assert!(chain.step(&kc, &r, None, &fixed, &mut dq).is_some_and(|k| k > 0), "indefinite");
    let d = chain.negative_direction(&kc).expect("a direction of negative curvature");
    let top = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(top > 0.0 && top.is_finite());
    for i in 0..d.len() {
        if fixed[i] {
            assert!(d[i].abs() <= 1e-10 * top, "prescribed dof {i} moves by {:e} (largest {top:e})", d[i]);
        }
    }
    let d: Vec<f64> = d.iter().zip(&fixed).map(|(v, &f)| if f { 0.0 } else { v / top }).collect();
    let q = st.as_slice();
    let at = |t: f64| solver.strain_energy(&q.iter().zip(&d).map(|(a, b)| a + t * b).collect::<Vec<_>>());
    let h = 1e-4;
    let curvature = (at(h) + at(-h) - 2.0 * at(0.0)) / (h * h);
    let mut kd = vec![0.0; d.len()];
    solver.tangent(q).mul_vec(&d, &mut kd);
    let predicted: f64 = d.iter().zip(&kd).map(|(a, b)| a * b).sum();
    assert!(curvature < 0.0, "the energy must curve down along the direction: {curvature:e}");
    assert!((curvature - predicted).abs() <= 1e-3 * predicted.abs(), "curvature {curvature:e}, the tangent's {predicted:e}");
}

/// A reviewer's case (fuzzed): a 5-vertex rod whose tangent is indefinite
/// on the way, where the modified chain step fails and the plain
/// elimination's count (an over-count past a modified pivot) disagrees.
/// With the shifted chain step taken on short curves too, the solve
/// collapsed a segment to 4e-11 and reported success with a residual of
/// 8e4. The shifted step is for long curves only: the solve must not
/// report success unless it is an equilibrium.
#[test]
fn a_short_indefinite_drag_reports_no_false_equilibrium() {
    let pts = [(0.0, 0.0), (0.5488401762503142, 0.6172529073728891), (1.1109690963272538, 1.2224287230991076), (1.6861210762508145, 1.815241417562349), (2.274024276836646, 2.3954108044380233)];
    let curve = Curve::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect(), false).unwrap();
    let from = State::from_vec(vec![
        0.0, 0.0, 3.137121688311075, -0.07909012379243507, -0.083400200231867, 3.059012400385589, -0.1238935007391524, -0.0615927010376871, 0.688024123285983, 0.8599420248527553,
        1.0537758336808851, -0.29535090194521935, 2.295503548726595, 1.8101068273184135, -0.18421830975475667,
    ])
    .unwrap();
    let mut cons = Constraints::new();
    for (v, d, x) in [(0, Dof::X, 0.0), (0, Dof::Y, 0.0), (1, Dof::Theta, 3.059012400385589), (2, Dof::Y, -0.0615927010376871), (4, Dof::X, 2.416994055170173), (4, Dof::Y, 2.2814704254705163), (4, Dof::Theta, -0.18421830975475667)] {
        cons.set(v, d, x);
    }
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    if let Ok(eq) = solver.solve(step(&from, &cons)) {
        assert!(eq.report.residual < 1e-6, "success reported with residual {}", eq.report.residual);
        let shortest = (0..4).map(|v| (eq.state.point(v + 1) - eq.state.point(v)).norm()).fold(f64::INFINITY, f64::min);
        assert!(shortest > 1e-3, "a segment collapsed to {shortest:e}");
    }
}

/// A fine rod (3,001 vertices, EA = 100, EI = 1, length 100) clamped at both
/// ends, its vertex at a third of the length lifted by 2 and moved 0.6
/// toward the near clamp in one step, so that the near part must buckle.
/// Its tangent stays indefinite for many iterations, the chain solve's
/// modified step fails (the constraints' dense system is singular) and the
/// plain elimination's inertia disagrees. The plain steps turned vertices
/// by up to 1e200 radians before the shifted chain step existed: 3 sub-steps
/// and 105 iterations. Now one sub-step suffices, and the equilibrium
/// reached is stable. That is with the sub-step left whole past the
/// bifurcation, to test the Newton steps there: the equilibrium they reach
/// is 0.8% higher in energy than the continuous path's (up to 5.2 apart).
/// By default the sub-step is split past the bifurcation (15 sub-steps,
/// 102 iterations), and the pull ends where the same pull in 30 steps does.
#[test]
fn a_fine_rod_pulled_into_buckling_converges_in_one_substep() {
    let n = 3001;
    let h = 100.0 / (n - 1) as f64;
    let curve = Curve::new((0..n).map(|i| Point::new(i as f64 * h, 0.0)).collect(), false).unwrap();
    let material = Material { e: 1.0, g: 1.0, a: 100.0, i: 1.0, theory: flexcurve::model::Theory::EulerBernoulli };
    let mut solver = Solver::new(&curve, &material, ModelKind::Nonlinear).unwrap();
    solver.options.split_past_bifurcations = false;
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    clamp(&mut cons, &curve, n - 1);
    let m = n / 3;
    cons.set(m, Dof::X, curve.points()[m].x - 0.6);
    cons.set(m, Dof::Y, 2.0);
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("the pull converges");
    assert_eq!(eq.report.substeps, 1, "{:?}", eq.report);
    assert!(eq.report.iterations < 50, "{:?}", eq.report);
    assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "the equilibrium is stable");
    let mut split = Solver::new(&curve, &material, ModelKind::Nonlinear).unwrap();
    let by_default = split.solve(step(&State::rest(&curve), &cons)).expect("the split pull converges");
    assert_eq!(split.negative_eigenvalues(&by_default.state, &cons), Ok(0), "the split one's is stable");
    let mut path = Solver::new(&curve, &material, ModelKind::Nonlinear).unwrap();
    let mut state = State::rest(&curve);
    let (x0, k) = (curve.points()[m].x, 30);
    for i in 1..=k {
        let s = i as f64 / k as f64;
        cons.set(m, Dof::X, x0 - s * 0.6);
        cons.set(m, Dof::Y, s * 2.0);
        state = path.solve(step(&state, &cons)).expect("a step of the path converges").state;
    }
    let apart = apart(&by_default.state, &state);
    assert!(apart < 1e-6, "the split pull ends on the path: {apart:e} apart ({:?})", by_default.report);
}

// A twisted, dragged end that snaps: a sub-step is rejected (a jump) and
// retried at half the size. The retry's predictor must not reuse the factor
// of the rejected attempt (found by review: with it, this solve ended 5.0
// away, on another stable equilibrium). The reference is the same solve
// without factor reuse, and the equilibrium the solver reached before the
// reuse existed (commit 84c7ef6, energy 5.299).
const SNAP_PTS: [(f64, f64); 11] = [(0.5795109858705767, 1.2817214911428296), (-0.6414672496586882, 1.301378527340608), (-1.3224595068074363, 0.40015766564876276), (-2.1307390918610047, -0.5423079152835897), (-3.5263714101020183, -1.360844222565846), (-3.6418495827645954, -3.0237568633634666), (-4.989927338901935, -3.9514645991155612), (-5.305362508769954, -4.676642349399456), (-4.874347876505195, -5.268162941049438), (-4.971450231218752, -6.911150867241841), (-5.431064334645005, -7.2600471552729715)];
const SNAP_START: [f64; 33] = [0.5795109858705767, 1.2817214911428296, 0.0, -1.1315553108777645, 1.0185207593994234, 0.10240724407318541, -2.218460194988079, -0.23004600050305835, -0.15387485401845252, -3.5869651799436113, -1.4497282716857027, -0.0746302102720901, -5.744542190036286, -2.4170883920470625, -0.3409616061727093, -7.063401931796786, -4.439395999677545, -0.3742105253848119, -9.23342540032445, -5.454476390980692, -0.1446798144109312, -9.833467091011013, -6.42798773833818, -0.06326461999723744, -9.34818888754781, -6.871181420212348, 0.5786786063149675, -9.23428494556494, -6.797639185629957, 3.8321359490970983, -9.282607757740836, -6.374828211455665, 4.471041785688508];
/// 84c7ef6's equilibrium after the solve.
const SNAP_END: [f64; 33] = [0.5795109858705767, 1.2817214911428296, 0.0, -0.9523558465683013, 1.145068223765421, 0.059642401794563156, -1.9046678436325222, 0.029262459228322657, -0.12529045433814212, -3.100944171211333, -1.0651153562636204, -0.08909379457246883, -5.020987073486845, -1.9133386355972628, -0.2560632579938966, -5.714959054742608, -3.881325033938788, 0.00030772211018718665, -6.131503588470787, -5.644677620350543, 1.7525328598019385, -5.716978866852482, -5.409940662332002, 3.2479847112877036, -6.525341033525427, -5.2012900158488575, 4.338908796200812, -8.466988170118938, -5.7299725358441895, 5.552161231155743, -9.18731870813247, -5.7535715085426276, 5.744294660478853];

#[test]
fn a_rejected_substep_leaves_no_factor_behind() {
    let curve = Curve::new(SNAP_PTS.iter().map(|&(x, y)| Point::new(x, y)).collect(), false).unwrap();
    let mut cons = Constraints::new();
    cons.set(0, Dof::X, SNAP_PTS[0].0);
    cons.set(0, Dof::Y, SNAP_PTS[0].1);
    cons.set(0, Dof::Theta, 0.0);
    cons.set(10, Dof::X, -9.18731870813247);
    cons.set(10, Dof::Y, -5.7535715085426276);
    cons.set(10, Dof::Theta, 5.744294660478853);
    let from = State::from_vec(SNAP_START.to_vec()).unwrap();
    let mut ends = Vec::new();
    for reuse in [true, false] {
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        solver.options.reuse_factor = reuse;
        let eq = solver.solve(step(&from, &cons)).unwrap();
        assert!(eq.report.substeps > 1, "the case must reject a sub-step");
        ends.push(eq.state.as_slice().to_vec());
    }
    for (k, end) in ends.iter().enumerate() {
        let d = end.iter().zip(&SNAP_END).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d <= 1e-6, "reuse {}: ends {d:.3e} away from the equilibrium without reuse", k == 0);
    }
}

// Queries between solves (found by review: forces alone at another
// configuration left the cached tangent's energy paired with the queried
// gradient, which became the next predictor's residual).
const QUERY_PTS: [(f64, f64); 9] = [(1.992142031558335, 0.13238440185461764), (3.7469749147155937, 0.4129239763107159), (4.723580356294495, 1.3094872916993874), (5.42139538926377, 2.6237599917004433), (7.211953516210437, 3.1185721730609535), (8.788735409737972, 2.466159347850935), (9.173906511934097, 2.8332080850004164), (9.938965009592405, 4.359800587204676), (10.147064354609967, 5.366602452495886)];

/// Solves `stages` in turn (each sets constraints, then solves from the
/// last equilibrium), with or without forces queried at another
/// configuration (this one with y and theta scaled by `scale`) before the
/// last stage: the last equilibria must be the same.
fn assert_query_moves_no_equilibrium(pts: &[(f64, f64)], model: ModelKind, stages: &[&[(usize, Dof, f64)]], scale: f64) {
    let run = |query: bool| -> (Vec<f64>, usize) {
        let curve = Curve::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect(), false).unwrap();
        let mut solver = Solver::new(&curve, &Material::default(), model).unwrap();
        let mut cons = Constraints::new();
        let mut state = State::rest(&curve);
        let mut iterations = 0;
        for (k, stage) in stages.iter().enumerate() {
            if query && k + 1 == stages.len() {
                let mut x = state.as_slice().to_vec();
                for v in 0..pts.len() {
                    x[3 * v + 1] *= scale;
                    x[3 * v + 2] *= scale;
                }
                let _ = solver.internal_forces(&x);
            }
            for &(v, dof, value) in stage.iter() {
                cons.set(v, dof, value);
            }
            let eq = solver.solve(Step { from: &state, from_loads: &[], constraints: &cons, loads: &[] }).unwrap();
            (state, iterations) = (eq.state, eq.report.iterations);
        }
        (state.as_slice().to_vec(), iterations)
    };
    let ((a, ia), (b, ib)) = (run(false), run(true));
    let dp = (0..a.len()).filter(|i| i % 3 != 2).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
    let dt = (0..a.len()).filter(|i| i % 3 == 2).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
    assert!(dp <= 1e-9 && dt <= 1e-9, "the query moved the next equilibrium: positions by {dp:.3e}, rotations by {dt:.3e} ({ia} vs {ib} iterations)");
}

#[test]
fn internal_forces_between_solves_changes_nothing() {
    let pin: &[(usize, Dof, f64)] = &[(0, Dof::X, QUERY_PTS[0].0), (0, Dof::Y, QUERY_PTS[0].1)];
    let first: &[(usize, Dof, f64)] = &[(8, Dof::X, 10.268799867916961), (8, Dof::Y, 4.415733496473993)];
    let second: &[(usize, Dof, f64)] = &[(8, Dof::X, 8.938361265207151), (8, Dof::Y, 3.868501806908507)];
    assert_query_moves_no_equilibrium(&QUERY_PTS, ModelKind::Nonlinear, &[pin, first, second], 0.5028226036632506);
}

const QUERY_PTS_CLAMPED: [(f64, f64); 12] = [(1.8134415979037057, 0.08963581688463229), (1.7285325143936516, 1.9333949864499298), (1.3471289665027344, 3.759965968160292), (1.4589501217595182, 5.281345132851595), (1.9159575449162116, 6.435260968461644), (3.297333635096454, 7.481416006083522), (4.394852405302037, 7.913330999657548), (4.905035251051565, 7.970036099438014), (6.010402412996691, 8.265678728847988), (6.540213322271247, 8.748799102597733), (7.831167991531744, 8.339964015678577), (8.532402630224937, 8.459057026287141)];

#[test]
fn internal_forces_before_a_solve_changes_nothing_corotational() {
    let p = &QUERY_PTS_CLAMPED;
    let clamp: &[(usize, Dof, f64)] = &[(0, Dof::X, p[0].0), (0, Dof::Y, p[0].1), (0, Dof::Theta, 0.0)];
    let drag: &[(usize, Dof, f64)] = &[(11, Dof::X, 7.321642224368416), (11, Dof::Y, 8.12627028799988), (11, Dof::Theta, 0.28906071508106734)];
    assert_query_moves_no_equilibrium(p, ModelKind::Corotational, &[clamp, drag], 0.028693334117871228);
}

/// Six large twisted drags of a clamped rod's end, each solved from the
/// last: with the predictor's factor reused or not, the same equilibria
/// (found by a random search: when a rejected sub-step left its factor
/// behind, the fourth drag ended 2.4 away).
#[test]
fn factor_reuse_changes_no_equilibrium_of_a_twisted_drag_sequence() {
    let pts = [
        (0.0, 0.0),
        (1.448529532529395, 0.38956667387004795),
        (2.62993731365054, 1.3138370102470263),
        (3.4294790269068733, 2.5829835930983247),
        (4.8335292936776515, 3.110849909868875),
        (6.081342555559376, 3.9432933394615954),
        (6.9294808777067525, 5.180492347909723),
        (7.046694940471334, 6.675905623058176),
    ];
    let drags = [
        (6.52461654678989, 7.947992263018132, 0.4546710039196493),
        (6.856840446718541, 7.805467881882034, 2.0363359289080147),
        (7.9526097240689655, 8.838863734161524, 2.4543275867355305),
        (8.273278161380341, 10.238150135285029, 4.271128583072878),
        (8.272020981072194, 10.940155645354285, 4.3052458825379265),
        (9.053419884498773, 9.851605029396335, 2.8969022229594725),
    ];
    let curve = Curve::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect(), false).unwrap();
    let last = pts.len() - 1;
    let run = |reuse: bool| -> Vec<Vec<f64>> {
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        solver.options.reuse_factor = reuse;
        let mut cons = Constraints::new();
        clamp(&mut cons, &curve, 0);
        let mut st = State::rest(&curve);
        drags
            .iter()
            .map(|&(x, y, th)| {
                cons.set(last, Dof::X, x);
                cons.set(last, Dof::Y, y);
                cons.set(last, Dof::Theta, th);
                st = solver.solve(step(&st, &cons)).expect("each drag converges").state;
                st.as_slice().to_vec()
            })
            .collect()
    };
    for (k, (a, b)) in run(true).iter().zip(run(false)).enumerate() {
        let d = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(d <= 1e-6, "drag {k}: the equilibria with and without reuse differ by {d:.3e}");
    }
}

/// The inertia query with a rigid motion left free (one pin, rotation free)
/// refuses to count: the restricted tangent is singular (before, the count
/// of either factorisation was round-off); with the rotation held as well
/// it counts, and a stable equilibrium has none.
#[test]
fn inertia_query_refuses_a_free_rigid_motion() {
    let n = 12;
    let curve = straight(n, 1.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let rest = State::rest(&curve);
    let mut pin = Constraints::new();
    pin.set(0, Dof::X, 0.0);
    pin.set(0, Dof::Y, 0.0);
    assert!(solver.negative_eigenvalues(&rest, &pin).is_err(), "a free rotation about the pin");
    assert!(solver.negative_eigenvalues(&rest, &Constraints::new()).is_err(), "everything free");
    let mut clamped = pin.clone();
    clamped.set(0, Dof::Theta, 0.0);
    assert_eq!(solver.negative_eigenvalues(&rest, &clamped), Ok(0));
    let mut two_pins = pin.clone();
    two_pins.set(n - 1, Dof::X, (n - 1) as f64);
    two_pins.set(n - 1, Dof::Y, 0.0);
    assert_eq!(solver.negative_eigenvalues(&rest, &two_pins), Ok(0));
}

/// A 1,000-vertex column pushed toward its clamp by a tenth of its length in
/// one step comes to rest, straight and compressed, at a saddle with about
/// 160 ways down. Halving the sub-steps that end at such saddles
/// (`split_saddles_from`) lets the rod buckle where few modes have appeared.
/// The reference is the same solve with splitting off, which leaves that
/// saddle directly. Both must reach the same stable shape (up to the side it
/// buckles to), and the split path must take fewer Newton iterations (the
/// direct one wrinkles the rod and then crawls through the shapes between;
/// measured 125 against 240). (Both with the sub-steps left whole past the
/// first bifurcation, which by default splits them before either, in 154.)
#[test]
fn a_far_push_split_at_saddles_with_many_ways_down_reaches_the_same_buckled_shape_sooner() {
    let n = 1000;
    let (curve, cons) = pinned_column(n, 0.9);
    let len = (n - 1) as f64;
    let rest = State::rest(&curve);
    let push = |split_from: usize| {
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        solver.options.split_saddles_from = split_from;
        solver.options.split_past_bifurcations = false;
        let eq = solver.solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &[] }).expect("the push converges");
        assert!(eq.report.converged);
        assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "a stable equilibrium (split from {split_from})");
        eq
    };
    let split = push(SolverOptions::default().split_saddles_from);
    let direct = push(usize::MAX);
    eprintln!("split: {:?}\ndirect: {:?}", split.report, direct.report);
    // (mirror images are the same shape)
    let side = (split.state.point(n / 2).y * direct.state.point(n / 2).y).signum();
    let apart = (0..n)
        .map(|v| {
            let (a, b) = (split.state.point(v), direct.state.point(v));
            (a.x - b.x).abs().max((a.y - side * b.y).abs())
        })
        .fold(0.0, f64::max);
    assert!(apart < 1e-6 * len, "the same buckled shape: {apart} apart");
    let sway = sway(&split.state) / len;
    assert!(sway > 0.15, "buckled (sway / L {sway})");
    assert!(
        split.report.iterations < direct.report.iterations,
        "splitting took {} Newton iterations, leaving the saddle directly {}",
        split.report.iterations,
        direct.report.iterations
    );
}

/// On short curves sub-steps are not split at saddles at rest with many
/// ways down (`split_saddles_from` does not apply): there leaving them
/// directly was as fast or faster (a reviewer's case: a pinned-pinned rod
/// of 50 vertices, `corotational`, pushed 16.49% in one step took 28 Newton
/// iterations directly and 54 split). Reference: the same solve with
/// that splitting off, which must give the same bits and the same report.
/// (Short curves split past bifurcations instead, see
/// `a_far_one_step_drag_stays_on_the_continuous_path`.)
#[test]
fn a_short_rod_pushed_far_is_not_split_at_saddles() {
    let n = 50;
    let curve = straight(n, 1.0);
    let mut cons = Constraints::new();
    cons.set(0, Dof::X, 0.0);
    cons.set(0, Dof::Y, 0.0);
    cons.set(n - 1, Dof::X, (1.0 - 0.1649) * (n - 1) as f64);
    cons.set(n - 1, Dof::Y, 0.0);
    let rest = State::rest(&curve);
    let push = |split_from: usize| {
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Corotational).unwrap();
        solver.options.split_saddles_from = split_from;
        let eq = solver.solve(Step { from: &rest, from_loads: &[], constraints: &cons, loads: &[] }).expect("the push converges");
        assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "a stable equilibrium (split from {split_from})");
        eq
    };
    let (default, direct) = (push(SolverOptions::default().split_saddles_from), push(usize::MAX));
    assert!(sway(&default.state) > 5.0, "buckled");
    assert_eq!(default.report, direct.report);
    assert_eq!(default.state, direct.state);
}

/// A long soft cantilever dragged sideways (the benchmark's drag, 1,000
/// vertices) converges on every step, never stalling at the round-off
/// floor. Its last Newton step lowers the energy (near 1e-6) by about
/// 3e-19, less than rounding moves the difference of two such energies (up
/// to 1.3e-18, measured), so only a line search that knows that floor takes
/// the full step, judged by the residual. Before it did, 5 of these 30
/// steps stalled at residuals near 7e-12 after 5 to 7 iterations (the line
/// search halving the step 5 to 8 times), where every other step ends near
/// 1e-14 after 3.
#[test]
fn a_long_cantilever_dragged_sideways_never_stalls_at_the_round_off_floor() {
    let (curve, mut cons, v) = flexcurve::bench::case(1000, false);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut state = State::rest(&curve);
    for k in 0..30 {
        flexcurve::bench::drag_step(&mut cons, &state, v, false);
        let eq = solver.solve(step(&state, &cons)).expect("a drag step converges");
        assert!(eq.report.iterations <= 3 && eq.report.residual < 1e-12, "step {k}: {:?}", eq.report);
        state = eq.state;
    }
}

/// A far one-step drag of a stiff, slender cantilever reaches the
/// equilibrium the same drag made in ten steps reaches (the reviewer's
/// fuzzed scene 1446: 184 segments of 32, EA / EI near 16, its end moved
/// 0.6% of its length toward the clamp and 1.9 down, 75 times the buckling
/// strain). There, far from equilibrium, the line search had halved a step
/// to 2^-34 and found the energy 5e-14 higher: a line search that took the
/// energy's round-off floor for every step called that flat and accepted it
/// on a residual "decrease" of 7e-15 relative, noise, so the sub-step was
/// not cut and Newton went on to another stable branch, 1.15% higher in
/// energy, bowed down. The floor now widens the slack only for the full
/// step near convergence.
/// Which way the rod bowed was still round-off's choice: the predicted
/// state is a saddle with 11 directions down, and Newton's modified steps
/// from there went either way as the target's last bits went (28 of 39
/// targets a few units in the last place apart bowed down, and the points
/// at exactly `i h` rather than summed did too). The sub-step is now
/// halved until its predictor stays stable past the buckling, as a slow
/// push is (see `Solver::substep`): every one bows up, as the continuous
/// path does and beam theory says (the clamp's tangent lies above the
/// chord to the lowered end).
#[test]
fn a_far_one_step_drag_stays_on_the_continuous_path() {
    let (n, h) = (184, 32.026434738270154);
    let ulps = |x: f64, k: i64| f64::from_bits((x.to_bits() as i64 + k) as u64);
    for summed in [true, false] {
        let mut x = 0.0;
        let mut pts = Vec::new();
        for i in 0..n {
            pts.push(Point::new(if summed { x } else { i as f64 * h }, 0.0));
            x += h;
        }
        let curve = Curve::new(pts, false).unwrap();
        let mat = Material { e: 2.272923385342123e2, g: 1.4002779845104595e2, a: 6.984679449328947e-2, i: 1.0, theory: flexcurve::model::Theory::EulerBernoulli };
        let (tx, ty) = (5857.204366694086, -1.8673132201984628);
        let mut cons = Constraints::new();
        clamp(&mut cons, &curve, 0);
        let rest = State::rest(&curve);
        let mut ten = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let mut state = rest.clone();
        let end = rest.point(n - 1);
        for k in 1..=10 {
            let s = k as f64 / 10.0;
            cons.set(n - 1, Dof::X, end.x + s * (tx - end.x));
            cons.set(n - 1, Dof::Y, end.y + s * (ty - end.y));
            state = ten.solve(step(&state, &cons)).expect("a small step converges").state;
        }
        let reference = ten.strain_energy(state.as_slice());
        assert!(state.point(n / 2).y > 50.0, "the continuous path bows up: {}", state.point(n / 2).y);
        for (dx, dy) in [(0, 0), (1, 0), (-1, 0), (2, 0), (-3, 0), (0, 1), (0, -1), (1, 2)] {
            let mut one = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
            cons.set(n - 1, Dof::X, ulps(tx, dx));
            cons.set(n - 1, Dof::Y, ulps(ty, dy));
            let far = one.solve(step(&rest, &cons)).expect("the one-step drag converges");
            let got = one.strain_energy(far.state.as_slice());
            let what = format!("points summed {summed}, target off by ({dx}, {dy}) units in the last place");
            assert!((got - reference).abs() <= 1e-8 * reference, "{what}: energy {got:e} against the continuous path's {reference:e}");
            let apart = apart(&far.state, &state);
            assert!(apart <= 1e-6 * curve.length(), "{what}: {apart:e} apart");
        }
    }
}

/// Splits past a bifurcation never take a sub-step below the smallest one
/// a motion is followed with. A reviewer's case: a 41-vertex rod (EA = 100)
/// moved 20 and 50 of its lengths along its axis while squeezed by 20%, so
/// that its largest sub-step is a hundredth of the motion or less; splits
/// at its buckling halved that below the floor and the motion was given up
/// (`Unreached` at 1%), where without them it converged.
#[test]
fn splits_past_a_bifurcation_stop_above_the_smallest_substep() {
    let n = 41;
    let curve = straight(n, 0.25);
    let len = curve.length();
    let mat = Material { a: 100.0, ..Material::default() };
    for far in [20.0, 50.0] {
        let mut cons = Constraints::new();
        cons.set(0, Dof::X, far * len);
        cons.set(0, Dof::Y, 0.0);
        cons.set(0, Dof::Theta, 0.0);
        cons.set(n - 1, Dof::X, far * len + 0.8 * len);
        cons.set(n - 1, Dof::Y, 0.0);
        let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let eq = solver.solve(step(&State::rest(&curve), &cons)).unwrap_or_else(|e| panic!("moved {far} lengths: {e}"));
        let sway = sway(&eq.state);
        assert!(sway > 0.1 * len, "moved {far} lengths: buckled, sway {sway}");
        assert_eq!(solver.negative_eigenvalues(&eq.state, &cons), Ok(0), "moved {far} lengths: stable");
    }
}

/// With `max_escapes` 0 a saddle is kept as an equilibrium, also on short
/// curves: no sub-step is split past the bifurcation to leave it (found
/// by review: a 41-vertex rod pushed 10% came back buckled).
#[test]
fn no_escapes_keep_the_straight_saddle_of_a_short_push() {
    let n = 41;
    let curve = straight(n, 0.25);
    let len = curve.length();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::X, 0.9 * len);
    cons.set(n - 1, Dof::Y, 0.0);
    let mut solver = Solver::new(&curve, &Material { a: 100.0, ..Material::default() }, ModelKind::Nonlinear).unwrap();
    solver.options.max_escapes = 0;
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("the push converges to the saddle");
    let sway = sway(&eq.state);
    assert!(sway < 1e-9 * len, "still straight: sway {sway}");
    assert!(solver.negative_eigenvalues(&eq.state, &cons).unwrap() > 0, "a saddle");
    assert_eq!(eq.report.substeps, 1, "{:?}", eq.report);
}

/// A rod whose free end is turned twice round and pushed halfway to its
/// clamp in one step keeps both turns: no vertex's rotation ends a turn off
/// its chord's (found by review: before sub-steps were split past
/// bifurcations, one vertex sat 6.29 radians off, the energy that of a
/// single turn).
#[test]
fn a_tip_turned_twice_and_pushed_keeps_both_turns() {
    let n = 120;
    let curve = straight(n, 1.0);
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::Theta, 2.0 * TAU);
    cons.set(n - 1, Dof::X, 0.5 * curve.length());
    cons.set(n - 1, Dof::Y, 0.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("the twist and push converge");
    // the chords' angles unwrapped along the rod, against the rotations
    let mut phi = 0.0f64;
    let mut worst = 0.0f64;
    for e in 0..n - 1 {
        let d = eq.state.point(e + 1) - eq.state.point(e);
        let mut a = d.y.atan2(d.x);
        while a - phi > std::f64::consts::PI {
            a -= TAU;
        }
        while a - phi < -std::f64::consts::PI {
            a += TAU;
        }
        phi = a;
        for v in [e, e + 1] {
            worst = worst.max((eq.state.theta(v) - phi).abs());
        }
    }
    assert!(worst < 1.0, "a rotation {worst} off its chord's");
}

/// Drag steps that continue a motion start from a second-order predictor:
/// the tangent predictor plus the previous steps' nonlinear corrections
/// (what Newton added to their predictors), extrapolated. On the
/// benchmark's curves of 1,000 vertices (a soft cantilever dragged
/// sideways, a ring pulled outward) the tangent predictor alone leaves a
/// residual near 1e-9 and each step takes 3 iterations (the predictor and
/// two Newton steps); corrected, most take 2. The equilibria are the same
/// to the solver's tolerance, also when the drag turns and reverses (where
/// no correction applies to the first step of the new direction).
#[test]
fn continued_drags_start_from_a_second_order_predictor() {
    for closed in [false, true] {
        let (curve, cons, v) = flexcurve::bench::case(1000, closed);
        let run = |second_order: bool| {
            let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
            solver.options.second_order_predictor = second_order;
            let (mut cons, mut state) = (cons.clone(), State::rest(&curve));
            let mut out = Vec::new();
            for k in 0..24 {
                // up (or outward) 12 steps, sideways 6, back 6
                let p = state.point(v);
                let dir = match k {
                    0..12 if closed => p.coords.normalize(),
                    0..12 => nalgebra::Vector2::new(0.0, 1.0),
                    12..18 => nalgebra::Vector2::new(0.3, 0.3),
                    _ => nalgebra::Vector2::new(-0.3, -0.3),
                };
                let target = p + 0.5 * dir;
                cons.set(v, Dof::X, target.x);
                cons.set(v, Dof::Y, target.y);
                let eq = solver.solve(step(&state, &cons)).expect("a drag step converges");
                out.push((eq.report.iterations, eq.state.clone()));
                state = eq.state;
            }
            out
        };
        let (plain, corrected) = (run(false), run(true));
        let count = |r: &[(usize, State)], from: usize, to: usize| r[from..to].iter().map(|s| s.0).sum::<usize>();
        // the straight stretch, past its first three steps (no correction yet, then one)
        let (a, b) = (count(&plain, 3, 12), count(&corrected, 3, 12));
        assert!(b + 6 <= a, "closed {closed}: iterations {a} with the tangent predictor, {b} corrected");
        for (k, ((_, x), (_, y))) in plain.iter().zip(&corrected).enumerate() {
            let apart = apart(&x, &y);
            assert!(apart <= 1e-7, "closed {closed}, step {k}: {apart:e} apart");
        }
        assert!(count(&corrected, 0, 24) < count(&plain, 0, 24));
    }
}

/// Unknowns too large to resolve are refused by name, not solved to a
/// "convergence" that rounding decides. A reviewer's state turned a vertex
/// by 1e20 radians (an ulp of 16,384 radians): its residual of 21 was
/// within the round-off floor the solver allows there, so the solve said
/// converged. Also refused: a prescribed position past some 4.5e9
/// segments, and a state whose vertices coincide (zero chords, whose
/// forces are NaN: that one said converged at a residual of 0, as no
/// comparison lets NaN be the largest). A rotation of a million radians
/// (160,000 turns) still solves.
#[test]
fn unresolvable_or_degenerate_states_are_refused_by_name() {
    let curve = straight(3, 0.5);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut c = Constraints::new();
    clamp(&mut c, &curve, 0);
    let turned = |t: f64| State::from_parts(&[Point::new(0.0, 0.0), Point::new(0.5, 0.0), Point::new(1.0, 0.0)], &[0.0, t, 0.0]).unwrap();
    let err = solver.solve(step(&turned(1e20), &c)).unwrap_err();
    assert!(matches!(&err, SolveError::Invalid(ModelError::Unresolvable { .. })), "{err:?}");
    assert!(err.to_string().contains("the state's rotation of vertex 1 is 1e20"), "{err}");
    let moved = State::from_parts(&[Point::new(0.0, 0.0), Point::new(0.5, 0.0), Point::new(1.0, -1e300)], &[0.0; 3]).unwrap();
    let err = solver.solve(step(&moved, &c)).unwrap_err();
    assert!(err.to_string().contains("the state's y of vertex 2 is -1e300"), "{err}");
    // (on longer curves the check reads four vertices at a time: each dof
    // of each of those is seen)
    let long = straight(9, 0.5);
    let mut long_solver = Solver::new(&long, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut held = Constraints::new();
    clamp(&mut held, &long, 0);
    for (v, dof, name) in [(1, 0, "x"), (2, 1, "y"), (3, 2, "rotation"), (6, 0, "x"), (7, 2, "rotation")] {
        let mut q = State::rest(&long).as_slice().to_vec();
        q[3 * v + dof] = 1e200;
        let err = long_solver.solve(step(&State::from_vec(q).unwrap(), &held)).unwrap_err();
        assert!(err.to_string().contains(&format!("the state's {name} of vertex {v} is 1e200")), "{err}");
    }
    // a million radians resolve to 1e-10: the rod relaxes to its straight rest
    let eq = solver.solve(step(&turned(1e6), &c)).expect("a large but resolved rotation solves");
    let k = (1e6 / TAU).round();
    assert!((eq.state.theta(1) - k * TAU).abs() < 1e-8, "{}", eq.state.theta(1));
    let mut far = c.clone();
    far.set(2, Dof::X, 1e300);
    let err = solver.solve(step(&State::rest(&curve), &far)).unwrap_err();
    assert!(err.to_string().contains("the prescribed x of vertex 2 is 1e300"), "{err}");
    let at_once = State::from_parts(&[Point::new(0.0, 0.0); 3], &[0.0; 3]).unwrap();
    let err = solver.solve(step(&at_once, &Constraints::new())).unwrap_err();
    assert!(matches!(err, SolveError::Invalid(ModelError::CoincidentState { from: 0, to: 1 })), "{err:?}");
    // and the rest curve itself: a segment whose length overflows, one far
    // from the origin against its length
    let overflow = Curve::new(vec![Point::new(0.0, 0.0), Point::new(1e308, 0.0), Point::new(-1e308, 0.0)], false);
    assert!(matches!(overflow, Err(ModelError::OverflowingSegment { segment: 0, .. })), "{overflow:?}");
    let remote = Curve::new(vec![Point::new(1e12, 0.0), Point::new(1e12, 1.0)], false);
    assert!(matches!(remote, Err(ModelError::Unresolvable { .. })), "{remote:?}");
}

/// A straight rod of `n` unit segments, clamped at 0, its vertices `pins`
/// held where they are.
fn pinned_rod(n: usize, pins: &[usize]) -> (Curve, Constraints) {
    let curve = Curve::new((0..n).map(|i| Point::new(i as f64, 0.0)).collect(), false).unwrap();
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    for &v in pins {
        cons.set(v, Dof::X, v as f64);
        cons.set(v, Dof::Y, 0.0);
    }
    (curve, cons)
}

/// Drags the end of a [`pinned_rod`] through `targets` (offsets from where
/// it is) with two solvers, each from its own equilibria: after each step
/// both reach the same equilibrium (to 1e-9 of the rod's length), `tested`
/// with a free residual below 1e-9 and the pins held exactly. Returns each
/// step's Newton iterations, `(tested, reference)`.
fn drag_alike(n: usize, pins: &[usize], tested: &mut Solver, reference: &mut Solver, targets: &[(f64, f64)]) -> Vec<(usize, usize)> {
    let (curve, mut cons) = pinned_rod(n, pins);
    let (mut a, mut b) = (State::rest(&curve), State::rest(&curve));
    let mut iterations = Vec::new();
    for (s, &(dx, dy)) in targets.iter().enumerate() {
        cons.set(n - 1, Dof::X, (n - 1) as f64 + dx);
        cons.set(n - 1, Dof::Y, dy);
        let ea = tested.solve(step(&a, &cons)).expect("the tested solve converges");
        let eb = reference.solve(step(&b, &cons)).expect("the reference solve converges");
        iterations.push((ea.report.iterations, eb.report.iterations));
        (a, b) = (ea.state, eb.state);
        let apart = apart(&a, &b);
        assert!(apart <= 1e-9 * n as f64, "step {s}: {apart:e} apart");
        assert!(max_residual_free(tested, &a, &cons) <= 1e-9, "step {s}");
        for &v in pins {
            assert_eq!((a.point(v).x, a.point(v).y), (v as f64, 0.0));
        }
    }
    iterations
}

/// With `plain_elimination.rows` at `chain::PLAIN_ROWS` (faster on long
/// curves with many pins, not the default) a solve past it (a clamp,
/// twelve pins and the dragged end: 28 rows) factors in absolute
/// coordinates, the plain elimination. A rod so pinned and dragged reaches
/// the equilibria the chain solve reaches (the reference: the default, the
/// chain solve up to `chain::MAX_ROWS`), its pins held exactly. (Which
/// solve each takes is the layout's unit test's.)
#[test]
fn many_pins_reach_the_equilibria_the_chain_solve_reaches() {
    let n = 1200;
    let pins: Vec<usize> = (1..=12).map(|k| k * (n - 1) / 14).collect();
    let (curve, _) = pinned_rod(n, &pins);
    let mut plain = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let chain = &mut Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    plain.options.plain_elimination.rows = flexcurve::solver::chain::PLAIN_ROWS;
    assert!(plain.options.plain_elimination.rows < 28 && chain.options.plain_elimination.rows >= 28);
    let targets: Vec<(f64, f64)> = (1..=6).map(|s| (0.5 * s as f64, 3.0 * s as f64)).collect();
    drag_alike(n, &pins, &mut plain, chain, &targets);
}

/// Where a stretch of more than `chain::PLAIN_RUN` vertices is free the
/// chain solve takes up to `chain::MAX_LONG_ROWS` constraint rows: the
/// plain elimination loses the accuracy Newton needs along such stretches
/// (on 100,000 vertices it did not converge in 585 iterations). Here a
/// clamp, 25 pins in the first 500 of 10,600 vertices and the dragged end
/// (54 rows, past `MAX_ROWS`): the chain solve reaches the equilibria the
/// plain elimination reaches at this length (the reference, forced), in
/// as few iterations. (Which solve each takes is the layout's unit
/// test's.)
#[test]
fn many_pins_before_a_long_free_stretch_take_the_chain_solve() {
    use flexcurve::solver::chain::{MAX_ROWS, PLAIN_RUN, PlainLimits};
    let n = 10_600;
    let pins: Vec<usize> = (1..=25).map(|k| k * 20).collect();
    assert!(2 * (pins.len() + 2) > MAX_ROWS && n - 2 - pins[24] > PLAIN_RUN);
    let (curve, _) = pinned_rod(n, &pins);
    let mut chain = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let mut plain = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    plain.options.plain_elimination = PlainLimits { rows: 0, run: usize::MAX };
    let targets: Vec<(f64, f64)> = (1..=3).map(|s| (s as f64, 2.0 * s as f64)).collect();
    for (s, (tested, reference)) in drag_alike(n, &pins, &mut chain, &mut plain, &targets).into_iter().enumerate() {
        assert!(tested <= reference, "step {s}: {tested} iterations against {reference}");
    }
}

/// Constraints that squeeze a short rod onto a point (a newcomer's scenes:
/// 3 and 4 vertices with both ends pinned at one point; 3 vertices clamped
/// at their rest positions with the ends turned half a turn apart) are
/// refused as a collapse, naming the segment, where the solver used to
/// report them converged on a point with a residual of 5 to 3e26 (the
/// round-off floors of a zero-length chord accept anything). A longer rod
/// with the same pins folds into a loop, each chord near its rest length;
/// a rod whose ends are brought together with its middle vertex held on
/// their line folds there (its path passes through a collapse and snaps
/// out of it: only the end is judged).
#[test]
fn a_rod_squeezed_onto_a_point_is_a_collapse_not_an_equilibrium() {
    let line = |n: usize| Curve::new((0..n).map(|i| Point::new(i as f64, 0.0)).collect(), false).unwrap();
    let cases: [(usize, Vec<(usize, Dof, f64)>); 3] = [
        (3, vec![(0, Dof::X, 0.0), (0, Dof::Y, 0.0), (2, Dof::X, 0.0), (2, Dof::Y, 0.0)]),
        (4, vec![(0, Dof::X, 0.0), (0, Dof::Y, 0.0), (3, Dof::X, 0.0), (3, Dof::Y, 0.0)]),
        (3, vec![(0, Dof::X, 0.0), (0, Dof::Y, 0.0), (0, Dof::Theta, 0.0), (2, Dof::X, 2.0), (2, Dof::Y, 0.0), (2, Dof::Theta, 3.14159)]),
    ];
    for (n, pins) in cases {
        let curve = line(n);
        let mut cons = Constraints::new();
        for &(v, d, x) in &pins {
            cons.set(v, d, x);
        }
        let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        let rest = State::rest(&curve);
        match solver.solve(step(&rest, &cons)) {
            Err(SolveError::Collapsed { from, to, .. }) => {
                assert_eq!(to, from + 1, "{n} vertices: a segment");
                let e = SolveError::Collapsed { from, to, iterations: 1 }.to_string();
                assert!(e.contains(&format!("vertex {from} to {to} collapsed")), "{e}");
            }
            other => panic!("{n} vertices, {pins:?}: {other:?}"),
        }
    }
    let chords_within = |eq: &flexcurve::solver::Equilibrium, n: usize, lo: f64| {
        (0..n - 1).all(|v| (eq.state.point(v + 1) - eq.state.point(v)).norm() > lo)
    };
    // 11 vertices, both ends at one point: a loop
    let curve = line(11);
    let mut cons = Constraints::new();
    for v in [0, 10] {
        cons.set(v, Dof::X, 0.0);
        cons.set(v, Dof::Y, 0.0);
    }
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("a loop");
    assert!(eq.report.residual < 1e-8 && chords_within(&eq, 11, 0.9), "{:?}", eq.report);
    // (a reviewer's) the linear model, which has no frame to lose, solves it too
    let mut linear = Solver::new(&curve, &Material::default(), ModelKind::Linear).unwrap();
    let eq = linear.solve(step(&State::rest(&curve), &cons)).expect("linear: no collapse");
    assert!(eq.report.residual < 1e-8, "{:?}", eq.report);
    // 10 vertices, 3 and 5 brought to (2.5, 0), 4 held on y = 0: a fold at 4
    let curve = line(10);
    let mut cons = Constraints::new();
    for v in [3, 5] {
        cons.set(v, Dof::X, 2.5);
        cons.set(v, Dof::Y, 0.0);
    }
    cons.set(4, Dof::Y, 0.0);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let eq = solver.solve(step(&State::rest(&curve), &cons)).expect("a fold");
    assert!(eq.report.residual < 1e-8 && chords_within(&eq, 10, 0.5), "{:?} {:?}", eq.report, eq.state);
    assert!((eq.state.point(4).x - 2.5).abs() > 0.5, "vertex 4 away from the pins: {:?}", eq.state.point(4));
    // (a reviewer's) a segment held straight under an axial load of
    // 0.99995 EA, its chord 5e-5 in equilibrium (residual at round-off),
    // stands
    let curve = line(2);
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(1, Dof::Y, 0.0);
    cons.set(1, Dof::Theta, 0.0);
    let ea = Material::default().e * Material::default().a;
    let loads = [Load { vertex: 1, force: Vector::new(-0.99995 * ea, 0.0), moment: 0.0 }];
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
    let eq = solver.solve(Step { from: &State::rest(&curve), from_loads: &[], constraints: &cons, loads: &loads }).expect("a short chord in equilibrium");
    let chord = (eq.state.point(1) - eq.state.point(0)).norm();
    assert!(chord < 1e-4 && eq.report.residual < 1e-10, "chord {chord}, {:?}", eq.report);
}
