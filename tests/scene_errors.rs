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
    // A scene parsed first and built later (Scene::parse or Scene::load,
    // then build) reports the same error at the same place.
    if let Ok(parsed) = Scene::parse(text) {
        match parsed.build() {
            Ok(_) => panic!("parse + build accepted what read refused: {msg}"),
            Err(later) => assert_eq!(later.to_string(), msg, "parse, then build"),
        }
    }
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
    check(text, &["expected", "no NaN or Infinity"], "Infinity");
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [NaN, 0]] } }";
    check(text, &["no NaN or Infinity"], "NaN");
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, -inf]] } }";
    check(text, &["no NaN or Infinity"], "-inf");
    // (a word that is no number, not said to be one)
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, x]] } }";
    let e = read_err(text);
    assert!(!e.to_string().contains("NaN"), "{e}");
}

/// A third number in a pair says what a pair is (serde_json says "trailing
/// characters"), and Rust's names of number types are not shown ("expected
/// usize"); text after the scene's object is still "trailing characters".
#[test]
fn a_third_number_in_a_pair_and_number_types_are_said_plainly() {
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, 0, 3]] } }";
    check(text, &["a third number", "a pair, [x, y]"], "3]]");
    let text = scene(r#"  "constraints": [ { "vertex": 1, "position": [1, 2, 3] } ]"#);
    check(&text, &["a third number"], "3] }");
    // one number a line, as jq and Python's indent write JSON
    let text = scene("  \"constraints\": [ { \"vertex\": 1, \"position\": [\n      1,\n      2,\n      3\n    ] } ]");
    check(&text, &["a third number"], "3\n");
    let text = scene(r#"  "constraints": [ { "vertex": 1.5, "fix": ["x"] } ]"#);
    check(&text, &["expected a whole number", "whole numbers"], "1.5");
    let text = "{ \"version\": \"1\", \"curve\": { \"points\": [[0, 0], [1, 0]] } }";
    check(text, &["string \"1\", expected a whole number, 0 or more"], "\"1\"");
    for text in [text.to_string(), scene(r#"  "constraints": [ { "vertex": 1.5, "fix": ["x"] } ]"#)] {
        let msg = read_err(&text).to_string();
        assert!(!msg.contains("usize") && !msg.contains("u32") && !msg.contains("f64"), "{msg}");
    }
    let text = "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, 0]] } } {}";
    let msg = read_err(text).to_string();
    assert!(msg.contains("trailing characters") && !msg.contains("third"), "{msg}");
}

/// A value of the wrong type or an unknown name found while reading names
/// its field, as the errors found after reading do (`curve.shape: unknown
/// variant`); an error about a whole object names the object, and one
/// about the scene itself names nothing.
#[test]
fn reading_errors_name_the_field() {
    let named = |text: &str, path: &str| {
        let msg = read_err(text).to_string();
        let (line, column) = read_err(text).position().unwrap_or_else(|| panic!("no position in {msg:?}"));
        let prefix = format!("line {line}, column {column}: {path}");
        assert!(msg.starts_with(&prefix), "{msg:?} does not start with {prefix:?}");
        msg
    };
    named("{ \"version\": \"1\", \"curve\": { \"points\": [[0, 0], [1, 0]] } }", "version: invalid type");
    named("{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"heart\", \"vertices\": 8 }\n}", "curve.shape: unknown variant `heart`");
    named(&scene("  \"material\": { \"E\": \"2\" }"), "material.E: invalid type: string");
    named(&scene("  \"constraints\": [ { \"vertex\": 0, \"fix\": [\"x\"] }, { \"vertex\": 1.5, \"fix\": [\"x\"] } ]"), "constraints[1].vertex: invalid type: floating point");
    named(&scene("  \"constraints\": [ { \"vertex\": 1, \"postion\": [1, 1] } ]"), "constraints[0]: unknown field `postion`");
    named(&scene("  \"loads\": [ { \"vertex\": 1, \"force\": [1] } ]"), "loads[0].force: invalid length 1");
    named("{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"line\", \"from\": [0, 0], \"to\": true }\n}", "curve.to: invalid type: boolean");
    // deep in a long list: the point, and its coordinate
    let points: Vec<String> = (0..3000).map(|i| if i == 1234 { "[1234, \"0\"]".to_string() } else { format!("[{i}, 0]") }).collect();
    let text = format!("{{\n  \"version\": 1,\n  \"curve\": {{ \"points\": [[0, 0], [1, 0]] }},\n  \"state\": {{ \"points\": [{}], \"theta\": [] }}\n}}", points.join(", "));
    named(&text, "state.points[1234][1]: invalid type: string \"0\"");
    // the scene itself: no field to name
    let msg = named("{ \"version\": 1 }", "missing field `curve`");
    assert!(!msg.contains("version:"), "{msg}");
    // a value of the wrong type is pointed at where it starts (serde_json
    // points at the last character it read), as errors after reading are
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"line\", \"vertices\": \"11\", \"to\": [1, 0] }\n}";
    let msg = named(text, "curve.vertices: invalid type: string \"11\"");
    assert!(msg.contains("write numbers without quotes") && !msg.contains("NaN"), "{msg}");
    assert_eq!(read_err(text).position(), Some(position_of(text, "\"11\"")));
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"heart\", \"vertices\": 8 }\n}";
    assert_eq!(read_err(text).position(), Some(position_of(text, "\"heart\"")));
    // (Rust's word for a list)
    named(&scene("  \"constraints\": [ { \"vertex\": 1, \"fix\": \"x\" } ]"), "constraints[0].fix: invalid type: string \"x\", expected a list, [...]");
    // a field missing after reading: at the object that lacks it
    let text = "{\n  \"version\": 1,\n  \"curve\": { \"shape\": \"line\", \"vertices\": 5 }\n}";
    let e = read_err(text);
    assert!(e.to_string().contains("curve.to"), "{e}");
    assert_eq!(e.position(), Some(position_of(text, "{ \"shape\"")), "{e}");
    // a file holding a list: column 1, not 0
    assert_eq!(read_err("[]").position(), Some((1, 1)));
    // a list or an object where a number or a pair goes (serde_json stops
    // before it): the value, not its container
    let text = "{\n  \"version\": 1,\n  \"curve\": {\n    \"shape\": \"circle\",\n    \"vertices\": 8,\n    \"radius\": [10]\n  }\n}";
    named(text, "curve.radius: invalid type: sequence");
    assert_eq!(read_err(text).position(), Some(position_of(text, "[10]")));
    let text = scene("  \"constraints\": [ { \"vertex\": 1, \"position\": {\"x\": 0, \"y\": 0} } ]");
    named(&text, "constraints[0].position: invalid type: map");
    assert_eq!(read_err(&text).position(), Some(position_of(&text, "{\"x\"")));
    // text of several bytes a character before the error, on its line, and
    // CRLF line breaks: columns in characters, the field still found
    for title in ["日本語の橋梁", "Brücke"] {
        let text = format!("{{\"title\": \"{title}\", \"version\": 1, \"curve\": {{\"shape\": \"line\", \"vertices\": \"41\", \"to\": [40, 0]}}}}");
        named(&text, "curve.vertices: invalid type: string \"41\"");
        assert_eq!(read_err(&text).position(), Some(position_of(&text, "\"41\"")), "{title}");
        let text = format!("{{\"title\": \"{title}\", \"version\": 1, \"curve\": {{ \"points\": [[0, 0], [1, 0]] }}, \"constraints\": [{{\"vertex\": 9, \"fix\": [\"x\"]}}]}}");
        let e = read_err(&text);
        assert!(e.to_string().contains("constraints[0].vertex"), "{e}");
        assert_eq!(e.position(), Some(position_of(&text, "9, \"fix\"")), "{title}: a build error's column in characters too");
    }
    let text = "{\r\n  \"version\": 1,\r\n  \"curve\": { \"shape\": \"heart\", \"vertices\": 8 }\r\n}\r\n";
    named(text, "curve.shape: unknown variant");
    assert_eq!(read_err(text).position(), Some(position_of(text, "\"heart\"")));
}

/// An empty file, or one holding a JSON value other than an object, says
/// what it holds and what a scene is, rather than serde_json's "EOF while
/// parsing a value" at column 0 or "expected struct Scene".
#[test]
fn an_empty_file_or_a_file_that_is_not_an_object_says_so() {
    for text in ["", "  \n\t\n"] {
        let msg = read_err(text).to_string();
        assert!(msg.starts_with("the file is empty") && msg.contains("JSON object"), "{msg}");
    }
    for (text, holds) in [("[1, 2]", "a list"), ("\"hello\"", "string \"hello\""), ("5", "integer `5`"), ("null", "null")] {
        let msg = read_err(text).to_string();
        assert!(msg.contains(&format!("the file holds {holds}, not a scene")) && !msg.contains("struct Scene"), "{text}: {msg}");
    }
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

/// Two neighbours held at one point: refused, naming the constraint.
#[test]
fn neighbours_held_at_one_point() {
    let text = scene("  \"constraints\": [\n    { \"vertex\": 1, \"position\": [1, 1] },\n    { \"vertex\": 2, \"position\": [1, 1] }\n  ]");
    check(&text, &["constraints[1]", "vertices 1 and 2 at the same point"], "{ \"vertex\": 2");
    // named by a constraint that holds a position, not a later rotation's
    let text = scene("  \"constraints\": [\n    { \"vertex\": 1, \"position\": [1, 1] },\n    { \"vertex\": 2, \"x\": 1, \"y\": 1 },\n    { \"vertex\": 1, \"theta\": 0 }\n  ]");
    check(&text, &["constraints[1]", "vertices 1 and 2 at the same point"], "{ \"vertex\": 2");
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
            "(drop one of the two)",
        ],
        "{ \"vertex\": 3, \"x\"",
    );
    // (no `fix` in sight: no word of it, found by a newcomer; nor a fix of
    // another dof, a reviewer's)
    assert!(!read_err(&text).to_string().contains("`fix`"), "{}", read_err(&text));
    let other = scene("  \"constraints\": [ { \"vertex\": 3, \"fix\": [\"theta\"], \"position\": [3, 1] }, { \"vertex\": 3, \"x\": 2.5 } ]");
    let e = read_err(&other).to_string();
    assert!(e.contains("(drop one of the two)") && !e.contains("`fix`"), "{e}");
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

/// A required top-level field misspelt (`"Curve"`) is named with the
/// field it resembles, where serde_json says only that `curve` is missing
/// (found by a newcomer: `"constraint"` had a did-you-mean, `"Curve"` none).
#[test]
fn a_missing_field_names_the_misspelt_key_beside_it() {
    let e = read_err("{\"version\": 1, \"Curve\": {\"points\": [[0, 0], [1, 0]]}}").to_string();
    assert!(e.contains("missing field `curve` (the scene has `Curve`: did you mean `curve`?)"), "{e}");
    let e = read_err("{\"version\": 1, \"shape\": {\"points\": [[0, 0], [1, 0]]}}").to_string();
    assert!(e.contains("missing field `curve`") && !e.contains("did you mean"), "nothing near: {e}");
    // (a reviewer's) a field missing inside is not a top-level one
    let e = read_err(&scene("  \"Vertex\": 3, \"loads\": [ { \"force\": [0, 1] } ]")).to_string();
    assert!(e.contains("missing field `vertex`") && !e.contains("did you mean"), "{e}");
}

/// A dof named twice in `fix` (a typo for `["x", "y"]`, most likely) is
/// refused at the second, where it was accepted without a word.
#[test]
fn a_dof_named_twice_in_fix() {
    let text = scene("  \"constraints\": [ { \"vertex\": 2, \"fix\": [\"x\", \"theta\", \"x\"] } ]");
    check(&text, &["constraints[0].fix[2]", "\"x\" is named twice in \"fix\""], "\"x\"] }");
    let text = scene("  \"constraints\": [ { \"vertex\": 2, \"fix\": [\"x\", \"y\", \"theta\"] } ]");
    assert!(Scene::read(&text).is_ok());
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

/// Writes `text` to a scene file and loads it (`Scene::load`, no build).
fn load_text(name: &str, text: &str) -> Scene {
    let dir = std::env::temp_dir().join(format!("flexcurve-scene-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{name} does not load: {e}"));
    let _ = std::fs::remove_file(&path);
    scene
}

/// `Scene::load` then `build`: the error, with its position.
fn load_then_build_err(name: &str, text: &str) -> (String, (usize, usize)) {
    let e = match load_text(name, text).build() {
        Ok(_) => panic!("{name} built:\n{text}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    let at = e.position().unwrap_or_else(|| panic!("{name}: no position in {msg:?}"));
    assert!(msg.starts_with(&format!("line {}, column {}: ", at.0, at.1)), "{msg}");
    (msg, at)
}

#[test]
fn errors_of_build_after_load_carry_line_and_column() {
    // A constraint's vertex out of range: at the index.
    let text = scene(
        "  \"constraints\": [\n    { \"vertex\": 0, \"fix\": [\"x\"] },\n    { \"vertex\": 7, \"fix\": [\"y\"] }\n  ]",
    );
    let (msg, at) = load_then_build_err("range.json", &text);
    assert!(msg.contains("constraints[1].vertex") && msg.contains("vertex 7"), "{msg}");
    assert_eq!(at, position_of(&text, "7, \"fix\": [\"y\"]"), "{msg}");

    // A contradictory constraint: at the entry that contradicts.
    let text = scene(
        "  \"constraints\": [\n    { \"vertex\": 2, \"position\": [2, 1] },\n    { \"vertex\": 2, \"y\": -1 }\n  ]",
    );
    let (msg, at) = load_then_build_err("contradiction.json", &text);
    assert!(msg.contains("constraints[1]") && msg.contains("contradictory"), "{msg}");
    assert_eq!(at, position_of(&text, "{ \"vertex\": 2, \"y\""), "{msg}");

    // A zero-length segment: at the point that repeats its predecessor.
    let text = "{\n  \"version\": 1,\n  \"curve\": {\n    \"points\": [[0, 0], [1, 0],\n      [2, 0], [2, 0]]\n  }\n}";
    let (msg, at) = load_then_build_err("zero.json", text);
    assert!(msg.contains("zero length") && msg.contains("curve.points[3]"), "{msg}");
    assert_eq!(at, (5, 15), "{msg}");
    assert_eq!(at, position_of(text, "[2, 0]]"), "{msg}");

    // A load's vertex out of range.
    let text = scene("  \"loads\": [ { \"vertex\": 12, \"moment\": 1 } ]");
    let (msg, at) = load_then_build_err("load.json", &text);
    assert!(msg.contains("loads[0].vertex"), "{msg}");
    assert_eq!(at, position_of(&text, "12, \"moment\""), "{msg}");
}

#[test]
fn a_scene_changed_after_loading_names_the_field_without_a_stale_position() {
    // The text no longer describes the scene: a position taken from it could
    // point at the wrong place, so the error names the field only.
    let text = scene("  \"constraints\": [ { \"vertex\": 0, \"fix\": [\"x\", \"y\"] } ]");
    let mut s = load_text("changed.json", &text);
    s.build().expect("the scene as written is valid");
    s.constraints[0].vertex = 9;
    let e = s.build().unwrap_err();
    assert_eq!(e.position(), None, "{e}");
    assert!(e.to_string().starts_with("constraints[0].vertex: "), "{e}");
    // Changed back, the text describes it again (and a clone keeps the text).
    s.constraints[0].vertex = 0;
    let mut t = s.clone();
    t.build().unwrap();
    t.loads.clear();
    t.constraints[0].fix = Some(vec!["z".into()]);
    let e = t.build().unwrap_err();
    assert_eq!(e.position(), None, "{e}");
    let e = load_text("changed2.json", &text.replace("\"y\"]", "\"z\"]")).build().unwrap_err();
    assert_eq!(e.position(), Some(position_of(&text.replace("\"y\"]", "\"z\"]"), "\"z\"")), "{e}");
}

/// A shape whose finite sizes make its points overflow says so at the
/// shape, naming its sizes (it blamed "curve point 0" as not a number).
#[test]
fn a_shape_too_large_for_floating_point_says_so() {
    for amplitude in ["1e200", "1e308"] {
        let text = format!("{{\n  \"version\": 1,\n  \"curve\": {{ \"shape\": \"sine\", \"vertices\": 81, \"length\": 80, \"amplitude\": {amplitude} }}\n}}");
        check(&text, &["overflow", "amplitude", "too large"], "\"sine\"");
    }
}
