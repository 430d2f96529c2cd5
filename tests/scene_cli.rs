//! `flexcurve solve` on good and bad scene files, through the real binary:
//! bad input exits non-zero with a message naming the problem (and its
//! line and column), never a panic; good input writes a result that reads
//! back as a scene.

use std::path::PathBuf;
use std::process::Command;

use flexcurve::scene::Scene;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexcurve-scene-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn solve(name: &str, text: &[u8]) -> (bool, String, String) {
    let path = dir().join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .arg("solve")
        .arg(&path)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_files_exit_non_zero_and_say_why() {
    let curve = r#""curve": { "points": [[0, 0], [1, 0], [2, 0]] }"#;
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "malformed.json",
            "{ \"version\": 1, \"curve\": ".into(),
            vec!["line 1", "EOF"],
        ),
        (
            "huge.json",
            format!(
                "{{ \"version\": 1, {curve}, \"loads\": [{{ \"vertex\": 1, \"moment\": 1e999 }}] }}"
            ),
            vec!["line 1, column", "finite"],
        ),
        (
            "nan.json",
            format!(
                "{{ \"version\": 1, {curve}, \"loads\": [{{ \"vertex\": 1, \"moment\": \"NaN\" }}] }}"
            ),
            vec!["NaN"],
        ),
        (
            "zero.json",
            "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [0, 0]] } }".into(),
            vec!["zero length", "repeated point"],
        ),
        (
            "few.json",
            "{ \"version\": 1, \"curve\": { \"points\": [[0, 0]] } }".into(),
            vec!["at least 2 vertices"],
        ),
        (
            "few_closed.json",
            "{ \"version\": 1, \"curve\": { \"points\": [[0, 0], [1, 0]], \"closed\": true } }"
                .into(),
            vec!["at least 3 vertices"],
        ),
        (
            "range.json",
            format!(
                "{{ \"version\": 1, {curve}, \"constraints\": [{{ \"vertex\": 3, \"fix\": [\"x\"] }}] }}"
            ),
            vec!["constraints[0].vertex", "vertex 3", "3 vertices"],
        ),
        (
            "contra.json",
            format!(
                "{{ \"version\": 1, {curve}, \"constraints\": [{{ \"vertex\": 2, \"fix\": [\"x\"], \"x\": 5 }}] }}"
            ),
            vec!["contradictory", "x of vertex 2"],
        ),
        (
            "material.json",
            format!("{{ \"version\": 1, {curve}, \"material\": {{ \"I\": 0 }} }}"),
            vec!["material.I", "positive"],
        ),
        (
            "unknown.json",
            format!(
                "{{ \"version\": 1, {curve}, \"constraints\": [{{ \"vertex\": 2, \"positon\": [1, 1] }}] }}"
            ),
            vec!["unknown field `positon`"],
        ),
        // (the solver's refusals are named by the scene too)
        (
            "unbalanced.json",
            format!("{{ \"version\": 1, {curve}, \"loads\": [{{ \"vertex\": 2, \"moment\": 0.5 }}] }}"),
            vec!["unbalanced.json: the loads push the curve along a free rigid rotation"],
        ),
    ];
    for (name, text, says) in cases {
        let (ok, stdout, stderr) = solve(name, text.as_bytes());
        assert!(!ok, "{name} was accepted: {stdout}");
        assert!(stdout.is_empty(), "{name}: nothing on stdout");
        assert!(!stderr.contains("panicked"), "{name} panicked: {stderr}");
        assert!(stderr.starts_with("error: "), "{name}: {stderr}");
        assert!(
            stderr.contains(name),
            "{name}: the message names the file: {stderr}"
        );
        for s in says {
            assert!(stderr.contains(s), "{name}: {stderr:?} lacks {s:?}");
        }
    }
    let (ok, _, stderr) = solve("binary.json", &[0x7b, 0xff, 0x00, 0x9c]);
    assert!(!ok && stderr.contains("not UTF-8"), "{stderr}");
    let missing = Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["solve", "/nonexistent/scene.json"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.json"));
}

#[test]
fn a_good_scene_solves_deterministically_and_its_result_reads_back() {
    let text = r#"{
  "version": 1,
  "title": "kept",
  "curve": { "shape": "line", "vertices": 11, "to": [10, 0] },
  "constraints": [ { "vertex": 0, "fix": ["x", "y", "theta"] }, { "vertex": 10, "position": [8, 4] } ]
}"#;
    let (ok, first, stderr) = solve("good.json", text.as_bytes());
    assert!(ok, "{stderr}");
    let (_, second, _) = solve("good.json", text.as_bytes());
    assert_eq!(first, second, "byte-identical output");
    let (scene, loaded) = Scene::read(&first).unwrap();
    assert_eq!(scene.extra["title"], "kept");
    let report = scene.report.as_ref().unwrap();
    assert!(report.converged);
    // standard error says what the report says (the result is on standard output)
    let said = format!("good.json: converged, {} Newton iterations", report.iterations);
    assert!(stderr.contains(&said) && stderr.contains("residual "), "{stderr}");
    assert!(!stderr.contains("wrote"), "{stderr}");
    assert_eq!(
        loaded.state.point(10),
        flexcurve::model::Point::new(8.0, 4.0)
    );
    // Solving the result again (it starts from its state) changes no digit.
    let (ok, third, stderr) = solve("result.json", first.as_bytes());
    assert!(ok, "{stderr}");
    let again = Scene::parse(&third).unwrap();
    let drift = again
        .state
        .as_ref()
        .unwrap()
        .points
        .iter()
        .zip(&scene.state.as_ref().unwrap().points)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    assert!(drift < 1e-9, "{drift}");

    // --out writes the same bytes to a file.
    let out = dir().join("out.json");
    let status = Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args([
            "solve",
            dir().join("good.json").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(status.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), first);
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(stderr.contains(&format!("; wrote {}", out.display())), "{stderr}");
}

/// A command whose standard output is closed early (`flexcurve bench |
/// head -3`) ends with an error that says so, not with a panic (a panic
/// exits with 101).
#[test]
fn a_closed_standard_output_is_an_error_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexcurve"))
        .args(["bench", "--steps", "1", "--max-vertices", "1000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // (the reading end closes before the figures are written)
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: standard output"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `-o -` writes standard output, as `-` reads standard input for a key
/// script (it wrote a file named `-`); a missing scene is named once.
#[test]
fn a_dash_output_is_standard_output_and_a_missing_scene_is_named_once() {
    let dir = std::env::temp_dir().join(format!("flexcurve-dash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig1.json");
    for args in [vec!["solve", scene.to_str().unwrap(), "-o", "-"], vec!["export", scene.to_str().unwrap(), "-o", "-"]] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve")).args(&args).current_dir(&dir).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(!out.stdout.is_empty(), "{args:?} wrote nothing to standard output");
        assert!(!dir.join("-").exists(), "{args:?} wrote a file named -");
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flexcurve")).args(["solve", "nosuch.json"]).current_dir(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.matches("nosuch.json").count() == 1, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A first argument that is neither a subcommand nor a file, but within
/// two edits of a subcommand, followed by another argument, is taken for
/// a typo of it (`flexcurve slove a.json` said "the subcommand 'a.json'
/// cannot be used with '[SCENE]'"). Alone (or with options), it is a new
/// scene's name as any other, the status line asking (seen in the pty
/// tests); an existing file or a name with an extension is never taken
/// for one.
#[test]
fn a_mistyped_subcommand_is_named_with_the_one_meant() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_flexcurve")).current_dir(dir()).args(args).stdin(std::process::Stdio::null()).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    for (args, meant) in [(&["slove", "a.json"][..], "solve"), (&["ply", "a.json", "b.keys"][..], "play"), (&["expot", "x.json"][..], "export"), (&["bnech", "x"][..], "bench")] {
        let (code, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("{} is neither a subcommand nor a file: did you mean `flexcurve {meant}`?", args[0])), "{args:?}: {err}");
        assert!(!dir().join(args[0]).exists(), "nothing written");
    }
    // alone or with options, an existing file of a typo's name, a name with
    // an extension within two edits (ply.j): the editor (no terminal here)
    std::fs::write(dir().join("slove"), "").unwrap();
    for args in [&["slove"][..], &["bend", "--record", "b.keys"][..], &["ply.j", "x.json"][..], &["slove", "x.json"][..]] {
        let (code, err) = run(args);
        assert!(!err.contains("neither a subcommand"), "{args:?}: {err}");
        let _ = code;
    }
    let (code, err) = run(&["bend"]);
    assert!(code == Some(1) && err.contains("the editor needs a terminal"), "{err}");
}

/// A top-level field that looks like a misspelt one of the format is kept
/// (unknown top-level fields are a tool's own data) but warned of on
/// standard error, naming the field meant; the solve goes on, the
/// constraints it would have held missing. Tools' own names are not.
#[test]
fn a_misspelt_top_level_field_is_warned_of() {
    let text = r#"{ "version": 1, "curve": { "shape": "line", "vertices": 5, "to": [4, 0] },
        "constraint": [ { "vertex": 0, "fix": ["x", "y", "theta"] } ], "Modle": "linear",
        "title": "a rod", "source": { "svg": "a.svg" }, "notes": "kept" }"#;
    let (ok, out, err) = solve("misspelt.json", text.as_bytes());
    assert!(ok, "{err}");
    assert!(err.contains("`constraint` is not a field flexcurve reads") && err.contains("did you mean `constraints`?"), "{err}");
    assert!(err.contains("`Modle`") && err.contains("did you mean `model`?"), "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("warning:")).count(), 2, "{err}");
    let result = Scene::parse(&out).unwrap();
    assert!(result.extra.contains_key("constraint") && result.extra.contains_key("title"), "kept as written");
    // near misses and words a tool may use (in the library: no file needed)
    let with = |key: &str| Scene::parse(&format!("{{ \"version\": 1, \"curve\": {{ \"points\": [[0, 0], [1, 0]] }}, \"{key}\": 1 }}")).unwrap().near_misses();
    for (key, meant) in [("Loads", "loads"), ("load", "loads"), ("modle", "model"), ("materail", "material"), ("versoin", "version"), ("constrains", "constraints"), ("CURVE", "curve")] {
        assert_eq!(with(key), vec![(key.to_string(), meant)], "{key}");
    }
    for key in ["mode", "modal", "modes", "stats", "repo", "export", "import", "session", "person", "vision", "title", "source", "notes", "curves2"] {
        assert_eq!(with(key), vec![], "{key}");
    }
}

/// Angles that look like degrees (an arc's `end` of 90, a shape turned by
/// 45, a prescribed rotation of 45) are warned of, naming the field, the
/// solve going on (found by a newcomer: a quarter arc of 10 vertices came
/// out 14 turns long without a word); a turn or two are real and not.
#[test]
fn angles_that_look_like_degrees_are_warned_of() {
    let text = r#"{ "version": 1, "curve": { "shape": "arc", "vertices": 10, "radius": 5, "end": 90 },
        "constraints": [ { "vertex": 0, "theta": 45 }, { "vertex": 9, "theta": 12.5 } ] }"#;
    let (ok, _, err) = solve("degrees.json", text.as_bytes());
    assert!(ok, "{err}");
    assert!(err.contains("curve: the arc sweeps 14.3 turns") && err.contains("angles are in radians"), "{err}");
    assert!(err.contains("constraints[0].theta 45 is 7.2 turns"), "{err}");
    assert!(!err.contains("constraints[1]"), "two turns are real: {err}");
    let lib = |text: &str| Scene::parse(text).unwrap().angle_slips();
    assert_eq!(lib(r#"{ "version": 1, "curve": { "shape": "arc", "vertices": 10, "radius": 5, "start": -3, "end": 3 } }"#), Vec::<String>::new());
    // (a reviewer's) a full circle in rounded numbers, and a saved result's
    // twist past two turns (the editor rolls the paper's figure 3 so far)
    assert_eq!(lib(r#"{ "version": 1, "curve": { "shape": "arc", "vertices": 10, "radius": 5, "end": 6.2832 } }"#), Vec::<String>::new());
    let saved = r#"{ "version": 1, "curve": { "points": [[0, 0], [1, 0]] }, "constraints": [ { "vertex": 1, "theta": 14.6 } ],
        "state": { "points": [[0, 0], [1, 0]], "theta": [0, 14.6] } }"#;
    assert_eq!(lib(saved), Vec::<String>::new());
    let turned = lib(r#"{ "version": 1, "curve": { "shape": "star", "tips": 5, "outer": 2, "inner": 1, "vertices": 10, "rotation": 45 } }"#);
    assert!(turned.len() == 1 && turned[0].starts_with("curve.rotation 45"), "{turned:?}");
}

/// A load on held dofs only (a force where the position is prescribed, a
/// moment where the rotation is) bends nothing: the solve says so on
/// standard error, naming the load; a load with a free part is not named.
#[test]
fn a_load_the_supports_take_is_warned_of() {
    let text = r#"{ "version": 1, "curve": { "shape": "line", "vertices": 5, "to": [4, 0] },
        "constraints": [ { "vertex": 0, "fix": ["x", "y", "theta"] }, { "vertex": 2, "position": [2, 0] }, { "vertex": 3, "x": 3 } ],
        "loads": [ { "vertex": 2, "force": [0, -1] }, { "vertex": 0, "moment": 1 }, { "vertex": 3, "force": [1, 1] }, { "vertex": 3, "force": [1, 0] } ] }"#;
    let (ok, _, err) = solve("idle.json", text.as_bytes());
    assert!(ok, "{err}");
    let named: Vec<&str> = err.lines().filter(|l| l.contains("the support takes it")).collect();
    assert_eq!(named.len(), 3, "{err}");
    assert!(named[0].contains("loads[0] acts on vertex 2") && named[1].contains("loads[1] acts on vertex 0") && named[2].contains("loads[3]"), "{err}");
}
