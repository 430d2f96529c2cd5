//! `svg::export`: viewBox fitted, y flipped, smooth path through every
//! solved vertex with corners kept sharp, pins marked, deterministic bytes;
//! an exported polyline imports back to the same vertices.

use flexcurve::model::{Dof, Point};
use flexcurve::scene::Scene;
use flexcurve::svg::{ExportOptions, ImportOptions, export, import, smooth};

fn loaded(text: &str) -> flexcurve::scene::Loaded {
    Scene::read(text).unwrap().1
}

/// The numbers of a path's `d` attribute as points (SVG coordinates).
fn path_points(svg: &str, id: &str) -> Vec<(f64, f64)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let node = doc
        .descendants()
        .find(|n| n.attribute("id") == Some(id))
        .unwrap_or_else(|| panic!("no #{id}"));
    let nums: Vec<f64> = node
        .attribute("d")
        .unwrap()
        .split(|c: char| c.is_whitespace() || c.is_ascii_alphabetic())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    nums.chunks(2).map(|c| (c[0], c[1])).collect()
}

const SQUARE: &str = r#"{ "version": 1, "curve": { "shape": "polygon", "vertices": 8, "sides": 4, "radius": 2, "rotation": 0.7853981633974483 },
  "constraints": [ { "vertex": 0, "position": [1.5, 1.5] }, { "vertex": 4, "fix": ["y", "theta"] } ] }"#;

#[test]
fn viewbox_fits_and_y_is_flipped() {
    let l = loaded(SQUARE);
    let svg = export(&l.problem, &l.state, &ExportOptions::default());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let vb: Vec<f64> = doc
        .root_element()
        .attribute("viewBox")
        .unwrap()
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    let pts = path_points(&svg, "polyline-curve");
    assert_eq!(pts.len(), 8);
    for (p, q) in pts.iter().zip(l.state.points()) {
        assert!(
            (p.0 - q.x).abs() < 1e-6 && (p.1 + q.y).abs() < 1e-6,
            "{p:?} vs {q:?}"
        );
        assert!(p.0 > vb[0] && p.0 < vb[0] + vb[2] && p.1 > vb[1] && p.1 < vb[1] + vb[3]);
    }
    // A square of circumradius 2 rotated 45 degrees spans [-sqrt2, sqrt2]; margins 5 %.
    let side = 2.0 * 2f64.sqrt();
    assert!((vb[2] - 1.1 * side).abs() < 1e-6, "{vb:?}");
    let w: f64 = doc
        .root_element()
        .attribute("width")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(w, 800.0);
}

#[test]
fn smooth_path_passes_through_vertices_and_keeps_corners() {
    let l = loaded(SQUARE);
    let svg = export(
        &l.problem,
        &l.state,
        &ExportOptions {
            levels: 2,
            ..ExportOptions::default()
        },
    );
    let s = path_points(&svg, "smooth-curve");
    assert_eq!(s.len(), 32);
    for (i, q) in l.state.points().iter().enumerate() {
        let p = s[4 * i];
        assert!((p.0 - q.x).abs() < 1e-6 && (p.1 + q.y).abs() < 1e-6);
    }
    // Corners of the square are sharp: the points between corner 0 and the
    // mid-side vertex 1 lie on the straight side (the rest is straight there).
    let a = Point::new(s[0].0, s[0].1);
    let b = Point::new(s[4].0, s[4].1);
    for k in 1..4 {
        let p = Point::new(s[k].0, s[k].1);
        let cross = (b - a).x * (p - a).y - (b - a).y * (p - a).x;
        assert!(cross.abs() < 1e-6, "{k}");
    }
    // A smooth curve (a circle) is smoothed: inserted points leave the chords.
    let c =
        loaded(r#"{ "version": 1, "curve": { "shape": "circle", "vertices": 16, "radius": 1 } }"#);
    let pts = c.state.points();
    let sm = smooth(&pts, true, &[false; 16], 1);
    let mid = sm[1].coords.norm();
    let chord_mid = ((pts[0].coords + pts[1].coords) / 2.0).norm();
    assert!(
        mid > chord_mid + 1e-3 && (mid - 1.0).abs() < 1e-3,
        "{mid} {chord_mid}"
    );
}

#[test]
fn pins_are_marked_by_kind() {
    let l = loaded(SQUARE);
    assert!(l.problem.constraints.is_set(4, Dof::Theta));
    let svg = export(&l.problem, &l.state, &ExportOptions::default());
    assert!(svg.contains("<g id=\"pin-0\""), "{svg}");
    assert!(svg.contains("<title>vertex 0: position</title>"));
    assert!(svg.contains("<title>vertex 4: y, theta</title>"));
    let none = export(
        &l.problem,
        &l.state,
        &ExportOptions {
            pins: false,
            ..ExportOptions::default()
        },
    );
    assert!(!none.contains("pin-"));
}

#[test]
fn export_is_deterministic_and_snapshotted() {
    let l = loaded(
        r#"{ "version": 1, "curve": { "shape": "line", "vertices": 5, "to": [4, 0] },
             "constraints": [ { "vertex": 0, "fix": ["x", "y", "theta"] } ],
             "state": { "points": [[0, 0], [1, 0.1], [2, 0.4], [2.9, 0.9], [3.7, 1.6]], "theta": [0, 0.2, 0.4, 0.6, 0.8] } }"#,
    );
    let o = ExportOptions {
        rest: true,
        levels: 1,
        ..ExportOptions::default()
    };
    let a = export(&l.problem, &l.state, &o);
    assert_eq!(a, export(&l.problem, &l.state, &o));
    insta::assert_snapshot!("bent_line_with_rest", a);
}

/// An SVG exported with the rest shape imports back as the edited curve:
/// the rest shape, drawn first, is passed over unless asked for by id.
#[test]
fn an_export_with_the_rest_shape_imports_back_as_the_edited_curve() {
    let l = loaded(
        r#"{ "version": 1, "curve": { "shape": "line", "vertices": 5, "to": [4, 0] },
             "state": { "points": [[0, 0], [1, 0.1], [2, 0.4], [2.9, 0.9], [3.7, 1.6]], "theta": [0, 0.2, 0.4, 0.6, 0.8] } }"#,
    );
    let options = ExportOptions { rest: true, smooth: false, ..ExportOptions::default() };
    let svg = export(&l.problem, &l.state, &options);
    let (rest_at, curve_at) = (svg.find("rest-curve").expect("a rest path"), svg.find("polyline-curve").expect("a polyline"));
    assert!(rest_at < curve_at, "the rest shape is drawn first");
    let back = import(&svg, &ImportOptions::new(5)).unwrap();
    assert_eq!(back.id.as_deref(), Some("polyline-curve"));
    for (p, q) in back.points.iter().zip(l.state.points()) {
        assert!((p - q).norm() < 1e-4, "{p:?} vs {q:?}");
    }
    let rest = import(&svg, &ImportOptions { id: Some("rest-curve".into()), ..ImportOptions::new(5) }).unwrap();
    assert!(rest.points.iter().all(|p| p.y.abs() < 1e-9), "by id, the rest shape: {:?}", rest.points);
}

#[test]
fn an_exported_polyline_imports_back() {
    let l = loaded(
        r#"{ "version": 1, "curve": { "shape": "star", "vertices": 20, "tips": 5, "outer": 30, "inner": 12 } }"#,
    );
    let svg = export(
        &l.problem,
        &l.state,
        &ExportOptions {
            smooth: false,
            ..ExportOptions::default()
        },
    );
    let back = import(
        &svg,
        &ImportOptions {
            id: Some("polyline-curve".into()),
            ..ImportOptions::new(20)
        },
    )
    .unwrap();
    assert!(back.closed);
    assert_eq!(back.corners.len(), 10, "the star's ten corners");
    for (p, q) in back.points.iter().zip(l.state.points()) {
        assert!((p - q).norm() < 1e-4, "{p:?} vs {q:?}");
    }
}

#[test]
fn flexcurve_export_writes_a_file() {
    let dir = std::env::temp_dir().join(format!("flexcurve-svg-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.json");
    std::fs::write(&scene, SQUARE).unwrap();
    let out = dir.join("s.svg");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args([
            "export",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--rest",
            "--smooth",
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(
        svg.contains("rest-curve")
            && svg.contains("smooth-curve")
            && !svg.contains("polyline-curve")
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["export", scene.to_str().unwrap(), "--polyline", "--smooth"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    // the SVG written over the scene it draws (through another spelling):
    // refused, the scene kept
    let onto = dir.join(".").join("s.json");
    let over = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["export", scene.to_str().unwrap(), "-o", onto.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&over.stderr);
    assert!(!over.status.success() && err.contains("is the scene being drawn"), "{err}");
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), SQUARE);
}
