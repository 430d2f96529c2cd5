//! The scene format: the core's JSON contract (issue 2), shapes, the
//! deterministic writer, results read back as scenes, unknown fields.

use flexcurve::model::{Dof, polyline_length};
use flexcurve::scene::{CurveSpec, Scene, ShapeKind};
use flexcurve::solver::{Solver, Step};

/// The example of the core's contract, verbatim.
const CONTRACT: &str = include_str!("data/contract.json");

#[test]
fn the_contract_example_builds() {
    let (scene, loaded) = Scene::read(CONTRACT).unwrap();
    let p = &loaded.problem;
    assert_eq!(p.curve.vertex_count(), 3);
    assert!(!p.curve.is_closed());
    assert_eq!(p.constraints.get(0, Dof::Theta), Some(0.0));
    assert_eq!(p.constraints.get(2, Dof::X), Some(1.5));
    assert_eq!(p.constraints.get(2, Dof::Y), Some(0.8));
    assert_eq!(p.constraints.get(1, Dof::Theta), Some(0.5));
    assert_eq!(p.loads[0].force.y, -1.0);
    // Writing keeps the contract's field names and values.
    let back = Scene::parse(&scene.to_json()).unwrap();
    assert_eq!(back, scene);
}

/// A file that starts with a UTF-8 byte-order mark (as some Windows editors
/// write) reads as without it: it was "line 1, column 1: expected value";
/// an error after it is located as in the text without it.
#[test]
fn a_byte_order_mark_is_passed_over() {
    let marked = format!("\u{feff}{CONTRACT}");
    let (scene, _) = Scene::read(&marked).unwrap();
    assert_eq!(scene, Scene::parse(CONTRACT).unwrap());
    let mut bytes = vec![0xef, 0xbb, 0xbf];
    bytes.extend_from_slice(CONTRACT.as_bytes());
    assert_eq!(Scene::parse_bytes(&bytes).unwrap(), scene);
    let bad = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, 0]] }, \"loads\": [{ \"vertex\": 5 }] }";
    let (plain, marked) = (Scene::read(bad).unwrap_err().to_string(), Scene::read(&format!("\u{feff}{bad}")).unwrap_err().to_string());
    assert!(plain.contains("line 1, column"), "{plain}");
    assert_eq!(marked, plain);
    // (a byte that is not UTF-8 too)
    let broken = |mark: &[u8]| Scene::parse_bytes(&[mark, b"{\"version\":1,\xff}".as_slice()].concat()).unwrap_err().to_string();
    assert_eq!(broken(&[0xef, 0xbb, 0xbf]), broken(&[]));
    assert!(broken(&[]).contains("column 14"), "{}", broken(&[]));
}

fn shape_scene(json_curve: &str) -> String {
    format!("{{ \"version\": 1, \"curve\": {json_curve} }}")
}

#[test]
fn every_shape_form_builds_with_its_vertex_count_and_closure() {
    let cases = [
        (
            r#"{ "shape": "line", "vertices": 11, "from": [0, 0], "to": [10, 0] }"#,
            11,
            false,
            10.0,
        ),
        (
            r#"{ "shape": "arc", "vertices": 21, "center": [0, 0], "radius": 10, "start": 0, "end": 1.5707963267948966 }"#,
            21,
            false,
            f64::NAN,
        ),
        (
            r#"{ "shape": "circle", "vertices": 40, "center": [0, 0], "radius": 10 }"#,
            40,
            true,
            f64::NAN,
        ),
        (
            r#"{ "shape": "sine", "vertices": 60, "from": [0, 0], "length": 20, "amplitude": 2, "periods": 2 }"#,
            60,
            false,
            f64::NAN,
        ),
        (
            r#"{ "shape": "polygon", "vertices": 24, "sides": 6, "radius": 5 }"#,
            24,
            true,
            30.0,
        ),
        (
            r#"{ "shape": "star", "vertices": 40, "tips": 5, "outer": 10, "inner": 4 }"#,
            40,
            true,
            f64::NAN,
        ),
        (
            r#"{ "shape": "spiral", "vertices": 80, "inner": 1, "outer": 5, "turns": 2 }"#,
            80,
            false,
            f64::NAN,
        ),
    ];
    for (curve, n, closed, length) in cases {
        let (_, loaded) =
            Scene::read(&shape_scene(curve)).unwrap_or_else(|e| panic!("{curve}: {e}"));
        let c = &loaded.problem.curve;
        assert_eq!(c.vertex_count(), n, "{curve}");
        assert_eq!(c.is_closed(), closed, "{curve}");
        if length.is_finite() {
            // a line's length, a regular hexagon of circumradius 5 (side 5)
            assert!(
                (c.length() - length).abs() < 1e-12,
                "{curve}: {}",
                c.length()
            );
        }
    }
    // A circle's polygon perimeter: n chords of 2 r sin(pi / n).
    let (_, l) = Scene::read(&shape_scene(
        r#"{ "shape": "circle", "vertices": 40, "radius": 10 }"#,
    ))
    .unwrap();
    let expected = 40.0 * 20.0 * (std::f64::consts::PI / 40.0).sin();
    assert!((l.problem.curve.length() - expected).abs() < 1e-10);
}

#[test]
fn a_shape_is_kept_as_a_shape_when_saved() {
    let text = shape_scene(r#"{ "shape": "circle", "vertices": 40, "radius": 10 }"#);
    let scene = Scene::parse(&text).unwrap();
    let json = scene.to_json();
    assert!(
        json.contains(r#""curve": { "shape": "circle", "vertices": 40, "radius": 10.0 }"#),
        "{json}"
    );
    assert!(!json.contains("\"points\""));
}

#[test]
fn writing_is_deterministic_compact_and_lossless() {
    let mut scene = Scene::new(CurveSpec::from_shape(ShapeKind::Sine, 200));
    scene.curve.length = Some(30.0);
    scene.curve.amplitude = Some(3.0);
    let (pts, closed) = scene.curve.resolve().unwrap();
    let explicit = Scene::new(CurveSpec::from_points(&pts, closed));
    let a = explicit.to_json();
    let b = Scene::parse(&a).unwrap().to_json();
    assert_eq!(a, b, "parse + write is a fixed point");
    assert_eq!(a, explicit.clone().to_json(), "same scene, same bytes");
    assert!(
        a.lines().count() < 120,
        "200 points fill lines: {} lines",
        a.lines().count()
    );
    assert!(a.lines().all(|l| l.len() <= 100));
    let back = Scene::parse(&a).unwrap().curve.resolve().unwrap().0;
    assert_eq!(back, pts, "every coordinate reads back to the same f64");
}

#[test]
fn a_result_reads_back_and_continues_from_its_state() {
    let text = r#"{
      "version": 1,
      "curve": { "shape": "line", "vertices": 21, "to": [10, 0] },
      "constraints": [ { "vertex": 0, "fix": ["x", "y", "theta"] }, { "vertex": 20, "position": [7, 5] } ]
    }"#;
    let (scene, loaded) = Scene::read(text).unwrap();
    let p = &loaded.problem;
    let mut solver = Solver::for_problem(p).unwrap();
    let eq = solver
        .solve(Step {
            from: &loaded.state,
            from_loads: &[],
            constraints: &p.constraints,
            loads: &p.loads,
        })
        .unwrap();
    let result = scene.with_result(&eq.state, Some(&eq.report));
    let json = result.to_json();
    assert!(json.contains("\"state\"") && json.contains("\"report\""));
    assert!(json.contains("\"converged\": true"));

    // Read back: the starting state is the equilibrium, the rest stays a line.
    let (again, loaded2) = Scene::read(&json).unwrap();
    assert_eq!(loaded2.state, eq.state);
    assert_eq!(loaded2.problem.curve, p.curve);
    assert_eq!(
        again.to_json(),
        json,
        "a result is written back byte for byte"
    );
    // Solving the result again changes nothing and needs no sub-steps.
    let eq2 = solver
        .solve(Step {
            from: &loaded2.state,
            from_loads: &[],
            constraints: &loaded2.problem.constraints,
            loads: &[],
        })
        .unwrap();
    let drift = eq2
        .state
        .as_slice()
        .iter()
        .zip(eq.state.as_slice())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-9, "{drift}");

    // Editing the result: move the end further; `fix` holds vertex 0 where
    // the state has it, so the clamp stays put.
    let mut edited = again.clone();
    edited.constraints[1].position = Some([5.0, 7.0]);
    let loaded3 = edited.build().unwrap();
    let eq3 = solver
        .solve(Step {
            from: &loaded3.state,
            from_loads: &[],
            constraints: &loaded3.problem.constraints,
            loads: &[],
        })
        .unwrap();
    assert_eq!(eq3.state.point(0), flexcurve::model::Point::new(0.0, 0.0));
    assert_eq!(eq3.state.point(20), flexcurve::model::Point::new(5.0, 7.0));
    let len = polyline_length(&eq3.state.points(), false);
    assert!((len - 10.0).abs() < 0.05 * 10.0, "{len}");
}

#[test]
fn unknown_top_level_fields_are_kept_on_save() {
    let text = r#"{ "version": 1, "title": "my curve", "editor": { "zoom": 2.5, "notes": ["a", "b"] },
                   "curve": { "points": [[0, 0], [1, 0]], "closed": false } }"#;
    let scene = Scene::parse(text).unwrap();
    let json = scene.to_json();
    let back = Scene::parse(&json).unwrap();
    assert_eq!(back.extra["title"], "my curve");
    assert_eq!(back.extra["editor"]["zoom"], 2.5);
    assert_eq!(back, scene);
}

#[test]
fn edited_keeps_a_shape_and_writes_constraints_as_values() {
    let text = r#"{ "version": 1, "note": 7, "curve": { "shape": "arc", "vertices": 9, "radius": 4, "end": 3.0 },
                   "constraints": [ { "vertex": 0, "fix": ["x", "y"] } ] }"#;
    let (scene, mut loaded) = Scene::read(text).unwrap();
    loaded.problem.constraints.set(8, Dof::X, 1.25);
    loaded.problem.constraints.set(3, Dof::Theta, -0.5);
    let out = scene.edited(&loaded.problem, None, None);
    assert_eq!(out.curve, scene.curve, "the shape is kept");
    assert_eq!(out.extra["note"], 7);
    let json = out.to_json();
    assert!(
        json.contains(r#"{ "vertex": 0, "position": [4.0, 0.0] }"#),
        "{json}"
    );
    assert!(json.contains(r#"{ "vertex": 3, "theta": -0.5 }"#), "{json}");
    assert!(json.contains(r#"{ "vertex": 8, "x": 1.25 }"#), "{json}");
    let rebuilt = Scene::parse(&json).unwrap().build().unwrap();
    assert_eq!(rebuilt.problem.constraints, loaded.problem.constraints);
}

/// Saving is atomic where the path is a regular file (or nothing yet), and
/// replaces nothing else: a symbolic link stays a link and the file it
/// names gets the text; a file keeps its permissions; a named pipe (as a
/// device like /dev/null) is written into, not replaced by a file; a
/// directory is refused by name. (A reviewer's `--out /dev/null` as root
/// had turned /dev/null into a regular file.)
#[cfg(unix)]
#[test]
fn saving_follows_links_keeps_permissions_and_replaces_no_device() {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};
    let dir = std::env::temp_dir().join(format!("flexcurve-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let write = |p: &std::path::Path, text: &str| flexcurve::scene::write_atomic(p, text.as_bytes());

    // A link, relative, to a file in another directory, through a second link.
    std::fs::write(dir.join("sub/target.json"), "old").unwrap();
    std::os::unix::fs::symlink("sub/target.json", dir.join("link1.json")).unwrap();
    std::os::unix::fs::symlink("link1.json", dir.join("link2.json")).unwrap();
    write(&dir.join("link2.json"), "new").unwrap();
    assert!(std::fs::symlink_metadata(dir.join("link2.json")).unwrap().file_type().is_symlink());
    assert!(std::fs::symlink_metadata(dir.join("link1.json")).unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(dir.join("sub/target.json")).unwrap(), "new");
    // A dangling link: the file it names is created.
    std::os::unix::fs::symlink("sub/later.json", dir.join("dangling.json")).unwrap();
    write(&dir.join("dangling.json"), "made").unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("sub/later.json")).unwrap(), "made");

    // Permissions stay.
    let private = dir.join("private.json");
    std::fs::write(&private, "old").unwrap();
    std::fs::set_permissions(&private, std::fs::Permissions::from_mode(0o600)).unwrap();
    write(&private, "new").unwrap();
    assert_eq!(std::fs::metadata(&private).unwrap().permissions().mode() & 0o777, 0o600);
    assert_eq!(std::fs::read_to_string(&private).unwrap(), "new");

    // A read-only file is refused, by name, and kept as it was (the rename
    // replaced it); its link too.
    let frozen = dir.join("frozen.json");
    std::fs::write(&frozen, "kept").unwrap();
    std::fs::set_permissions(&frozen, std::fs::Permissions::from_mode(0o444)).unwrap();
    std::os::unix::fs::symlink("frozen.json", dir.join("to-frozen.json")).unwrap();
    for p in [dir.join("frozen.json"), dir.join("to-frozen.json")] {
        let e = write(&p, "lost").unwrap_err().to_string();
        assert!(e.contains("frozen.json") && e.contains("read-only"), "{e}");
    }
    assert_eq!(std::fs::read_to_string(&frozen).unwrap(), "kept");
    assert_eq!(std::fs::metadata(&frozen).unwrap().permissions().mode() & 0o777, 0o444);

    // A named pipe is written into (its reader gets the text), and stays
    // one. (The reader holds it open for reading and writing, which never
    // waits, so it is there before the write.)
    let fifo = dir.join("pipe");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let mut reader = std::fs::OpenOptions::new().read(true).write(true).open(&fifo).unwrap();
    write(&fifo, "through the pipe").unwrap();
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the pipe was replaced");
    let mut got = [0u8; 16];
    std::io::Read::read_exact(&mut reader, &mut got).unwrap();
    assert_eq!(&got, b"through the pipe");
    drop(reader);

    // A pipe nobody reads is an error, at once (no wait an editor could not
    // leave), and stays a pipe.
    let e = write(&fifo, "nobody").unwrap_err().to_string();
    assert!(e.contains("pipe") && e.contains("no process reads"), "{e}");
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());

    // A directory is refused, by name.
    let e = write(&dir.join("sub"), "x").unwrap_err().to_string();
    assert!(e.contains("sub") && e.contains("directory"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
