//! Headless playback through the editor's own run loop: bounds, errors,
//! determinism, and recording -> replay reproducing the final state.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use flexcurve::app::{self, App};
use flexcurve::playback::record::Recorder;
use flexcurve::playback::{self, PlaybackError, Pos, Script};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

fn scene() -> flexcurve::scene::Scene {
    app::default_scene()
}

fn state_json(out: &playback::Playback) -> String {
    out.final_scene.to_json()
}

#[test]
fn an_empty_script_leaves_the_opened_equilibrium() {
    let out = playback::run(scene(), "", (80, 24)).unwrap();
    let opened = App::new(scene(), None).unwrap();
    assert_eq!(state_json(&out), opened.result_scene().to_json());
    assert!(out.frames.is_empty());
    assert!(!out.quit);
}

#[test]
fn keys_go_through_the_editor_keymap_and_update() {
    let out = playback::run(scene(), "3k", (80, 24)).unwrap();
    let before = App::new(scene(), None).unwrap().result_scene();
    let (a, b) = (before.state.unwrap(), out.final_scene.state.clone().unwrap());
    let last = a.points.len() - 1;
    assert!(b.points[last][1] > a.points[last][1] + 1e-9, "3k moves the selected (last) vertex up: {:?}", b.points[last]);
    // And the prescribed position is a constraint of the result.
    assert!(!out.final_scene.constraints.is_empty());
}

#[test]
fn giant_counts_are_clamped_by_the_keymap_and_do_not_hang() {
    assert_eq!(app::keymap::MAX_COUNT, 9999);
    let capped = playback::run(scene(), "9999k", (80, 24)).unwrap();
    let giant = playback::run(scene(), "99999999999999999999k", (80, 24)).unwrap();
    assert_eq!(state_json(&giant), state_json(&capped));
    // The cap is where the count stops growing: one less is a different move.
    let below = playback::run(scene(), "9998k", (80, 24)).unwrap();
    assert_ne!(state_json(&below), state_json(&capped), "9998k and 9999k must differ for the cap test to mean anything");
    // Every command that takes a count finishes with a giant one (a move,
    // moment or rotation that far fails to converge and leaves the curve).
    for key in ["u", "<C-r>", "G", "<Tab>", "<S-Tab>", "+", "-", "<C-Left>", "H", "m", "r"] {
        let out = playback::run(scene(), format!("99999999{key}").as_str(), (80, 24))
            .unwrap_or_else(|e| panic!("99999999{key}: {e}"));
        assert!(out.final_scene.state.is_some(), "99999999{key}");
    }
}

#[test]
fn giant_scripts_are_rejected_before_anything_runs() {
    let text = "j".repeat(playback::script::MAX_STEPS + 1);
    match playback::run(scene(), text.as_str(), (80, 24)) {
        Err(PlaybackError::Script(e)) => assert!(e.message.contains("too long"), "{e}"),
        other => panic!("expected a script error, got {other:?}"),
    }
}

#[test]
fn script_errors_name_line_and_column() {
    let err = playback::run(scene(), "jj\nk<Nope>", (80, 24)).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("line 2, column 2") && text.contains("<Nope>"), "{text}");
}

#[test]
fn bad_sizes_are_refused() {
    for size in [(0, 24), (80, 0), (1001, 24)] {
        assert!(matches!(playback::run(scene(), "", size), Err(PlaybackError::Size(..))), "{size:?}");
    }
}

#[test]
fn tiny_and_resized_terminals_play_without_panicking() {
    for size in [(1, 1), (20, 5)] {
        playback::run(scene(), "jjk@resize 1 1\nl@resize 3 2\nl", size).unwrap();
    }
}

#[test]
fn steps_after_a_quit_are_an_error_not_silently_dropped() {
    match playback::run(scene(), "q\njj", (80, 24)) {
        Err(PlaybackError::QuitEarly { at, next }) => {
            assert_eq!(at, Pos { line: 1, column: 1 });
            assert_eq!(next, Pos { line: 2, column: 1 });
        }
        other => panic!("expected QuitEarly, got {other:?}"),
    }
    let out = playback::run(scene(), "jq", (80, 24)).unwrap_or_else(|e| panic!("{e}"));
    assert!(!out.quit, "unsaved changes: q asks first");
    let out = playback::run(scene(), ":q!<CR>", (80, 24)).unwrap();
    assert!(out.quit);
}

#[test]
fn snapshots_are_taken_in_order_with_their_names() {
    let out = playback::run(scene(), "@snapshot start\nk\n@snapshot after-k\n?\n@snapshot help", (80, 24)).unwrap();
    let names: Vec<&str> = out.frames.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["start", "after-k", "help"]);
    for (_, screen) in &out.frames {
        assert_eq!(screen.lines().count(), 24);
    }
    assert_eq!(out.final_screen, out.frames[2].1, "nothing happens after the last snapshot");
}

/// A watched replay is told of each event once, in order, before the
/// editor handles it, with how many there are, where each is and what kind
/// of event it is; snapshots are not events. The outputs are those of an
/// unwatched replay.
#[test]
fn a_watched_replay_is_told_of_each_event_in_order() {
    let script = "@snapshot start\nk 2j\n@snapshot a\n  l\n@mouse down 40 12\n@resize 70 20";
    let mut seen = Vec::new();
    let out = playback::run_watched(scene(), script, (80, 24), None, &mut |p| seen.push(p)).unwrap();
    let at = |line, column| Pos { line, column };
    let expected = [(1, at(2, 1)), (2, at(2, 3)), (3, at(2, 4)), (4, at(4, 3)), (5, at(5, 1)), (6, at(6, 1))];
    let got: Vec<(usize, Pos)> = seen.iter().map(|p| (p.event, p.at)).collect();
    assert_eq!(got, expected, "2j is two keys, the mouse press one event");
    assert!(seen.iter().all(|p| p.events == 6), "{seen:?}");
    let kinds: Vec<&str> = seen.iter().map(|p| p.kind.name()).collect();
    assert_eq!(kinds, ["key", "key", "key", "key", "mouse event", "resize"]);
    let plain = playback::run(scene(), script, (80, 24)).unwrap();
    assert_eq!((&plain.frames, state_json(&plain)), (&out.frames, state_json(&out)));
}

#[test]
fn playback_is_deterministic() {
    let script = "5l 3k <Tab> p 2j r m @snapshot a\n s b 10h @mouse down 40 12\n@mouse drag 45 8\n@mouse up 45 8\n@snapshot b";
    let a = playback::run(scene(), script, (80, 24)).unwrap();
    let b = playback::run(scene(), script, (80, 24)).unwrap();
    assert_eq!(a.frames, b.frames);
    assert_eq!(a.final_screen, b.final_screen);
    assert_eq!(state_json(&a), state_json(&b));
}

#[test]
fn rounding_floats_for_snapshots() {
    let mut v: serde_json::Value = serde_json::from_str(r#"{"a": [1.23456789, -0.0000001, 3], "b": {"c": 2.5e-13}}"#).unwrap();
    playback::round_floats(&mut v, 6);
    assert_eq!(v.to_string(), r#"{"a":[1.234568,0.0,3],"b":{"c":0.0}}"#);
}

/// A synthetic session: what a terminal would send, releases and focus
/// changes included, with a resize in the middle; the mouse presses on the
/// cell where vertex 20 is drawn (`grab`) and drags it.
fn session(grab: (u16, u16)) -> Vec<Event> {
    let key = |c: KeyCode, m: KeyModifiers| Event::Key(KeyEvent::new(c, m));
    let release = |c: KeyCode| Event::Key(KeyEvent::new_with_kind(c, KeyModifiers::NONE, KeyEventKind::Release));
    let mouse = |kind, column, row| Event::Mouse(MouseEvent { kind, column, row, modifiers: KeyModifiers::NONE });
    let n = KeyModifiers::NONE;
    let (c, r) = grab;
    let mut events = first_part();
    events.extend([
        mouse(MouseEventKind::Down(MouseButton::Left), c, r),
        mouse(MouseEventKind::Drag(MouseButton::Left), c + 2, r.saturating_sub(2)),
        mouse(MouseEventKind::Drag(MouseButton::Left), c + 3, r.saturating_sub(4)),
        mouse(MouseEventKind::Up(MouseButton::Left), c + 3, r.saturating_sub(4)),
        mouse(MouseEventKind::ScrollUp, 40, 12),
        key(KeyCode::Char(':'), n),
        key(KeyCode::Char('3'), n),
        key(KeyCode::Enter, n),
        key(KeyCode::Char('m'), n),
        release(KeyCode::Char('m')),
        key(KeyCode::Char('s'), n),
        key(KeyCode::Char('j'), n),
        Event::Paste("ignored".into()),
    ]);
    events
}

fn first_part() -> Vec<Event> {
    let key = |c: KeyCode, m: KeyModifiers| Event::Key(KeyEvent::new(c, m));
    let release = |c: KeyCode| Event::Key(KeyEvent::new_with_kind(c, KeyModifiers::NONE, KeyEventKind::Release));
    let n = KeyModifiers::NONE;
    vec![
        key(KeyCode::Char('1'), n),
        key(KeyCode::Char('2'), n),
        key(KeyCode::Char('k'), n),
        release(KeyCode::Char('k')),
        Event::FocusLost,
        key(KeyCode::Char('L'), KeyModifiers::SHIFT),
        key(KeyCode::BackTab, KeyModifiers::SHIFT),
        key(KeyCode::Char('p'), n),
        key(KeyCode::Char('#'), n),
        key(KeyCode::Char('<'), n),
        Event::FocusGained,
        Event::Resize(100, 30),
        key(KeyCode::Char('r'), n),
        key(KeyCode::Char('u'), n),
        key(KeyCode::Char('r'), KeyModifiers::CONTROL),
    ]
}

fn run_events(events: Vec<Event>, size: (u16, u16)) -> App {
    let mut app = App::new(scene(), None).unwrap();
    let mut terminal = Terminal::new(TestBackend::new(size.0, size.1)).unwrap();
    app::run(&mut terminal, &mut app, &mut events.into_iter(), &mut |_, _| {}).unwrap();
    app
}

#[test]
fn a_recorded_session_replays_to_the_same_final_state() {
    let size = (90, 26);
    // Where vertex 20 is drawn after the first part of the session.
    let probe = run_events(first_part(), size);
    let grab = probe.viewport().unwrap().world_to_cell(probe.state().point(20)).expect("vertex 20 is on the canvas");

    // The session, recorded on its way into the editor's run loop.
    let mut app = App::new(scene(), None).unwrap();
    let mut terminal = Terminal::new(TestBackend::new(size.0, size.1)).unwrap();
    let mut recorder = Recorder::new(Vec::new(), session(grab).into_iter(), size, "the built-in scene").unwrap();
    app::run(&mut terminal, &mut app, &mut recorder, &mut |_, _| {}).unwrap();
    let text = String::from_utf8(recorder.finish().unwrap()).unwrap();
    let live = app.result_scene().to_json();
    assert!(text.starts_with("# flexcurve key script"), "{text}");
    assert!(text.contains("@resize 90 26\n12kL<S-Tab>p<Hash><lt>\n@resize 100 30\nr"), "{text}");
    assert!(text.contains(&format!("@mouse down {} {}\n", grab.0, grab.1)), "{text}");
    assert!(!text.contains("ignored"), "pastes are not recorded:\n{text}");
    // The drag did move vertex 20 (so the mouse part of the comparison means something).
    assert!(
        (app.state().point(20) - probe.state().point(20)).norm() > 1e-3,
        "the drag should have moved vertex 20"
    );

    // Replayed from its text, starting at another size: the recorded
    // @resize puts it back.
    let replay = playback::run(scene(), text.as_str(), (80, 24)).unwrap();
    assert_eq!(replay.final_scene.to_json(), live, "script:\n{text}");
    // And the session did change the curve (so the comparison means something).
    assert_ne!(live, App::new(scene(), None).unwrap().result_scene().to_json());
}

#[test]
fn cancel_cancels_the_solve_of_the_event_before_it() {
    let opened = App::new(scene(), None).unwrap().result_scene().to_json();
    let out = playback::run(scene(), "3k\n@cancel\n@snapshot after", (80, 24)).unwrap();
    assert_eq!(out.final_scene.to_json(), opened, "a cancelled move changes nothing");
    assert!(out.frames[0].1.contains("cancelled"), "{}", out.frames[0].1);
    // Without the cancel the same key does move the curve.
    let moved = playback::run(scene(), "3k", (80, 24)).unwrap();
    assert_ne!(moved.final_scene.to_json(), opened);
    // Later solves are not cancelled.
    let later = playback::run(scene(), "3k\n@cancel\n3k", (80, 24)).unwrap();
    assert_eq!(later.final_scene.to_json(), moved.final_scene.to_json());
}

#[test]
fn a_cancel_after_an_event_that_solves_nothing_is_an_error() {
    for text in ["g\n@cancel\nk", "3k?\n@cancel"] {
        match playback::run(scene(), text, (80, 24)) {
            Err(PlaybackError::NothingToCancel { at }) => assert_eq!(at.column, 1, "{text}"),
            other => panic!("{text}: expected NothingToCancel, got {other:?}"),
        }
    }
}

/// Hands out events; arms the editor's interrupt (which then cancels the
/// next solve) when it hands out the event at index `arm_at`.
struct Arming {
    events: std::vec::IntoIter<Event>,
    index: usize,
    arm_at: usize,
    armed: std::rc::Rc<std::cell::Cell<bool>>,
}

impl app::EventSource for Arming {
    fn next_event(&mut self) -> std::io::Result<Option<Event>> {
        if self.index == self.arm_at {
            self.armed.set(true);
        }
        self.index += 1;
        Ok(self.events.next())
    }
}

#[test]
fn a_recorded_cancel_replays_as_a_cancel() {
    let size = (80, 24);
    let events: Vec<Event> = Script::parse("2K 5l 3j").unwrap().steps().iter().filter_map(|s| match s {
        playback::Step::Event(e) => Some(e.clone()),
        _ => None,
    }).collect();
    let mut app = App::new(scene(), None).unwrap();
    let armed = std::rc::Rc::new(std::cell::Cell::new(false));
    // Cancel the solve of `l` (index 3: '2', 'K', '5', 'l').
    let source = Arming { events: events.into_iter(), index: 0, arm_at: 3, armed: std::rc::Rc::clone(&armed) };
    let mut recorder = Recorder::new(Vec::new(), source, size, "the built-in scene").unwrap();
    let note = recorder.cancel_note();
    let flag = std::rc::Rc::clone(&armed);
    app.set_interrupt(move || {
        let cancel = flag.replace(false);
        if cancel {
            note.note();
        }
        cancel
    });
    let mut terminal = Terminal::new(TestBackend::new(size.0, size.1)).unwrap();
    app::run(&mut terminal, &mut app, &mut recorder, &mut |_, _| {}).unwrap();
    let text = String::from_utf8(recorder.finish().unwrap()).unwrap();
    assert!(text.contains("2K5l\n@cancel\n3j"), "{text}");
    let replay = playback::run(scene(), text.as_str(), size).unwrap();
    assert_eq!(replay.final_scene.to_json(), app.result_scene().to_json(), "{text}");
    // The cancel mattered: without it the replay ends elsewhere.
    let uncancelled = playback::run(scene(), text.replace("@cancel\n", "").as_str(), size).unwrap();
    assert_ne!(uncancelled.final_scene.to_json(), app.result_scene().to_json());
}

#[test]
fn the_recorder_counts_the_events_the_editor_counts() {
    // App::handle_event keeps its own list of the events it acts on; the
    // recorder's rule must agree with it on every kind of event.
    let mut app = App::new(scene(), None).unwrap();
    app.start_recording();
    let events = session((10, 10));
    for e in &events {
        app.handle_event(e);
    }
    let recorded: Vec<Event> = events.iter().filter(|e| flexcurve::playback::record::counts(e)).cloned().collect();
    assert_eq!(app.recorded_events(), recorded.as_slice());
    assert!(recorded.len() < events.len(), "the session has events that do not count");
}

/// Each error the editor makes counts, the same one made again by another
/// key too (a reviewer's `zz` counted one); a message left showing while
/// later keys make no new error counts once.
#[test]
fn every_error_made_counts_once() {
    let count = |keys: &str| playback::run(scene(), keys, (80, 24)).unwrap().errors.len();
    assert_eq!(count("zz"), 2);
    assert_eq!(count("z5z"), 2);
    assert_eq!(count("<F7><F7><F7>"), 3);
    assert_eq!(count("z5"), 1, "the digit makes no error; z's message still shows");
    assert_eq!(count("zl"), 1);
    assert_eq!(count("l"), 0);
}

/// A time limit runs each solve on a worker thread (so that it can be
/// cancelled); a failed solve there leaves the editor's solver as a solve
/// in place does, so a script with a failed solve (a moment on a curve
/// whose pins were dropped: no equilibrium) and drags after it replays the
/// same, Newton counts included, with a limit as without.
#[test]
fn a_time_limit_changes_nothing_that_finishes_within_it() {
    let script = "gd G kkk m kkk @snapshot end";
    let plain = playback::run(scene(), script, (80, 24)).unwrap();
    assert!(plain.errors.iter().any(|(_, text)| text.contains("failed")), "{:?}", plain.errors);
    let limited = playback::run_within(scene(), script, (80, 24), Some(std::time::Duration::from_secs(600))).unwrap();
    assert_eq!(state_json(&limited), state_json(&plain));
    assert_eq!(limited.frames, plain.frames);
}
