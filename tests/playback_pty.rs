//! End to end: the real `flexcurve` binary in a real pseudo-terminal
//! (portable-pty, no system tool needed), its output read through a
//! terminal emulator (vt100). Checks that the editor shows the curve, reacts
//! to keys, and that quitting restores the terminal: the alternate screen is
//! left, mouse capture is off, the cursor is shown, and the line settings
//! (raw mode) are back to what they were before.
//!
//! Timeouts here only keep a broken build from hanging the suite; nothing
//! measures speed.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use portable_pty::{CommandBuilder, PtySize, native_pty_system};

const ROWS: u16 = 24;
const COLS: u16 = 80;
const PATIENCE: Duration = Duration::from_secs(60);

struct Session {
    master: Box<dyn portable_pty::MasterPty + Send>,
    writer: Box<dyn Write + Send>,
    child: Box<dyn portable_pty::Child + Send + Sync>,
    /// Everything the editor wrote, and the emulated screen.
    output: Arc<Mutex<(Vec<u8>, vt100::Parser)>>,
    /// Line settings of the pty before the editor started.
    termios_before: (u64, u64, u64),
}

/// The pty's line settings (local, input, output flags): raw mode changes them.
fn termios_flags(master: &dyn portable_pty::MasterPty) -> (u64, u64, u64) {
    let t = master.get_termios().expect("termios of the pty");
    (t.local_flags.bits() as u64, t.input_flags.bits() as u64, t.output_flags.bits() as u64)
}

fn start(args: &[&str]) -> Session {
    start_program(env!("CARGO_BIN_EXE_flexcurve"), args, None)
}

/// `program` with `args` in a new pseudo-terminal, whose output a thread
/// reads until the pty closes, or, once `hang_up` is set, until the next
/// output (its copy of the pty's end is then closed).
fn start_program(program: &str, args: &[&str], hang_up: Option<Arc<AtomicBool>>) -> Session {
    let pty = native_pty_system()
        .openpty(PtySize { rows: ROWS, cols: COLS, pixel_width: 0, pixel_height: 0 })
        .expect("open a pseudo-terminal");
    let termios_before = termios_flags(&*pty.master);
    let mut cmd = CommandBuilder::new(program);
    cmd.args(args);
    cmd.env("TERM", "xterm-256color");
    cmd.env_remove("NO_COLOR");
    cmd.cwd(env!("CARGO_MANIFEST_DIR"));
    let child = pty.slave.spawn_command(cmd).expect("spawn flexcurve in the pty");
    drop(pty.slave);
    let mut reader = pty.master.try_clone_reader().unwrap();
    let writer = pty.master.take_writer().unwrap();
    let output = Arc::new(Mutex::new((Vec::new(), vt100::Parser::new(ROWS.try_into().unwrap(), COLS.try_into().unwrap(), 0))));
    let out = Arc::clone(&output);
    thread::spawn(move || {
        let mut buf = [0u8; 4096];
        loop {
            match reader.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let mut o = out.lock().unwrap();
                    o.0.extend_from_slice(&buf[..n]);
                    o.1.process(&buf[..n]);
                }
            }
            if hang_up.as_ref().is_some_and(|h| h.load(Ordering::SeqCst)) {
                break;
            }
        }
    });
    Session { master: pty.master, writer, child, output, termios_before }
}

impl Session {
    fn screen(&self) -> String {
        self.output.lock().unwrap().1.screen().contents()
    }

    /// Waits until the screen satisfies `ok`; panics with the screen if it
    /// never does.
    fn wait_for(&self, what: &str, ok: impl Fn(&vt100::Screen) -> bool) {
        let start = Instant::now();
        loop {
            if ok(self.output.lock().unwrap().1.screen()) {
                return;
            }
            if start.elapsed() > PATIENCE {
                panic!("waited {PATIENCE:?} for {what}; the screen shows:\n{}", self.screen());
            }
            thread::sleep(Duration::from_millis(20));
        }
    }

    fn send(&mut self, keys: &str) {
        self.writer.write_all(keys.as_bytes()).unwrap();
        self.writer.flush().unwrap();
    }

    fn wait_exit(&mut self) -> portable_pty::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                // Let the reader take the last bytes.
                thread::sleep(Duration::from_millis(200));
                return status;
            }
            if start.elapsed() > PATIENCE {
                let _ = self.child.kill();
                panic!("flexcurve did not exit; the screen shows:\n{}", self.screen());
            }
            thread::sleep(Duration::from_millis(20));
        }
    }

    fn termios_now(&self) -> (u64, u64, u64) {
        termios_flags(&*self.master)
    }
}

fn braille_cells(screen: &vt100::Screen) -> usize {
    screen.contents().chars().filter(|c| ('\u{2801}'..='\u{28ff}').contains(c)).count()
}

fn assert_restored(s: &Session) {
    let o = s.output.lock().unwrap();
    let screen = o.1.screen();
    assert!(!screen.alternate_screen(), "the alternate screen was not left");
    assert_eq!(screen.mouse_protocol_mode(), vt100::MouseProtocolMode::None, "mouse capture is still on");
    assert!(!screen.hide_cursor(), "the cursor is still hidden");
    drop(o);
    assert_eq!(s.termios_now(), s.termios_before, "raw mode was not turned off (line settings differ)");
}

#[test]
fn the_editor_shows_the_curve_and_quitting_restores_the_terminal() {
    let mut s = start(&[]);
    s.wait_for("the curve on a braille canvas", |sc| sc.alternate_screen() && braille_cells(sc) >= 10);
    {
        let o = s.output.lock().unwrap();
        assert_ne!(o.1.screen().mouse_protocol_mode(), vt100::MouseProtocolMode::None, "mouse capture is on while editing");
    }
    assert_ne!(s.termios_now(), s.termios_before, "raw mode is on while editing");

    // A key changes the drawing: lift the free end.
    let before = s.screen();
    s.send("5k");
    s.wait_for("the curve to move after 5k", |sc| sc.contents() != before);

    // Unsaved changes: q asks first; :q! quits without saving.
    s.send(":q!\r");
    let status = s.wait_exit();
    assert!(status.success(), "exit status {status:?}; screen:\n{}", s.screen());
    assert_restored(&s);
    let bytes = s.output.lock().unwrap().0.clone();
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("\x1b[?1049l"), "no leave-alternate-screen sequence at exit");
}

#[test]
fn a_scene_file_opens_and_q_quits_at_once_when_nothing_changed() {
    let mut s = start(&["tests/scripts/closed.json"]);
    s.wait_for("the closed curve", |sc| braille_cells(sc) >= 10);
    s.send("q");
    let status = s.wait_exit();
    assert!(status.success(), "exit status {status:?}");
    assert_restored(&s);
}

#[test]
fn a_recorded_session_replays_to_the_state_it_saved() {
    let dir = temp_dir("record");
    let keys = dir.join("session.keys");
    let saved = dir.join("saved.json");
    let mut s = start(&["tests/scripts/closed.json", "--record", keys.to_str().unwrap()]);
    s.wait_for("the closed curve", |sc| braille_cells(sc) >= 10);
    // Keys, then a mouse drag in SGR encoding (1-based cells), as a
    // terminal sends them: press on the selected vertex, drag, release.
    s.send("6G2Kf");
    s.wait_for("vertex 6 moved and the view fitted", |sc| {
        sc.contents().contains("vertex 6 of 0-23  pins: x y") && find_marker(&sc.contents()).is_some()
    });
    let (col, row) = find_marker(&s.screen()).expect("the selected vertex's [ ] marker");
    let before = s.screen();
    s.send(&format!("\x1b[<0;{};{}M", col + 1, row + 1));
    s.send(&format!("\x1b[<32;{};{}M", col + 4, row + 3));
    s.send(&format!("\x1b[<0;{};{}m", col + 4, row + 3));
    s.wait_for("the drag to redraw", |sc| sc.contents() != before);
    s.send(&format!(":w {}\r", saved.display()));
    s.wait_for("the save", |_| saved.exists());
    s.send("q");
    assert!(s.wait_exit().success());
    assert_restored(&s);

    let text = std::fs::read_to_string(&keys).unwrap();
    assert!(text.starts_with("# flexcurve key script recorded on tests/scripts/closed.json"), "{text}");
    assert!(text.contains(&format!("@resize {COLS} {ROWS}\n6G2Kf")), "{text}");
    assert!(text.contains("@mouse down") && text.contains("@mouse up"), "{text}");
    let live = std::fs::read_to_string(&saved).unwrap();
    let scene = flexcurve::scene::Scene::load(std::path::Path::new("tests/scripts/closed.json")).unwrap();
    std::fs::remove_file(&saved).unwrap();
    // Replaying writes the same :w file again; the final state is the saved one.
    let replay = flexcurve::playback::run(scene, text.as_str(), (COLS, ROWS)).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let replayed = flexcurve::scene::Scene::load(&saved).unwrap();
    let live = flexcurve::scene::Scene::parse(&live).unwrap();
    assert_eq!(replayed.state, live.state, "the replay's :w must write the state the session saved\n{text}");
    assert_eq!(replay.final_scene.state, live.state);
    assert_ne!(live.state, flexcurve::scene::Scene::load(std::path::Path::new("tests/scripts/closed.json")).unwrap().state);
}

/// The cell inside the selected vertex's `[ ]` marker on the canvas (not
/// in the three status lines at the bottom).
fn find_marker(screen: &str) -> Option<(u16, u16)> {
    for (row, line) in screen.lines().enumerate().take(ROWS as usize - 3) {
        let chars: Vec<char> = line.chars().collect();
        for c in 0..chars.len().saturating_sub(2) {
            if chars[c] == '[' && chars[c + 2] == ']' && chars[c + 1] != ' ' && chars[c + 1].is_ascii_punctuation() {
                return Some(((c + 1) as u16, row as u16));
            }
        }
    }
    None
}

/// A directory of this test process's own, `tag` naming it.
fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexcurve-pty-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A copy of the closed test scene as `ring.json` in a directory of its
/// own (see [`temp_dir`]), with where its rescue file goes.
fn ring_scene(tag: &str) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let dir = temp_dir(tag);
    let scene = dir.join("ring.json");
    std::fs::copy("tests/scripts/closed.json", &scene).unwrap();
    let rescue = dir.join("ring.rescue.json");
    (dir, scene, rescue)
}

/// Waits for the ring, then moves vertex 6 up and waits for the drawing
/// to change and the scene to show it is modified.
fn edit_the_ring(s: &mut Session) {
    s.wait_for("the closed curve", |sc| braille_cells(sc) >= 10);
    let before = s.screen();
    s.send("6G3K");
    s.wait_for("the edit", |sc| sc.contents() != before && sc.contents().contains("[+]"));
}

/// The rescue file is a scene holding a state other than the scene file's.
fn assert_rescued(rescue: &std::path::Path, scene: &std::path::Path, context: &str) {
    let rescued = flexcurve::scene::Scene::load(rescue).unwrap_or_else(|e| panic!("no rescue file ({e}); {context}"));
    let original = flexcurve::scene::Scene::load(scene).unwrap();
    assert!(rescued.state.is_some() && rescued.state != original.state, "the rescue file holds the edited state");
}

/// A terminating signal ends the editor as quitting does: the terminal is
/// restored (the default action would leave it raw, on the alternate
/// screen, with mouse capture on: a reviewer's `kill -TERM` did), and
/// unsaved changes are saved first, atomically, beside the scene's file
/// (NAME.rescue.json), the scene's own file untouched. With nothing unsaved
/// no rescue file is written. Either way the exit status says it stopped.
#[test]
fn a_terminating_signal_restores_the_terminal_and_rescues_unsaved_changes() {
    let (dir, scene, rescue) = ring_scene("signal");
    for (signal, edit) in [(libc::SIGTERM, true), (libc::SIGHUP, false)] {
        let _ = std::fs::remove_file(&rescue);
        let mut s = start(&[scene.to_str().unwrap()]);
        if edit {
            edit_the_ring(&mut s);
        } else {
            s.wait_for("the closed curve", |sc| braille_cells(sc) >= 10);
        }
        let pid = s.child.process_id().expect("the editor's process id");
        assert_eq!(unsafe { libc::kill(pid as i32, signal) }, 0);
        let status = s.wait_exit();
        assert!(!status.success(), "signal {signal}: exit status {status:?}");
        assert_restored(&s);
        assert_eq!(rescue.exists(), edit, "signal {signal}: rescue file");
        let original = flexcurve::scene::Scene::load(&scene).unwrap();
        assert_eq!(original, flexcurve::scene::Scene::load(std::path::Path::new("tests/scripts/closed.json")).unwrap(), "the scene's own file is untouched");
        if edit {
            assert_rescued(&rescue, &scene, &format!("signal {signal}"));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A terminal that goes away without a signal to the editor (its emulator
/// killed while a shell leads the session: the kernel signals only the
/// session leader) ends the editor as SIGHUP does: unsaved changes go to
/// the rescue file and it exits. On crossterm's own reading, a dead
/// terminal whose reads return 0 kept the editor reading at full CPU
/// forever (crossterm issue #793; seen after `tmux kill-session`), and one
/// whose reads fail ended it without a rescue file: this test failed so.
/// The shell here ignores SIGHUP, as the editor's parent would have to for
/// the editor to be left running.
#[test]
fn a_terminal_that_hangs_up_without_a_signal_ends_the_editor_with_its_changes_rescued() {
    let (dir, scene, rescue) = ring_scene("hangup");
    let hang_up = Arc::new(AtomicBool::new(false));
    let script = "trap '' HUP; \"$0\" \"$@\"";
    let mut s = start_program("sh", &["-c", script, env!("CARGO_BIN_EXE_flexcurve"), scene.to_str().unwrap()], Some(Arc::clone(&hang_up)));
    edit_the_ring(&mut s);
    // The reader lets go of the pty after the next output; the test's own
    // ends go now: the editor's terminal has nothing on its other side.
    hang_up.store(true, Ordering::SeqCst);
    s.send("l");
    let Session { master, writer, mut child, .. } = s;
    drop(writer);
    drop(master);
    let began = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if began.elapsed() > PATIENCE {
            // the shell's child is the editor: stop both
            if let Some(pid) = child.process_id() {
                let children = std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children")).unwrap_or_default();
                for c in children.split_whitespace().filter_map(|c| c.parse::<i32>().ok()) {
                    unsafe { libc::kill(c, libc::SIGKILL) };
                }
            }
            let _ = child.kill();
            panic!("the editor did not end after its terminal hung up");
        }
        thread::sleep(Duration::from_millis(20));
    };
    assert!(!status.success(), "exit status {status:?}");
    assert_rescued(&rescue, &scene, &format!("exit status {status:?}"));
    // The next editor on the scene points to it.
    let mut s = start(&[scene.to_str().unwrap()]);
    s.wait_for("the rescue file's note", |sc| sc.contents().contains("holds unsaved changes"));
    s.send("q");
    assert!(s.wait_exit().success());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scene file that does not exist yet is a new one, as in a text editor:
/// the editor opens the built-in scene under that name, says so, and `:w`
/// writes it there; a file in a directory that does not exist is refused
/// before the terminal changes mode.
#[test]
fn a_missing_scene_file_opens_as_a_new_one_that_w_writes() {
    let dir = temp_dir("new");
    let path = dir.join("new.json");
    let _ = std::fs::remove_file(&path);
    let mut s = start(&[path.to_str().unwrap()]);
    s.wait_for("the new file's note", |sc| braille_cells(sc) >= 10 && sc.contents().contains("new file"));
    assert!(!path.exists(), "nothing is written before :w");
    s.send("5k:w\r");
    s.wait_for("the save", |sc| sc.contents().contains("saved"));
    s.send("q");
    assert!(s.wait_exit().success());
    assert_restored(&s);
    let saved = flexcurve::scene::Scene::load(&path).expect("the saved scene");
    let builtin = flexcurve::app::default_scene();
    assert_eq!(saved.curve, builtin.curve, "the new file is the built-in scene's curve");
    assert!(saved.state.is_some(), "with the edited state");

    let mut s = start(&[dir.join("nodir/x.json").to_str().unwrap()]);
    let status = s.wait_exit();
    assert!(!status.success());
    assert!(s.screen().contains("nor a directory"), "{}", s.screen());

    // A new file never saved whose session left a rescue: the note points
    // to it (it said "new file" only, and the work looked lost).
    let never = dir.join("never.json");
    std::fs::copy(&path, dir.join("never.rescue.json")).unwrap();
    let mut s = start(&[never.to_str().unwrap()]);
    s.wait_for("the rescue file's note", |sc| sc.contents().contains("never.rescue.json holds unsaved changes"));
    s.send("q");
    assert!(s.wait_exit().success());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The editor in a pty on a clamped straight line of 200,000 vertices (a
/// scene in a directory of its own, `tag` naming it), the curve drawn:
/// moves of its end take seconds to solve.
fn start_on_a_long_line(tag: &str) -> (std::path::PathBuf, Session) {
    let dir = temp_dir(tag);
    let path = dir.join("long.json");
    let scene = r#"{"version": 1, "curve": {"shape": "line", "vertices": 200000, "from": [0, 0], "to": [199999, 0]}, "constraints": [{"vertex": 0, "fix": ["x", "y", "theta"]}]}"#;
    std::fs::write(&path, scene).unwrap();
    let s = start(&[path.to_str().unwrap()]);
    s.wait_for("the curve", |sc| braille_cells(sc) >= 10);
    (dir, s)
}

/// The status row of the selected vertex ("vertex N of ...  at (x, y)").
fn status_row(screen: &str) -> String {
    screen.lines().find(|l| l.starts_with("vertex ")).expect("the status row").to_string()
}

/// Esc while a solve runs, with events queued behind it: the solve is
/// cancelled, and 1.5 s later (long enough for a solve a dropped event
/// would start to have shown) the editor is still at rest. The screen then.
fn cancel_and_rest(s: &mut Session) -> String {
    thread::sleep(Duration::from_millis(200));
    s.send("\x1b");
    s.wait_for("the cancel", |sc| sc.contents().contains("cancelled"));
    thread::sleep(Duration::from_millis(1500));
    let screen = s.screen();
    assert!(screen.contains("cancelled") && !screen.contains("solving"), "{screen}");
    screen
}

/// Esc during a long solve cancels it and the keys typed ahead while it
/// ran: the editor is at rest, the curve as before the key (the typed-ahead
/// key used to start a solve of its own as soon as the cancel ended).
#[test]
fn esc_cancels_a_long_solve_and_the_keys_typed_ahead() {
    let (dir, mut s) = start_on_a_long_line("typeahead");
    let before = status_row(&s.screen());
    s.send("50K");
    s.wait_for("the solve to run", |sc| sc.contents().contains("solving"));
    s.send("l");
    let after = status_row(&cancel_and_rest(&mut s));
    assert_eq!(after, before, "the selected vertex is where it was");
    s.send("q");
    assert!(s.wait_exit().success(), "nothing changed: q quits at once");
    assert!(!s.screen().contains("unsaved changes"), "no question on the way out: {}", s.screen());
    assert_restored(&s);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Esc during a drag's long solve cancels the drag's moves queued while
/// it ran too (they were merged into one that started a solve at once).
#[test]
fn esc_cancels_a_drags_long_solve_and_its_queued_moves() {
    let (dir, mut s) = start_on_a_long_line("dragahead");
    s.wait_for("the selected vertex", |sc| find_marker(&sc.contents()).is_some());
    let (col, row) = find_marker(&s.screen()).expect("the selected vertex's [ ] marker");
    let before = status_row(&s.screen());
    s.send(&format!("\x1b[<0;{};{}M", col + 1, row + 1));
    s.send(&format!("\x1b[<32;{};{}M", col + 1, row + 1 - 8));
    s.wait_for("the drag's solve to run", |sc| sc.contents().contains("solving"));
    s.send(&format!("\x1b[<32;{};{}M", col - 2, row + 1 - 8));
    // (the press grabs the vertex nearest the cell: one of hundreds there,
    // still on the axis where nothing moved)
    let after = status_row(&cancel_and_rest(&mut s));
    assert!(before.contains(", 0.000)") && after.contains(", 0.000)"), "the curve did not move: {after}");
    s.send(&format!("\x1b[<0;{};{}m", col - 2, row + 1 - 8));
    s.send("q");
    assert!(s.wait_exit().success());
    assert_restored(&s);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A new scene's name a letter or two off a subcommand opens as any new
/// file does, the status line asking whether the subcommand was meant;
/// nothing is written unless saved.
#[test]
fn a_new_file_named_like_a_subcommand_asks_about_it() {
    let name = "slove";
    assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name).exists());
    let mut s = start(&[name]);
    s.wait_for("the question", |sc| sc.contents().contains("new file") && sc.contents().contains("did you mean `flexcurve solve`?"));
    s.send("q");
    assert!(s.wait_exit().success());
    assert_restored(&s);
    assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name).exists(), "nothing written");
}

/// A rescue never overwrites an earlier one not taken back yet: the next
/// goes to NAME.rescue-2.json, and so on (a reviewer lost a first rescue
/// to a second crash).
#[test]
fn a_rescue_takes_the_first_free_name() {
    use flexcurve::cli::edit::rescue_path;
    let dir = temp_dir("rescue-names");
    let scene = dir.join("ring.json");
    assert_eq!(rescue_path(Some(&scene)), dir.join("ring.rescue.json"));
    std::fs::write(dir.join("ring.rescue.json"), "{}").unwrap();
    assert_eq!(rescue_path(Some(&scene)), dir.join("ring.rescue-2.json"));
    std::fs::write(dir.join("ring.rescue-2.json"), "{}").unwrap();
    assert_eq!(rescue_path(Some(&scene)), dir.join("ring.rescue-3.json"));
    if !std::path::Path::new("flexcurve-rescue.json").exists() {
        assert_eq!(rescue_path(None), std::path::PathBuf::from("flexcurve-rescue.json"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
