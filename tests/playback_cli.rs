//! `flexcurve play`: the binary replays a key script headless, writes the
//! final scene atomically, prints the screen, and is byte-for-byte
//! deterministic.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use flexcurve::playback;
use flexcurve::scene::Scene;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_flexcurve"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexcurve-playback-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn ok(out: Output) -> Output {
    assert!(out.status.success(), "exit {:?}\nstderr: {}", out.status, String::from_utf8_lossy(&out.stderr));
    out
}

const SCENE: &str = "tests/scripts/closed.json";
const KEYS: &str = "tests/scripts/closed.keys";

#[test]
fn play_writes_the_final_scene_and_is_byte_identical_across_runs() {
    let (a, b) = (tmp("a.json"), tmp("b.json"));
    for p in [&a, &b] {
        ok(bin().args(["play", SCENE, KEYS, "--out"]).arg(p).output().unwrap());
    }
    let (ja, jb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ja, jb, "two runs must write identical bytes");
    // It is the library's playback result, in the scene format.
    let scene = Scene::load(Path::new(SCENE)).unwrap();
    let text = std::fs::read_to_string(KEYS).unwrap();
    let lib = playback::run(scene, text.as_str(), (80, 24)).unwrap();
    assert_eq!(String::from_utf8(ja).unwrap(), lib.final_scene.to_json());
    let back = Scene::load(&a).unwrap();
    assert!(back.state.is_some() && back.report.is_some(), "the result format has state and report");
}

#[test]
fn screen_prints_the_final_screen_at_the_given_size() {
    let run = || ok(bin().args(["play", SCENE, KEYS, "--screen", "--size", "60x20"]).output().unwrap()).stdout;
    let (first, second) = (run(), run());
    assert_eq!(first, second);
    let screen = String::from_utf8(first).unwrap();
    assert_eq!(screen.lines().count(), 20);
    assert!(screen.lines().all(|l| l.chars().count() <= 60));
    let scene = Scene::load(Path::new(SCENE)).unwrap();
    let lib = playback::run(scene, std::fs::read_to_string(KEYS).unwrap().as_str(), (60, 20)).unwrap();
    assert_eq!(screen, lib.final_screen);
    assert!(screen.contains("timoshenko"), "{screen}");
}

/// `--snapshots DIR` writes each `@snapshot NAME` screen to DIR/NAME.txt,
/// the library's frames exactly, making the directory; a script without
/// snapshots writes none and says so.
#[test]
fn snapshots_are_written_to_a_directory() {
    let dir = tmp("snaps").join("made");
    let _ = std::fs::remove_dir_all(&dir);
    let script = "@snapshot start\n5k\n@snapshot lifted\n";
    let keys = tmp("snaps.keys");
    std::fs::write(&keys, script).unwrap();
    ok(bin().args(["play", SCENE]).arg(&keys).arg("--snapshots").arg(&dir).args(["--out", "-", "--size", "60x20"]).output().unwrap());
    let lib = playback::run(Scene::load(Path::new(SCENE)).unwrap(), script, (60, 20)).unwrap();
    assert_eq!(lib.frames.len(), 2);
    for (name, screen) in &lib.frames {
        assert_eq!(&std::fs::read_to_string(dir.join(format!("{name}.txt"))).unwrap(), screen, "{name}");
    }
    assert_ne!(lib.frames[0].1, lib.frames[1].1, "two different screens");
    // a snapshot named as an input is refused, nothing written
    let clash = tmp("start.txt");
    std::fs::write(&clash, "@snapshot start\n5k\n").unwrap();
    let out = bin().args(["play", SCENE]).arg(&clash).arg("--snapshots").arg(clash.parent().unwrap()).args(["--out", "-"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--snapshots would write"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(&clash).unwrap(), "@snapshot start\n5k\n");
    // a file where the directory should be: said so (it said only "File exists")
    let file = tmp("snaps-file.json");
    std::fs::write(&file, "{}").unwrap();
    let out = bin().args(["play", SCENE]).arg(&keys).arg("--snapshots").arg(&file).args(["--out", "-"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not a directory"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "{}");
    let none = tmp("none.keys");
    std::fs::write(&none, "5k\n").unwrap();
    let out = ok(bin().args(["play", SCENE]).arg(&none).arg("--snapshots").arg(tmp("empty")).args(["--out", "-"]).output().unwrap());
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes no @snapshot"));
}

#[test]
fn without_out_or_screen_the_scene_goes_to_standard_output() {
    let out = ok(bin().args(["play", SCENE, KEYS]).output().unwrap());
    let scene = Scene::parse(std::str::from_utf8(&out.stdout).unwrap()).unwrap();
    assert!(scene.state.is_some());
}

#[test]
fn the_script_can_come_from_standard_input() {
    let mut child =
        bin().args(["play", SCENE, "-", "--screen"]).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(b"6G 2K\n").unwrap();
    let out = ok(child.wait_with_output().unwrap());
    let screen = String::from_utf8(out.stdout).unwrap();
    assert!(screen.contains("vertex 6 of 0-23"), "{screen}");
}

#[test]
fn errors_name_the_file_the_line_and_the_column() {
    let keys = tmp("bad.keys");
    std::fs::write(&keys, "jj\n  k<Left><Bogus>\n").unwrap();
    let out = bin().args(["play", SCENE]).arg(&keys).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.keys") && err.contains("line 2, column 10") && err.contains("<Bogus>"), "{err}");

    let out = bin().args(["play", SCENE, KEYS, "--size", "80"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("COLSxROWS"));

    let out = bin().args(["play", "no/such/scene.json", KEYS]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/scene.json"));
}

#[test]
fn a_failed_play_writes_nothing() {
    let out_path = tmp("never.json");
    let _ = std::fs::remove_file(&out_path);
    let keys = tmp("quits-early.keys");
    std::fs::write(&keys, ":q!<CR>\nj\n").unwrap();
    let svg_path = tmp("never.svg");
    let _ = std::fs::remove_file(&svg_path);
    let out =
        bin().args(["play", SCENE]).arg(&keys).arg("--out").arg(&out_path).arg("--svg").arg(&svg_path).output().unwrap();
    assert!(!out.status.success());
    assert!(!svg_path.exists());
    assert!(String::from_utf8_lossy(&out.stderr).contains("quit"), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!out_path.exists());
}

/// `--svg -` writes the SVG to standard output (as `-` means everywhere
/// else), which the final scene then leaves to `--out`; two outputs on
/// standard output (any two of `--out -`, `--svg -`, `--screen`) are
/// refused before any work, by name.
#[test]
fn svg_dash_goes_to_standard_output_and_two_outputs_there_are_refused() {
    let (file, result) = (tmp("dash.svg"), tmp("dash.json"));
    ok(bin().args(["play", SCENE, KEYS, "--svg"]).arg(&file).arg("--out").arg(&result).output().unwrap());
    let dir = tmp("dash-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE);
    let keys = Path::new(env!("CARGO_MANIFEST_DIR")).join(KEYS);
    let run = |extra: &[&str]| bin().current_dir(&dir).arg("play").arg(&scene).arg(&keys).args(["--svg", "-"]).args(extra).output().unwrap();
    let alone = ok(run(&[]));
    assert_eq!(alone.stdout, std::fs::read(&file).unwrap(), "standard output holds the SVG, and only it");
    let with_out = ok(run(&["--out", "r.json"]));
    assert_eq!(with_out.stdout, std::fs::read(&file).unwrap());
    assert_eq!(std::fs::read(dir.join("r.json")).unwrap(), std::fs::read(&result).unwrap());
    for (extra, says) in [
        (&["--out", "-"][..], "--out - and --svg - both write to standard output"),
        (&["--screen"][..], "--svg - and --screen both write to standard output"),
        (&["--out", "-", "--screen"][..], "--out -, --svg - and --screen all write to standard output"),
    ] {
        let out = run(extra);
        assert!(!out.status.success() && out.stdout.is_empty(), "{extra:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(says), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let both = bin().current_dir(&dir).arg("play").arg(&scene).arg(&keys).args(["--out", "-", "--screen"]).output().unwrap();
    assert!(!both.status.success() && both.stdout.is_empty(), "--out - --screen used to interleave both");
    assert!(String::from_utf8_lossy(&both.stderr).contains("--out - and --screen both write to standard output"));
    assert!(!dir.join("-").exists(), "no file named -");
}

/// One file named as two outputs (once through another spelling), or the
/// key script named as an output, is refused before any work: one write
/// would undo the other, or the script be lost. Nothing is written.
#[test]
fn an_output_named_twice_or_over_the_script_is_refused() {
    let dir = tmp("same-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let keys = dir.join("k.keys");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join(KEYS), &keys).unwrap();
    let script = std::fs::read(&keys).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE);
    let run = |extra: &[&str]| bin().current_dir(&dir).arg("play").arg(&scene).arg("k.keys").args(extra).output().unwrap();
    for (extra, says) in [
        (&["--out", "o.json", "--svg", "o.json"][..], "--out and --svg both write to o.json: give them different files"),
        (&["--out", "o.json", "--svg", "./o.json"][..], "--out and --svg both write to o.json"),
        (&["--out", "k.keys"][..], "--out k.keys is the key script being replayed"),
        (&["--svg", "./k.keys"][..], "--svg ./k.keys is the key script being replayed"),
    ] {
        let out = run(extra);
        assert!(!out.status.success(), "{extra:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(says), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(!dir.join("o.json").exists(), "{extra:?}: nothing written");
        assert_eq!(std::fs::read(&keys).unwrap(), script, "{extra:?}: the script is kept");
    }
    // the scene as the SVG, and the script through a hard link
    let scene_copy = dir.join("s.json");
    std::fs::copy(&scene, &scene_copy).unwrap();
    let kept = std::fs::read(&scene_copy).unwrap();
    let out = bin().current_dir(&dir).args(["play", "s.json", "k.keys", "--svg", "./s.json"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--svg ./s.json is the scene being replayed"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&scene_copy).unwrap(), kept, "the scene is kept");
    let _ = std::fs::remove_file(dir.join("hard.keys"));
    std::fs::hard_link(&keys, dir.join("hard.keys")).unwrap();
    let out = run(&["--out", "hard.keys"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("is the key script being replayed"), "a hard link");
    assert_eq!(std::fs::read(&keys).unwrap(), script);
    // a symbolic link to a file not made yet is that file
    #[cfg(unix)]
    {
        let _ = std::fs::remove_file(dir.join("later.json"));
        let _ = std::fs::remove_file(dir.join("soon.json"));
        std::os::unix::fs::symlink("soon.json", dir.join("later.json")).unwrap();
        let out = run(&["--out", "later.json", "--svg", "soon.json"]);
        assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("both write to later.json"), "a dangling link");
        assert!(!dir.join("soon.json").exists());
    }
    ok(run(&["--out", "o.json", "--svg", "o.svg"]));
    assert!(dir.join("o.json").is_file() && dir.join("o.svg").is_file());
}

/// `flexcurve SCENE --record SCENE` would replace the scene with the
/// recording as the editor starts: it is refused, before the terminal is
/// touched, and the scene is kept.
#[test]
fn recording_over_the_scene_being_edited_is_refused() {
    let dir = tmp("record-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.json");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE), &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    for record in ["s.json", "./s.json"] {
        let out = bin().current_dir(&dir).args(["s.json", "--record", record]).stdin(Stdio::null()).output().unwrap();
        assert!(!out.status.success(), "{record}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("--record: {record} is the scene being edited")), "{record}: {err}");
        assert_eq!(std::fs::read(&scene).unwrap(), before, "{record}: the scene is kept");
    }
}

/// `--timeout` stops a replay that runs too long: the solve under way is
/// cancelled, play fails naming the key, and writes nothing; within the
/// limit the outputs are those without it.
#[test]
fn timeout_stops_a_long_replay_at_a_named_key_and_writes_nothing() {
    let (scene, keys, out) = (tmp("rod20k.json"), tmp("many.keys"), tmp("timed-out.json"));
    let points: Vec<String> = (0..20_000).map(|i| format!("[{i}, 0]")).collect();
    let json = format!(r#"{{"version": 1, "curve": {{"points": [{}], "closed": false}}, "constraints": [{{"vertex": 0, "fix": ["x", "y", "theta"]}}]}}"#, points.join(", "));
    std::fs::write(&scene, json).unwrap();
    std::fs::write(&keys, vec!["k"; 300].join(" ")).unwrap();
    let _ = std::fs::remove_file(&out);
    let run = bin().arg("play").arg(&scene).arg(&keys).args(["--timeout", "0.5", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "300 drags of 20,000 vertices in 0.5 s?");
    assert!(err.contains("the time limit of 0.5 s ran out at line 1, column "), "{err}");
    assert!(!err.contains("play: key"), "no progress shown unasked off a terminal: {err}");
    assert!(!out.exists(), "nothing written");
    // --progress off a terminal: a line a second from half a second on,
    // naming the key replayed
    let run = bin().arg("play").arg(&scene).arg(&keys).args(["--timeout", "1.2", "--progress", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("play: ")).collect();
    assert!(!run.status.success() && !lines.is_empty() && lines.len() <= 2, "{err}");
    assert!(lines.iter().all(|l| l.starts_with("play: key ") && l.contains(" of 300 (line 1, column ") && l.ends_with(" s")), "{err}");
    let plain = ok(bin().args(["play", SCENE, KEYS]).output().unwrap());
    let limited = ok(bin().args(["play", SCENE, KEYS, "--timeout", "600"]).output().unwrap());
    assert_eq!(limited.stdout, plain.stdout);
    let bad = bin().args(["play", SCENE, KEYS, "--timeout", "0"]).output().unwrap();
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("positive number of seconds"));
    // The scene's own first solve is cut short too: the same rod's end
    // prescribed 10% nearer its clamp (it buckles: some 860 Newton
    // iterations, seconds), stopped before any key.
    let pushed = tmp("rod20k-pushed.json");
    let json = format!(
        r#"{{"version": 1, "curve": {{"points": [{}], "closed": false}}, "constraints": [{{"vertex": 0, "fix": ["x", "y", "theta"]}}, {{"vertex": 19999, "position": [17999.1, 0]}}]}}"#,
        points.join(", ")
    );
    std::fs::write(&pushed, json).unwrap();
    // (some 8 s of solve: the limit leaves the progress line a second and a
    // half to come, however loaded the machine)
    let run = bin().arg("play").arg(&pushed).arg(&keys).args(["--timeout", "2", "--progress", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && err.contains("rod20k-pushed.json: the time limit of 2 s ran out during the scene's first solve"), "{err}");
    assert!(err.starts_with("play: opening the scene (its first solve), "), "{err}");
    assert!(!out.exists(), "nothing written");
}

#[test]
fn svg_is_the_final_curve_as_export_draws_it_and_deterministic() {
    let (a, b, result, exported) = (tmp("a.svg"), tmp("b.svg"), tmp("r.json"), tmp("e.svg"));
    ok(bin().args(["play", SCENE, KEYS, "--svg"]).arg(&a).arg("--out").arg(&result).output().unwrap());
    ok(bin().args(["play", SCENE, KEYS, "--svg"]).arg(&b).arg("--screen").output().unwrap());
    let (sa, sb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(sa, sb, "two runs must write identical SVG");
    ok(bin().arg("export").arg(&result).arg("-o").arg(&exported).output().unwrap());
    assert_eq!(sa, std::fs::read(&exported).unwrap(), "play --svg draws what export draws of the result");
    assert!(String::from_utf8(sa).unwrap().contains("<svg"));
}

/// `--strict` makes a script whose keys led the editor to an error fail
/// (after writing its outputs), listing each error at its key; without it
/// play exits 0 as before. The library's playback lists the errors too,
/// an error shown unchanged on later keys once.
#[test]
fn strict_play_fails_on_the_errors_the_editor_showed() {
    let script = tmp("strict.keys");
    std::fs::write(&script, "l\n:frob<CR>\n2l\n<C-s>\n").unwrap();
    let run = |strict: bool| {
        let mut c = bin();
        c.args(["play", "@builtin"]).arg(&script).arg("--screen");
        if strict {
            c.arg("--strict");
        }
        c.output().unwrap()
    };
    let lenient = ok(run(false));
    // (without --strict a warning names the first and counts the rest)
    let warned = String::from_utf8_lossy(&lenient.stderr);
    assert!(warned.starts_with("warning: the editor showed an error: ") && warned.contains("unknown command") && warned.contains("and 1 more: --strict lists them"), "{warned}");
    let strict = run(true);
    assert!(!strict.status.success(), "--strict exited 0");
    assert_eq!(strict.stdout, lenient.stdout, "the outputs are written either way");
    let err = String::from_utf8_lossy(&strict.stderr);
    assert!(err.contains("2 error(s)") && err.contains("line 2, column 6: unknown command") && err.contains("frob") && err.contains("line 4, column 1: no file name"), "{err}");
    let lib = flexcurve::playback::run(flexcurve::app::default_scene(), "l :frob<CR> 2l", (80, 24)).unwrap();
    assert_eq!(lib.errors.len(), 1, "{:?}", lib.errors);
    assert_eq!(lib.opening_error, None);
    // keys dropped while the terminal was too small: one error a stretch
    // (between resizes), a mouse press too
    let lib = flexcurve::playback::run(flexcurve::app::default_scene(), "l\n@resize 20 5\nlll\n@resize 80 24\nk\n", (80, 24)).unwrap();
    assert_eq!(lib.errors.len(), 1, "{:?}", lib.errors);
    assert!(lib.errors[0].1.contains("keys ignored while the terminal was too small"), "{:?}", lib.errors);
    assert_eq!(lib.errors[0].0.line, 3, "at the first key dropped");
    // a press off the screen (only a script makes one) is said, not dropped
    let lib = flexcurve::playback::run(flexcurve::app::default_scene(), "@mouse down 400 10\n@mouse up 400 10\nl\n", (80, 24)).unwrap();
    assert_eq!(lib.errors.len(), 1, "{:?}", lib.errors);
    assert!(lib.errors[0].1.contains("mouse event at column 400, row 10 is off the 80x24 screen"), "{:?}", lib.errors);
    let twice = "@resize 20 5\nl\n@resize 80 24\n@resize 20 5\nl\n@resize 25 5\n@mouse down 3 3\n@resize 80 24\n";
    let lib = flexcurve::playback::run(flexcurve::app::default_scene(), twice, (80, 24)).unwrap();
    assert_eq!(lib.errors.iter().map(|(at, _)| at.line).collect::<Vec<_>>(), vec![2, 5, 7], "{:?}", lib.errors);
    // a command line typed across it is dropped, not run cut short
    let cut = ":w zz\n@resize 10 4\n.json\n@resize 80 24\n<CR>\n";
    let lib = flexcurve::playback::run(flexcurve::app::default_scene(), cut, (80, 24)).unwrap();
    assert!(lib.errors[0].1.contains("the command line was dropped"), "{:?}", lib.errors);
    assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("zz").exists() && !std::path::Path::new("zz").exists(), "nothing saved");
}

/// An error the editor shows as it opens the scene (here a background
/// image that cannot be read) counts for `--strict` too, named by the
/// scene; without `--strict` the replay succeeds as before.
#[test]
fn strict_play_fails_on_an_error_shown_as_the_scene_opened() {
    let scene = tmp("no-image.json");
    std::fs::write(&scene, r#"{"version": 1, "curve": {"points": [[0, 0], [1, 0], [2, 0]], "closed": false}, "image": {"path": "missing.png", "width": 1}}"#).unwrap();
    let keys = tmp("no-image.keys");
    std::fs::write(&keys, "l\n").unwrap();
    let run = |extra: &[&str]| bin().arg("play").arg(&scene).arg(&keys).args(["--screen"]).args(extra).output().unwrap();
    let lenient = ok(run(&[]));
    let strict = run(&["--strict"]);
    let err = String::from_utf8_lossy(&strict.stderr);
    assert!(!strict.status.success(), "{err}");
    assert!(err.contains("1 error(s)") && err.contains("no-image.json: as the editor opened it: ") && err.contains("missing.png"), "{err}");
    assert_eq!(strict.stdout, lenient.stdout, "the outputs are written either way");
}
