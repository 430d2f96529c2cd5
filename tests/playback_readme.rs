//! The README's "Key scripts" section stays true: every key and directive
//! in its tables parses, its example script plays, and its library example
//! is this file's `lifting_the_free_end` test, word for word.

use flexcurve::playback::{self, Script, Step};
use flexcurve::{app, playback::script};

fn section() -> String {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("<!-- key-scripts:begin").expect("README has the key-scripts section");
    let end = readme.find("<!-- key-scripts:end -->").expect("the section is closed");
    readme[start..end].to_string()
}

/// The backticked items of the first column of the table rows that follow
/// a header starting with `header`.
fn first_column(section: &str, header: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in section.lines() {
        if line.starts_with(header) {
            inside = true;
            continue;
        }
        if inside {
            if !line.starts_with('|') {
                break;
            }
            if line.starts_with("|---") {
                continue;
            }
            let cell = line.trim_start_matches('|').split(" | ").next().unwrap();
            out.extend(cell.split('`').skip(1).step_by(2).map(str::to_string));
        }
    }
    assert!(!out.is_empty(), "no table under {header}");
    out
}

#[test]
fn every_key_in_the_notation_table_parses() {
    let keys = first_column(&section(), "| Write | Means |");
    for k in &keys {
        if k.starts_with('#') {
            assert!(Script::parse(k).unwrap().is_empty(), "{k} is a comment");
            continue;
        }
        let s = Script::parse(k).unwrap_or_else(|e| panic!("README key `{k}`: {e}"));
        assert!(!s.is_empty(), "{k}");
        assert!(s.steps().iter().all(|st| matches!(st, Step::Event(_))), "{k}");
    }
    // The table's claims about equivalences hold.
    let same = |a: &str, b: &str| assert_eq!(Script::parse(a).unwrap().steps(), Script::parse(b).unwrap().steps(), "{a} vs {b}");
    same("<C-R>", "<C-r>");
    same("<S-a>", "A");
    same("<Enter>", "<CR>");
    same("<M-x>", "<A-x>");
    same("<S-C-Up>", "<C-S-Up>");
    same("<Char-65>", "A");
    same("<lt><Hash><At><Space>", "<Char-60><Char-35><Char-64><Char-32>");
    assert_eq!(Script::parse("10l").unwrap().len(), 3);
}

#[test]
fn every_directive_in_the_table_parses() {
    let directives = first_column(&section(), "| Directive | Means |");
    for d in directives.iter().filter(|d| d.starts_with('@')) {
        let concrete = d
            .replace("COLS ROWS", "100 30")
            .replace("COL ROW", "12 6")
            .replace("NAME", "here");
        for variant in [concrete.replace(" [BUTTON]", ""), concrete.replace("[BUTTON]", "right")] {
            if variant.contains('[') {
                continue;
            }
            // `@cancel` follows the event whose solve it cancels.
            let (text, steps) = if variant == "@cancel" { ("k\n@cancel".to_string(), 2) } else { (variant.clone(), 1) };
            let s = Script::parse(&text).unwrap_or_else(|e| panic!("README directive `{variant}`: {e}"));
            assert_eq!(s.len(), steps, "{variant}");
        }
    }
    // A directive with a key kind the table does not list is refused.
    assert!(Script::parse("@mouse click 1 2").is_err());
}

#[test]
fn the_example_script_plays() {
    let sec = section();
    let start = sec.find("```text\n").expect("an example script") + "```text\n".len();
    let text = &sec[start..start + sec[start..].find("```").unwrap()];
    let out = playback::run(app::default_scene(), text, (80, 24)).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let names: Vec<&str> = out.frames.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["start", "pinned", "help"]);
    // (without an error: its press used to miss every vertex, and its drag did nothing)
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    let dragged = out.final_scene.constraints.iter().any(|c| c.vertex == 20 && (c.position.is_some() || c.x.is_some()));
    assert!(dragged, "vertex 20 dragged to a prescribed position: {:?}", out.final_scene.constraints);
    assert!(out.frames[2].1.contains("help"), "{}", out.frames[2].1);
}

#[test]
fn the_limits_the_readme_states_are_the_code_s() {
    let sec = section();
    assert!(sec.contains(&format!("at most {} steps", script::MAX_STEPS)));
    assert!(sec.contains(&format!("and {} snapshots", script::MAX_SNAPSHOTS)));
    assert!(sec.contains(&format!("(1 to {} each)", script::MAX_SIZE)));
    assert!(sec.contains(&format!("caps a count at {}", app::keymap::MAX_COUNT)));
    assert_eq!(flexcurve::cli::play::MAX_SCRIPT_BYTES, 16 << 20);
    assert!(sec.contains("at most 16 MiB"));
}

#[test]
fn the_library_example_is_this_test() {
    let me = include_str!("playback_readme.rs");
    let start = me.rfind("// README example begins\n").unwrap() + "// README example begins\n".len();
    let end = me.rfind("// README example ends").unwrap();
    let example = format!("use flexcurve::{{app, playback}};\n\n{}", &me[start..end]);
    assert!(section().contains(&format!("```rust\n{example}```")), "the README's rust example differs from:\n{example}");
}

// README example begins
#[test]
fn lifting_the_free_end() {
    let script = "@snapshot start\n5k\n@snapshot lifted";
    let out = playback::run(app::default_scene(), script, (80, 24)).unwrap();
    for (name, screen) in &out.frames {
        insta::assert_snapshot!(name.as_str(), playback::stable_screen(screen));
    }
    // Floats rounded and Newton counts masked: stable across platforms.
    insta::assert_snapshot!("state", playback::stable_state(&out.final_scene));
}
// README example ends
