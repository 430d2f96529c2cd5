//! The figures' key scripts (scenes/figN.keys), replayed headless through
//! the editor (80x24) on scenes/figN.json: the final curve shows the
//! physical point of each figure. tests/playback_scripts.rs snapshots the
//! same scripts' screens and final states; this file checks the physics of
//! the results (lengths are the rod's, bows of bent segments included).

mod support;
use support::{correlation, turning};
use std::f64::consts::{PI, TAU};
use std::path::Path;

use flexcurve::model::ModelKind;
use flexcurve::playback;
use flexcurve::scene::{Loaded, Scene};
use flexcurve::solver::Solver;

fn scenes() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Replays `NAME.keys` (up to and including `until`, if given) on
/// `NAME.json`; returns the scene as loaded and the final one, built.
fn play(name: &str, until: Option<&str>) -> (Loaded, Loaded) {
    let scene = Scene::load(&scenes().join(format!("{name}.json"))).unwrap();
    let rest = scene.build().unwrap();
    let mut script = std::fs::read_to_string(scenes().join(format!("{name}.keys"))).unwrap();
    if let Some(marker) = until {
        let end = script
            .find(marker)
            .unwrap_or_else(|| panic!("{name}.keys has no {marker:?}"))
            + marker.len();
        script.truncate(end);
    }
    let out =
        playback::run(scene, script.as_str(), (80, 24)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let report = out.final_scene.report.as_ref().expect("a final report");
    assert!(report.converged, "{name}: the last solve converged");
    let fin = out.final_scene.build().unwrap();
    (rest, fin)
}

fn rod_growth(l: &Loaded) -> f64 {
    let p = &l.problem;
    let solver = Solver::new(&p.curve, &p.material, p.model).unwrap();
    solver.rod_length(&l.state) / p.curve.length() - 1.0
}


fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn fig1_keys_bend_the_thread_smoothly_keeping_its_length() {
    let (rest, f) = play("fig1", None);
    assert_eq!(f.state.point(0), rest.state.point(0), "the clamp holds");
    assert!(
        f.state.point(40).y > 20.0,
        "the end was lifted: {:?}",
        f.state.point(40)
    );
    assert!(rod_growth(&f).abs() < 0.005, "{}", rod_growth(&f));
    let turns = turning(&f.state.points(), false);
    assert!(max_abs(turns.iter().copied()) < 15f64.to_radians());
    assert!(
        max_abs(turns.windows(2).map(|w| w[1] - w[0])) < 2f64.to_radians(),
        "no kink"
    );
}

#[test]
fn fig2_keys_edit_the_sine_and_keep_its_wave() {
    let (rest, f) = play("fig2", None);
    assert!(rod_growth(&f).abs() < 0.005);
    let c = correlation(
        &turning(rest.problem.curve.points(), false),
        &turning(&f.state.points(), false),
    );
    assert!(c > 0.9, "wave kept: correlation {c}");
    assert!(
        (f.state.point(80) - rest.state.point(80)).norm() > 20.0,
        "a large edit"
    );
}

#[test]
fn fig3_keys_tie_two_loops() {
    let (_, f) = play("fig3", None);
    let n = f.state.vertex_count();
    let theta = f.state.theta(n - 1);
    assert!(theta > 2.0 * TAU, "the end turned past 4 pi: {theta}");
    // The clamp holds the tangent at 0; the curve's tangent turns by the
    // end's rotation (up to the last segment's own bend).
    let total: f64 = turning(&f.state.points(), false).iter().sum();
    assert!(
        (total - theta).abs() < 0.2,
        "tangent turns {total}, end rotation {theta}"
    );
    assert!(rod_growth(&f).abs() < 0.01, "{}", rod_growth(&f));
}

/// The nonlinear model keeps the rod's length within `nonlinear_tol`; the
/// corotational one grows by more than `corotational_min` and by more than
/// `ratio` times the nonlinear change.
fn knots(name: &str, nonlinear_tol: f64, corotational_min: f64, ratio: f64) {
    let (_, nl) = play(name, Some("@snapshot nonlinear"));
    let (_, co) = play(name, None);
    assert_eq!(nl.problem.model, ModelKind::Nonlinear);
    assert_eq!(
        co.problem.model,
        ModelKind::Corotational,
        "the script ends by switching the model"
    );
    let (g0, g1) = (rod_growth(&nl), rod_growth(&co));
    assert!(
        g0.abs() < nonlinear_tol,
        "{name}: nonlinear rod length changed by {:.2}%",
        100.0 * g0
    );
    assert!(
        g1 > corotational_min,
        "{name}: corotational rod grew only {:.2}%",
        100.0 * g1
    );
    assert!(g1 > ratio * g0.abs(), "{name}: {g0} vs {g1}");
}

#[test]
fn fig6_keys_knots_nonlinear_keeps_length_corotational_grows() {
    knots("fig6", 0.01, 0.03, 5.0);
}

#[test]
fn fig7_keys_non_smooth_knots_with_and_without_the_correction() {
    knots("fig7", 0.005, 0.01, 10.0);
}

#[test]
fn fig8_keys_keep_the_star_s_corners() {
    let (rest, f) = play("fig8", None);
    assert!(
        (f.state.point(0) - rest.state.point(0)).norm() > 5.0,
        "the tip was dragged"
    );
    let t0 = turning(rest.problem.curve.points(), true);
    let t1 = turning(&f.state.points(), true);
    let corners: Vec<f64> = t0
        .iter()
        .zip(&t1)
        .filter(|(a, _)| a.abs() > PI / 4.0)
        .map(|(a, b)| b - a)
        .collect();
    assert_eq!(corners.len(), 10);
    assert!(max_abs(corners) < 8f64.to_radians());
    assert!(rod_growth(&f).abs() < 0.01);
}

#[test]
fn fig10_keys_open_the_arc_without_shrinking() {
    let (rest, f) = play("fig10", None);
    let (a, b) = (rest.state.point(30), f.state.point(30));
    assert_eq!(b.y, a.y, "dragged horizontally");
    assert!(b.x > a.x + 3.0, "dragged away: {a:?} -> {b:?}");
    assert_eq!(
        f.state.point(0),
        rest.state.point(0),
        "the pinned vertex stays"
    );
    let len = rest.problem.curve.length();
    assert!((f.state.length(false) - len).abs() < 0.005 * len);
    assert!(rod_growth(&f).abs() < 0.005);
}
