//! `svg::import`: paths of lines, Beziers and arcs resampled evenly by arc
//! length, corners kept as vertices, closed subpaths closed, transforms
//! applied, y flipped. References: closed forms (a square's corners, a
//! circle's radius) and kurbo's own arc length of the same segments.

use flexcurve::model::{Point, polyline_length};
use flexcurve::svg::{ImportOptions, SvgError, import};
use kurbo::{CubicBez, ParamCurve, ParamCurveArclen};

fn svg(body: &str) -> String {
    format!("<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 100 100\">\n{body}\n</svg>")
}

fn opts(n: usize) -> ImportOptions {
    ImportOptions::new(n)
}

#[test]
fn a_square_keeps_its_corners_and_is_closed_and_flipped() {
    let doc = svg(r#"<path d="M0 0 H10 V10 H0 Z"/>"#);
    let c = import(&doc, &opts(12)).unwrap();
    assert!(c.closed);
    assert_eq!(c.points.len(), 12);
    assert_eq!(c.corners, vec![0, 3, 6, 9]);
    // SVG (10, 10) is scene (10, -10).
    let expect = [[0.0, 0.0], [10.0, 0.0], [10.0, -10.0], [0.0, -10.0]];
    for (k, e) in expect.iter().enumerate() {
        assert!(
            (c.points[3 * k] - Point::new(e[0], e[1])).norm() < 1e-12,
            "{k}: {:?}",
            c.points[3 * k]
        );
    }
    // Each side split into three equal segments.
    for w in 0..12 {
        let d = (c.points[(w + 1) % 12] - c.points[w]).norm();
        assert!((d - 10.0 / 3.0).abs() < 1e-9, "{d}");
    }
    // Too few vertices for four corners: a clear error.
    let e = import(&doc, &opts(3)).unwrap_err();
    assert!(
        matches!(&e, SvgError::Vertices(m) if m.contains("4 sharp corners") && m.contains("at least 4")),
        "{e}"
    );
}

#[test]
fn a_circle_of_two_arcs_is_smooth_round_and_even() {
    let doc = svg(r#"<path d="M 60 50 A 10 10 0 0 1 40 50 A 10 10 0 0 1 60 50 Z"/>"#);
    let c = import(&doc, &opts(48)).unwrap();
    assert!(c.closed);
    assert!(c.corners.is_empty(), "{:?}", c.corners);
    let center = Point::new(50.0, -50.0);
    for p in &c.points {
        // kurbo approximates arcs by cubics to within 0.1 user units
        assert!(((p - center).norm() - 10.0).abs() < 0.1, "{p:?}");
    }
    let chords: Vec<f64> = (0..48)
        .map(|i| (c.points[(i + 1) % 48] - c.points[i]).norm())
        .collect();
    let mean = chords.iter().sum::<f64>() / 48.0;
    assert!(
        chords.iter().all(|d| (d - mean).abs() < 1e-3 * mean),
        "{chords:?}"
    );
    // Perimeter near 2 pi r.
    let len = polyline_length(&c.points, true);
    assert!(
        (len - 2.0 * std::f64::consts::PI * 10.0).abs() < 0.2,
        "{len}"
    );
}

#[test]
fn a_cubic_is_resampled_evenly_by_its_arc_length() {
    let doc = svg(r#"<path id="c" d="M0 0 C 30 -40, 70 40, 100 0"/>"#);
    let c = import(&doc, &opts(21)).unwrap();
    assert!(!c.closed);
    assert_eq!(c.id.as_deref(), Some("c"));
    assert_eq!(c.points[0], Point::new(0.0, 0.0));
    assert!((c.points[20] - Point::new(100.0, 0.0)).norm() < 1e-12);
    // Reference: kurbo's arc length of the same cubic, split into 20 equal
    // arc lengths; each vertex is where the arc length from the start is k L / 20.
    let cb = CubicBez::new((0.0, 0.0), (30.0, -40.0), (70.0, 40.0), (100.0, 0.0));
    let total = cb.arclen(1e-12);
    for (k, p) in c.points.iter().enumerate() {
        let t = cb.inv_arclen(total * k as f64 / 20.0, 1e-12);
        let q = cb.eval(t);
        assert!(
            (p - Point::new(q.x, -q.y)).norm() < 1e-6,
            "{k}: {p:?} vs {q:?}"
        );
    }
}

#[test]
fn quadratic_and_line_with_a_corner_between() {
    // A quadratic arch then a straight line down: the joint is a corner.
    let doc = svg(r#"<path d="M0 0 Q 50 -100 100 0 L 100 50"/>"#);
    let c = import(&doc, &opts(31)).unwrap();
    assert_eq!(c.corners.len(), 1);
    let k = c.corners[0];
    assert!((c.points[k] - Point::new(100.0, 0.0)).norm() < 1e-9);
    assert!((c.points[30] - Point::new(100.0, -50.0)).norm() < 1e-9);
}

#[test]
fn transforms_of_the_path_and_its_groups_apply() {
    let doc = svg(r#"<g transform="translate(100, 0)"><g transform="scale(2)">
           <path transform="matrix(1 0 0 1 5 0)" d="M0 0 L10 0"/></g></g>"#);
    // translate(100) * scale(2) * translate(5): x -> 100 + 2 (x + 5)
    let c = import(&doc, &opts(3)).unwrap();
    assert_eq!(
        c.points,
        vec![
            Point::new(110.0, 0.0),
            Point::new(120.0, 0.0),
            Point::new(130.0, 0.0)
        ]
    );
    let doc = svg(r#"<path transform="rotate(90)" d="M0 0 L10 0"/>"#);
    let c = import(&doc, &opts(2)).unwrap();
    // SVG rotate(90) maps (10, 0) to (0, 10) in SVG, which is (0, -10) here.
    assert!((c.points[1] - Point::new(0.0, -10.0)).norm() < 1e-12);
}

#[test]
fn the_first_path_or_the_one_by_id_and_clear_errors() {
    let doc = svg(
        "<rect id=\"r\" width=\"1\" height=\"1\"/>\n<path id=\"a\" d=\"M0 0 L1 0\"/>\n<path id=\"b\" d=\"M0 0 L0 7 M 5 5 L 6 6\"/>",
    );
    assert_eq!(import(&doc, &opts(2)).unwrap().id.as_deref(), Some("a"));
    let b = import(
        &doc,
        &ImportOptions {
            id: Some("b".into()),
            ..opts(2)
        },
    )
    .unwrap();
    assert_eq!(b.subpaths, 2);
    assert_eq!(b.points[1], Point::new(0.0, -7.0));
    let e = import(
        &doc,
        &ImportOptions {
            id: Some("zz".into()),
            ..opts(2)
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no element has id=\"zz\""), "{e}");
    let e = import(
        &doc,
        &ImportOptions {
            id: Some("r".into()),
            ..opts(2)
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("is a <rect>, not a <path>"), "{e}");
    let e = import(&svg("<circle r=\"3\"/>"), &opts(2)).unwrap_err();
    assert!(e.to_string().contains("no <path>"), "{e}");
    let e = import(&svg("\n<path d=\"M0 0 X 3\"/>"), &opts(2)).unwrap_err();
    assert!(
        e.to_string().starts_with("line 3, column 1: bad path data"),
        "{e}"
    );
    let e = import("<svg><path d=", &opts(2)).unwrap_err();
    assert!(matches!(e, SvgError::Xml(_)), "{e}");
    let e = import(&svg(r#"<path d="M1 1 L1 1"/>"#), &opts(2)).unwrap_err();
    assert!(e.to_string().contains("zero length"), "{e}");
    let e = import(&svg(r#"<path d="M0 0 L1 0"/>"#), &opts(1)).unwrap_err();
    assert!(e.to_string().contains("at least 2"), "{e}");
    let e = import(
        &svg(r#"<path transform="wiggle(2)" d="M0 0 L1 0"/>"#),
        &opts(2),
    )
    .unwrap_err();
    assert!(e.to_string().contains("unknown transform"), "{e}");
}

#[test]
fn flexcurve_import_writes_a_scene_that_solves() {
    let dir = std::env::temp_dir().join(format!("flexcurve-svg-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("drawing.svg");
    std::fs::write(
        &file,
        svg(r#"<path id="wave" d="M0 50 C 25 0, 75 100, 100 50"/>"#),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args([
            "import",
            file.to_str().unwrap(),
            "--vertices",
            "25",
            "--id",
            "wave",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let (scene, loaded) = flexcurve::scene::Scene::read(&text).unwrap();
    assert_eq!(loaded.problem.curve.vertex_count(), 25);
    assert_eq!(scene.extra["source"]["svg"], "drawing.svg");
    assert_eq!(scene.extra["source"]["id"], "wave");
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["import", file.to_str().unwrap(), "--vertices", "1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("at least 2 vertices"));
    // the scene written over the SVG it reads: refused, the drawing kept
    let before = std::fs::read(&file).unwrap();
    let over = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["import", file.to_str().unwrap(), "--vertices", "25", "-o", file.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&over.stderr);
    assert!(!over.status.success() && err.contains("is the SVG being read"), "{err}");
    assert_eq!(std::fs::read(&file).unwrap(), before);
}

/// An arc whose endpoints differ by a subnormal amount (found by the path
/// fuzz test: kurbo squares that difference to zero and its debug assertion
/// panicked) imports as a point-like arc, not a panic; an arc at ordinary
/// size is untouched by the flush of tiny numbers.
#[test]
fn an_arc_between_subnormally_close_points_does_not_panic() {
    for d in ["M0 0 A 1 1 0 1 0 0 1e-320", "M0 0 a 1 1 0 1 0 0 1e-320 L 5 5", "M0 0 L3-1e-200 4 .5e-300.5"] {
        let doc = svg(&format!("<path d=\"{d}\"/>"));
        match import(&doc, &opts(5)) {
            Ok(c) => assert!(c.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()), "{d}"),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
    let ring = import(&svg("<path d=\"M0 0 A 1 1 0 1 0 0 2 A 1 1 0 1 0 0 0 Z\"/>"), &opts(8)).unwrap();
    let r = ring.points.iter().map(|p| (p.x - ring.points[0].x).hypot(p.y - ring.points[0].y)).fold(0.0, f64::max);
    assert!(r > 0.5, "the ring must keep its size: {r}");
}
