//! Bad scenes: each error names the problem, says what was expected, and
//! points at the line and column of the value to fix. The expected position
//! is computed here from the text (where the offending value starts), not
//! taken from the implementation.

use flexcurve::scene::{Scene, SceneError};

/// Line and column (1-based, in characters) where `needle` starts in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in the text"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    (line, column)
}

fn read_err(text: &str) -> SceneError {
    match Scene::read(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts the message contains every word of `says` and the position is
/// where `at` starts (for errors after parsing) or within the token for
/// syntax errors reported by serde_json (at its last character read).
fn check(text: &str, says: &[&str], at: &str) {
    let e = read_err(text);
    let msg = e.to_string();
    for s in says {
        assert!(msg.contains(s), "message {msg:?} lacks {s:?}");
    }
    let (line, column) = e
        .position()
        .unwrap_or_else(|| panic!("no position in {msg:?}"));
    let (l0, c0) = position_of(text, at);
    assert_eq!(line, l0, "line of {msg:?}");
    let len = at.chars().count();
    assert!(
        column >= c0 && column < c0 + len.max(1),
        "column {column} of {msg:?} is not on {at:?} at {c0}"
    );
    assert!(
        msg.starts_with(&format!("line {line}, column {column}: ")),
        "{msg}"
    );
}

const GOOD_CURVE: &str =
    r#""curve": { "points": [[0, 0], [1, 0], [2, 0], [3, 0]], "closed": false }"#;

fn scene(body: &str) -> String {
    format!("{{\n  \"version\": 1,\n  {GOOD_CURVE},\n{body}\n}}")
}

#[test]
fn malformed_json_is_located() {
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0], [1, 0]] ,, }\n}";
    check(text, &["key must be a string"], ",,");
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0], [1, 0]]";
    let e = read_err(text);
    assert!(e.to_string().contains("EOF"), "{e}");
    assert!(e.position().is_some());
}

#[test]
fn non_finite_numbers_are_refused_with_a_hint() {
    let text = scene(r#"  "loads": [ { "vertex": 1, "force": [0, 1e999] } ]"#);
    check(&text, &["out of range", "finite"], "1e999");
    let text = scene(r#"  "loads": [ { "vertex": 1, "force": [0, "NaN"] } ]"#);
    check(&text, &["string", "NaN"], "\"NaN\"");
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [Infinity, 0]] } }";
    check(text, &["expected"], "Infinity");
}

#[test]
fn zero_length_segments_name_the_repeated_point() {
    let text =
        "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0], [1, 0], [1, 0], [2, 0]] }\n}";
    // The segment from vertex 1 to vertex 2 has zero length: vertex 2 is the repeat.
    let e = read_err(text);
    let msg = e.to_string();
    assert!(
        msg.contains("segment 1") && msg.contains("zero length") && msg.contains("curve.points[2]"),
        "{msg}"
    );
    let (l, c) = position_of(text, "[1, 0], [2, 0]");
    assert_eq!(e.position(), Some((l, c)), "{msg}");
    // Closed: the last point repeating the first.
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, 0], [1, 1], [0, 0]], \"closed\": true } }";
    let msg = read_err(text).to_string();
    assert!(
        msg.contains("zero length") && msg.contains("vertex 3 to vertex 0"),
        "{msg}"
    );
}

#[test]
fn too_few_vertices() {
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0]] }\n}";
    check(
        text,
        &["open curve needs at least 2 vertices, found 1"],
        "[[0, 0]]",
    );
    let text =
        "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0], [1, 0]], \"closed\": true }\n}";
    check(
        text,
        &["closed curve needs at least 3 vertices, found 2"],
        "[[0, 0], [1, 0]]",
    );
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"circle\", \"vertices\": 2, \"radius\": 1 }\n}";
    check(
        text,
        &["curve.vertices", "at least 3 vertices, found 2"],
        "2, \"radius\"",
    );
}

#[test]
fn vertex_indices_out_of_range() {
    let text = scene(
        "  \"constraints\": [\n    { \"vertex\": 0, \"fix\": [\"x\"] },\n    { \"vertex\": 4, \"fix\": [\"y\"] }\n  ]",
    );
    check(
        &text,
        &["constraints[1].vertex", "vertex 4", "4 vertices (0 to 3)"],
        "4, \"fix\": [\"y\"]",
    );
    let text = scene("  \"loads\": [ { \"vertex\": 9, \"force\": [0, 1] } ]");
    check(
        &text,
        &["loads[0].vertex", "vertex 9", "(0 to 3)"],
        "9, \"force\"",
    );
    let text = scene("  \"constraints\": [ { \"vertex\": -1, \"fix\": [\"x\"] } ]");
    check(&text, &["cannot be negative"], "-1");
}

#[test]
fn contradictory_constraints() {
    let text = scene(
        "  \"constraints\": [\n    { \"vertex\": 3, \"position\": [3, 1] },\n    { \"vertex\": 3, \"x\": 2.5 }\n  ]",
    );
    check(
        &text,
        &[
            "constraints[1]",
            "contradictory",
            "x of vertex 3",
            "3 and at 2.5",
        ],
        "{ \"vertex\": 3, \"x\"",
    );
    // fix holds at the rest position 0, the prescribed theta says 0.5.
    let text =
        scene("  \"constraints\": [ { \"vertex\": 0, \"fix\": [\"theta\"], \"theta\": 0.5 } ]");
    check(
        &text,
        &["contradictory", "theta of vertex 0", "`fix` holds"],
        "{ \"vertex\": 0",
    );
}

#[test]
fn non_positive_material() {
    for (field, value) in [("E", "0"), ("G", "-1"), ("A", "0.0"), ("I", "-3e-3")] {
        let text = scene(&format!("  \"material\": {{ \"{field}\": {value} }}"));
        check(
            &text,
            &[&format!("material.{field}"), "must be a positive number"],
            &format!("{value} }}"),
        );
    }
}

#[test]
fn unknown_fields_in_interpreted_objects_are_refused() {
    let text = scene("  \"constraints\": [ { \"vertex\": 1, \"postion\": [1, 1] } ]");
    check(
        &text,
        &["unknown field `postion`", "expected one of", "`position`"],
        "\"postion\"",
    );
    let text = scene("  \"material\": { \"E\": 2, \"nu\": 0.3 }");
    check(&text, &["unknown field `nu`"], "\"nu\"");
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"circle\", \"vertices\": 8, \"raduis\": 1 }\n}";
    check(text, &["unknown field `raduis`", "`radius`"], "\"raduis\"");
}

#[test]
fn unknown_names_and_misplaced_shape_parameters() {
    let text = scene("  \"model\": \"elastic\"");
    check(
        &text,
        &[
            "unknown model \"elastic\"",
            "\"nonlinear\", \"corotational\" or \"linear\"",
        ],
        "\"elastic\"",
    );
    let text = scene("  \"constraints\": [ { \"vertex\": 1, \"fix\": [\"x\", \"z\"] } ]");
    check(
        &text,
        &[
            "constraints[0].fix[1]",
            "\"z\"",
            "\"x\", \"y\" or \"theta\"",
        ],
        "\"z\"",
    );
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"hexagon\", \"vertices\": 8 }\n}";
    check(
        text,
        &["unknown variant `hexagon`", "`polygon`"],
        "\"hexagon\"",
    );
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"circle\", \"vertices\": 8, \"radius\": 1, \"to\": [1, 1] }\n}";
    check(text, &["curve.to", "a circle takes no `to`"], "[1, 1]");
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"star\", \"vertices\": 30, \"tips\": 4, \"outer\": 2, \"inner\": 1 }\n}";
    check(
        text,
        &["curve.vertices", "multiple of the 8 corners", "24 or 32"],
        "30",
    );
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"line\", \"vertices\": 5, \"to\": [1, 0], \"closed\": true }\n}";
    check(text, &["a line is always open"], "true");
    let text =
        "{\n  \"version\": 1,\n  \"curve\": { \"points\": [[0, 0], [1, 0]], \"radius\": 3 }\n}";
    check(text, &["`radius` is a shape parameter"], "3 }");
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"closed\": false }\n}";
    check(text, &["needs `points`"], "{ \"closed\"");
}

#[test]
fn state_of_the_wrong_size_and_wrong_version() {
    let text = scene(
        "  \"state\": { \"points\": [[0, 0], [1, 0], [2, 0], [3, 0]], \"theta\": [0, 0, 0] }",
    );
    check(
        &text,
        &["state.theta", "3 rotations", "4 vertices"],
        "[0, 0, 0]",
    );
    let text = "{\n  \"version\": 2,\n  \"curve\": { \"points\": [[0, 0], [1, 0]] }\n}";
    check(text, &["version 2", "reads version 1"], "2,");
}

#[test]
fn a_constraint_that_prescribes_nothing() {
    let text = scene("  \"constraints\": [ { \"vertex\": 2 } ]");
    check(
        &text,
        &["prescribes nothing", "`fix`, `position`"],
        "{ \"vertex\": 2 }",
    );
}

#[test]
fn not_utf8() {
    let mut bytes = b"{\n  \"version\": 1, \"x\": \"".to_vec();
    bytes.extend_from_slice(&[0xff, 0xfe]);
    let e = Scene::parse_bytes(&bytes).unwrap_err();
    assert!(e.to_string().contains("not UTF-8"), "{e}");
    assert_eq!(
        e.position(),
        Some((2, 23)),
        "the bad byte follows 22 characters"
    );
}
