//! Key handling: sequences of events drive the real keymap and update (and
//! the real run loop, so that the canvas exists for steps and the mouse),
//! and the resulting state is checked.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use flexcurve::app::{self, App, Mode};
use flexcurve::model::Dof;
use flexcurve::scene::Scene;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

fn key(c: char) -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
}

fn code(code: KeyCode, mods: KeyModifiers) -> Event {
    Event::Key(KeyEvent::new(code, mods))
}

fn keys(s: &str) -> Vec<Event> {
    s.chars()
        .map(|c| match c {
            '\n' => code(KeyCode::Enter, KeyModifiers::NONE),
            c => key(c),
        })
        .collect()
}

fn mouse(kind: MouseEventKind, col: u16, row: u16) -> Event {
    Event::Mouse(MouseEvent { kind, column: col, row, modifiers: KeyModifiers::NONE })
}

/// Runs the loop on an 80x24 TestBackend.
fn drive(app: &mut App, events: Vec<Event>) {
    let mut terminal = Terminal::new(TestBackend::new(80, 24)).unwrap();
    app::run(&mut terminal, app, &mut events.into_iter(), &mut |_, _| {}).unwrap();
}

/// A fresh directory of this test run's own for files a test writes
/// (`name` tells the tests apart; each removes its directory at the end).
fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexcurve-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn default_app() -> App {
    App::new(app::default_scene(), None).unwrap()
}

#[test]
fn selection_keys() {
    let mut a = default_app();
    assert_eq!(a.selected(), 39, "starts on the free end");
    drive(&mut a, keys("g"));
    assert_eq!(a.selected(), 0);
    drive(&mut a, vec![code(KeyCode::Tab, KeyModifiers::NONE)]);
    assert_eq!(a.selected(), 1);
    drive(&mut a, vec![key('3'), code(KeyCode::Tab, KeyModifiers::NONE)]);
    assert_eq!(a.selected(), 4, "a count repeats Tab");
    // What terminals send for S-Tab: BackTab with shift.
    drive(&mut a, vec![code(KeyCode::BackTab, KeyModifiers::SHIFT)]);
    assert_eq!(a.selected(), 3);
    drive(&mut a, vec![code(KeyCode::BackTab, KeyModifiers::SHIFT); 5]);
    assert_eq!(a.selected(), 38, "wraps around");
    drive(&mut a, vec![code(KeyCode::Char('G'), KeyModifiers::SHIFT)]);
    assert_eq!(a.selected(), 39);
    drive(&mut a, keys("17G"));
    assert_eq!(a.selected(), 17);
    drive(&mut a, keys(":25\n"));
    assert_eq!(a.selected(), 25);
    assert_eq!(a.mode(), &Mode::Normal);
    drive(&mut a, keys("99G"));
    assert_eq!(a.selected(), 25, "no vertex 99: unchanged");
    assert!(a.message().unwrap().error);
    assert!(a.message().unwrap().text.contains("no vertex 99"));
    // Home and End as g and G, F1 as ? (a newcomer's keys that did nothing)
    drive(&mut a, vec![code(KeyCode::Home, KeyModifiers::NONE)]);
    assert_eq!(a.selected(), 0);
    drive(&mut a, vec![code(KeyCode::End, KeyModifiers::NONE)]);
    assert_eq!(a.selected(), 39);
    drive(&mut a, vec![key('7'), code(KeyCode::End, KeyModifiers::NONE)]);
    assert_eq!(a.selected(), 7, "a count on End as on G");
    drive(&mut a, vec![code(KeyCode::F(1), KeyModifiers::NONE)]);
    assert!(matches!(a.mode(), Mode::Help { .. }), "{:?}", a.mode());
    drive(&mut a, vec![code(KeyCode::F(1), KeyModifiers::NONE)]);
    assert_eq!(a.mode(), &Mode::Normal, "F1 closes the help too");
}

#[test]
fn key_releases_do_not_count() {
    let mut a = default_app();
    let mut release = KeyEvent::new(KeyCode::Char('g'), KeyModifiers::NONE);
    release.kind = KeyEventKind::Release;
    drive(&mut a, vec![Event::Key(release)]);
    assert_eq!(a.selected(), 39);
}

#[test]
fn a_move_is_a_prescribed_position_and_counts_multiply() {
    let mut a = default_app();
    drive(&mut a, keys("k"));
    let step = a.viewport().unwrap().cell_width();
    let c = &a.problem().constraints;
    assert_eq!(c.get(39, Dof::X), Some(195.0));
    assert_eq!(c.get(39, Dof::Y), Some(step));
    // The solver holds prescribed values exactly.
    assert_eq!(a.state().point(39).y, step);
    drive(&mut a, keys("10l"));
    let c = &a.problem().constraints;
    assert!((c.get(39, Dof::X).unwrap() - (195.0 + 10.0 * step)).abs() < 1e-12);
    assert_eq!(c.get(39, Dof::Y), Some(step));
    // The tip left the canvas: the view followed it at the same zoom, so a
    // step is still one cell of the same width.
    let vp = a.viewport().unwrap();
    assert!(vp.world_to_cell(a.state().point(39)).is_some(), "the view follows the tip");
    assert_eq!(vp.cell_width(), step);
    drive(&mut a, keys("2J"));
    let y = a.problem().constraints.get(39, Dof::Y).unwrap();
    assert!((y - (step - 16.0 * step)).abs() < 1e-12, "J is 8 steps, twice");
    // The clamp at vertex 0 holds.
    assert_eq!(a.state().point(0), flexcurve::model::Point::new(0.0, 0.0));
    assert_eq!(a.state().theta(0), 0.0);
    assert_eq!(a.history_len(), (3, 0), "one undo step per command, whatever the count");
}

#[test]
fn pins_toggle() {
    let mut a = default_app();
    drive(&mut a, keys("20G"));
    let at = a.state().point(20);
    drive(&mut a, keys("p"));
    let c = &a.problem().constraints;
    assert_eq!((c.get(20, Dof::X), c.get(20, Dof::Y), c.get(20, Dof::Theta)), (Some(at.x), Some(at.y), None));
    drive(&mut a, keys("p"));
    assert!(!a.problem().constraints.iter().any(|c| c.vertex == 20));
    drive(&mut a, keys("x"));
    let c = &a.problem().constraints;
    assert!(c.is_set(20, Dof::X) && !c.is_set(20, Dof::Y));
    drive(&mut a, keys("y"));
    let c = &a.problem().constraints;
    assert!(c.is_set(20, Dof::X) && c.is_set(20, Dof::Y));
    drive(&mut a, keys("x"));
    let c = &a.problem().constraints;
    assert!(!c.is_set(20, Dof::X) && c.is_set(20, Dof::Y), "y stays: a sliding pin");
    drive(&mut a, keys("t"));
    assert!(a.problem().constraints.is_set(20, Dof::Theta));
    drive(&mut a, keys("c"));
    let c = &a.problem().constraints;
    assert!(Dof::ALL.iter().all(|d| c.is_set(20, *d)), "clamp adds the missing pins");
    drive(&mut a, keys("c"));
    assert!(!a.problem().constraints.iter().any(|c| c.vertex == 20), "and a second c releases all");
    drive(&mut a, keys("ptd"));
    assert!(!a.problem().constraints.iter().any(|c| c.vertex == 20), "d releases every pin");
    // Vertex 0's clamp was never touched.
    assert!(Dof::ALL.iter().all(|d| a.problem().constraints.is_set(0, *d)));
}

#[test]
fn undo_and_redo_restore_exactly() {
    let mut a = default_app();
    let s0 = a.state().clone();
    drive(&mut a, keys("kkk"));
    let s3 = a.state().clone();
    drive(&mut a, keys("p"));
    assert!(a.problem().constraints.get(39, Dof::X).is_none());
    drive(&mut a, keys("u"));
    assert_eq!(a.state(), &s3);
    assert!(a.problem().constraints.get(39, Dof::X).is_some(), "undo brings the pin back");
    drive(&mut a, keys("3u"));
    assert_eq!(a.state(), &s0);
    // (the message names every edit undone, not the last only)
    let said = &a.message().unwrap().text;
    assert!(said.starts_with("undone 3 edits: ") && said.matches("move vertex 39").count() == 3, "{said}");
    // fewer edits than the count asked for: those taken back, and that
    // there was no more (it said "nothing to undo" only)
    let mut b = default_app();
    drive(&mut b, keys("k2u"));
    assert_eq!(b.message().unwrap().text, "undone: move vertex 39 (nothing more to undo)");
    drive(&mut b, vec![key('3'), code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert_eq!(b.message().unwrap().text, "redone: move vertex 39 (nothing more to redo)");
    assert!(a.problem().constraints.get(39, Dof::X).is_none());
    drive(&mut a, keys("u"));
    assert_eq!(a.message().unwrap().text, "nothing to undo");
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL); 3]);
    assert_eq!(a.state(), &s3);
    assert_eq!(a.history_len(), (3, 1));
    // A new edit forgets the redo.
    drive(&mut a, keys("h"));
    assert_eq!(a.history_len(), (4, 0));
    // The rest shape never changes.
    assert_eq!(a.problem().curve, default_app().problem().curve);
}

/// After an undo the status line shows the solve that reached the restored
/// state, with its time, as it did then (it showed that state's iterations
/// and residual without a time, as if just solved); a redo likewise.
#[test]
fn undo_and_redo_restore_the_solve_the_status_line_showed() {
    let mut a = default_app();
    a.set_show_timing(true);
    drive(&mut a, keys("kkk"));
    let (first, status) = (a.last_solve().cloned().unwrap(), a.solve_status());
    assert!(status.contains(" ms"), "{status}");
    drive(&mut a, keys("10l"));
    assert_ne!(a.last_solve().unwrap().report, first.report);
    let later = a.solve_status();
    drive(&mut a, keys("u"));
    assert_eq!(a.last_solve(), Some(&first));
    assert_eq!(a.solve_status(), status);
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert_eq!(a.solve_status(), later);
}

/// An undo brings the view back to the restored selection as the edit took
/// it away (the view followed `300l` and stayed there after `u`, the curve
/// off the canvas); a redo likewise.
#[test]
fn undo_and_redo_bring_the_view_back_to_the_selection() {
    let mut a = default_app();
    drive(&mut a, keys("300l"));
    let seen = |a: &App| a.viewport().unwrap().world_to_cell(a.state().point(39)).is_some();
    assert!(seen(&a), "the view follows the tip");
    let far = a.viewport().unwrap().x_bounds();
    let before = default_app();
    drive(&mut a, keys("u"));
    // (the frame drawn after the undo is the one that shows where it went)
    drive(&mut a, vec![]);
    assert!(seen(&a), "after the undo: {:?} against {far:?}", a.viewport().unwrap().x_bounds());
    // the view the edit started from, the whole rod in it, not one scrolled
    // just enough to show the tip
    let mut b = before;
    drive(&mut b, vec![]);
    assert_eq!(a.viewport().unwrap().x_bounds(), b.viewport().unwrap().x_bounds());
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    drive(&mut a, vec![]);
    assert!(seen(&a), "after the redo");
}

/// A count of 0 is read as 1 by every key but `G` (whose count is a
/// vertex): `0k` moved one step and `0r` turned one, but `0u` undid nothing.
#[test]
fn a_count_of_zero_is_one_but_on_g() {
    let mut a = default_app();
    drive(&mut a, keys("k"));
    let one = a.state().clone();
    drive(&mut a, keys("k0u"));
    assert_eq!(a.state(), &one, "0u undoes one edit");
    drive(&mut a, vec![code(KeyCode::Tab, KeyModifiers::NONE)]);
    let after_tab = a.selected();
    drive(&mut a, keys("0"));
    drive(&mut a, vec![code(KeyCode::Tab, KeyModifiers::NONE)]);
    assert_ne!(a.selected(), after_tab, "0 Tab moves the selection as Tab does");
    drive(&mut a, keys("0G"));
    assert_eq!(a.selected(), 0, "0G selects vertex 0");
}

/// The command line edits where its cursor is (a mistyped path fixed
/// without retyping it) and recalls earlier lines with Up and Down, those
/// beginning with what is typed first; Esc drops it, Backspace on an empty
/// line leaves it, as before.
#[test]
fn the_command_line_edits_at_its_cursor_and_recalls_earlier_lines() {
    let dir = scratch_dir("line-edit");
    let nokey = |c| code(c, KeyModifiers::NONE);
    let ctrl = |c| code(KeyCode::Char(c), KeyModifiers::CONTROL);
    let mut a = default_app();
    // ":w DIR/ot.json", then the cursor back to "t" and "u" typed there
    let mut events = keys(&format!(":w {}/ot.json", dir.display()));
    events.extend(vec![nokey(KeyCode::Left); 6]);
    events.push(key('u'));
    drive(&mut a, events);
    let fixed = format!("w {}/out.json", dir.display());
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text() == fixed), "{:?}", a.mode());
    drive(&mut a, vec![nokey(KeyCode::Enter)]);
    assert!(dir.join("out.json").exists() && !dir.join("ot.json").exists(), "{:?}", a.message());
    // C-w deletes the path; C-u the rest; Del under the cursor; C-b, C-e the ends
    drive(&mut a, keys(":w a b"));
    drive(&mut a, vec![ctrl('w')]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text() == "w a "), "{:?}", a.mode());
    drive(&mut a, vec![ctrl('b'), nokey(KeyCode::Delete), ctrl('e')]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text() == " a " && l.split().1.is_empty()), "{:?}", a.mode());
    drive(&mut a, vec![ctrl('u')]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text().is_empty()), "{:?}", a.mode());
    drive(&mut a, vec![nokey(KeyCode::Backspace)]);
    assert_eq!(a.mode(), &Mode::Normal, "Backspace on an empty line leaves it");
    // recall: ":12", ":30", then ":" Up Up Enter runs ":12" again
    drive(&mut a, keys(":12
:30
"));
    assert_eq!(a.selected(), 30);
    drive(&mut a, keys(":"));
    drive(&mut a, vec![nokey(KeyCode::Up), nokey(KeyCode::Up), nokey(KeyCode::Enter)]);
    assert_eq!(a.selected(), 12);
    // what is typed first filters: ":w" Up recalls the save, not the numbers
    drive(&mut a, keys(":w"));
    drive(&mut a, vec![nokey(KeyCode::Up)]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text().ends_with("out.json")), "{:?}", a.mode());
    drive(&mut a, vec![nokey(KeyCode::Down)]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text() == "w"), "back to what was typed: {:?}", a.mode());
    drive(&mut a, vec![nokey(KeyCode::Esc)]);
    assert_eq!(a.mode(), &Mode::Normal);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `:w FILE` does not write over a file that exists and is not a scene (a
/// mistyped name replaced it); `:w!` does; a scene is written over, so that
/// a script's `:w out.json` runs again.
#[test]
fn saving_over_a_file_that_is_no_scene_asks_for_w_bang() {
    let dir = scratch_dir("wbang");
    let notes = dir.join("notes.json");
    std::fs::write(&notes, "{\"precious\": true}").unwrap();
    let mut a = default_app();
    drive(&mut a, keys(&format!(":w {}\n", notes.display())));
    let m = a.message().unwrap();
    assert!(m.error && m.text.contains("exists and is not a scene") && m.text.contains(":w! "), "{m:?}");
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "{\"precious\": true}");
    drive(&mut a, keys(&format!(":w! {}\n", notes.display())));
    assert!(!a.message().unwrap().error, "{:?}", a.message());
    assert!(flexcurve::scene::Scene::load(&notes).is_ok(), "written over");
    // a scene is written over without asking, and :w again
    let mut b = default_app();
    drive(&mut b, keys(&format!("k:w {}\n", notes.display())));
    assert!(!b.message().unwrap().error, "{:?}", b.message());
    drive(&mut b, keys("k:w\n"));
    assert!(!b.message().unwrap().error, "{:?}", b.message());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rotation_moment_model_and_theory() {
    let mut a = default_app();
    drive(&mut a, keys("2r"));
    let t = a.problem().constraints.get(39, Dof::Theta).unwrap();
    assert!((t - 2.0 * app::update::ROTATION_STEP).abs() < 1e-15);
    assert_eq!(a.state().theta(39), t);
    drive(&mut a, keys("R"));
    let t = a.problem().constraints.get(39, Dof::Theta).unwrap();
    assert!((t - app::update::ROTATION_STEP).abs() < 1e-15);

    let mut b = default_app();
    drive(&mut b, keys("3m"));
    let load = b.problem().loads.iter().find(|l| l.vertex == 39).unwrap();
    // E I (2 pi / 16) / L per step, with E = I = 1, L = 195.
    assert!((load.moment - 3.0 * std::f64::consts::PI / (8.0 * 195.0)).abs() < 1e-12);
    assert!(b.state().theta(39) > 0.0, "a counter-clockwise moment turns the end up");
    drive(&mut b, keys("n"));
    assert!(b.problem().loads.is_empty());
    assert!(b.state().theta(39).abs() < 1e-9, "without the moment the rod is straight again");

    let mut c = default_app();
    drive(&mut c, keys("5k"));
    let names: Vec<&str> = (0..3)
        .map(|_| {
            drive(&mut c, keys("s"));
            c.problem().model.name()
        })
        .collect();
    assert_eq!(names, ["corotational", "linear", "nonlinear"]);
    drive(&mut c, keys("b"));
    assert_eq!(c.problem().material.theory.name(), "timoshenko");
    drive(&mut c, keys("u"));
    assert_eq!(c.problem().material.theory.name(), "euler-bernoulli");
}

#[test]
fn a_failed_solve_changes_nothing() {
    let mut a = default_app();
    drive(&mut a, keys("gd"));
    let before = (a.state().clone(), a.problem().clone(), a.history_len());
    drive(&mut a, keys("Gm"));
    let m = a.message().unwrap();
    assert!(m.error && m.text.contains("failed"), "{m:?}");
    assert_eq!(a.state(), &before.0);
    assert_eq!(a.problem(), &before.1);
    assert_eq!(a.history_len(), before.2);
}

#[test]
fn quitting_asks_when_there_are_unsaved_changes() {
    let mut a = default_app();
    drive(&mut a, keys("q"));
    assert!(a.should_quit(), "nothing to save: quits at once");

    let mut a = default_app();
    drive(&mut a, keys("kq"));
    assert!(!a.should_quit());
    assert_eq!(a.mode(), &Mode::ConfirmQuit);
    drive(&mut a, vec![code(KeyCode::Esc, KeyModifiers::NONE)]);
    assert_eq!(a.mode(), &Mode::Normal);
    drive(&mut a, keys("qy"));
    assert!(!a.should_quit(), "no file to save to: stays");
    assert!(a.message().unwrap().text.contains(":w FILE"));
    drive(&mut a, keys("qn"));
    assert!(a.should_quit());

    let mut a = default_app();
    drive(&mut a, keys("k:q!\n"));
    assert!(a.should_quit());
}

#[test]
fn saving_keeps_state_and_constraints() {
    let dir = scratch_dir("app-keys");
    let path = dir.join("bent.json");
    let mut a = default_app();
    drive(&mut a, keys("5k20Gxm"));
    drive(&mut a, keys(&format!(":w {}\n", path.display())));
    assert!(!a.is_dirty(), "{:?}", a.message());
    assert_eq!(a.path(), Some(path.as_path()));

    let reopened = App::new(Scene::load(&path).unwrap(), Some(path.clone())).unwrap();
    assert_eq!(reopened.problem().constraints, a.problem().constraints);
    assert_eq!(reopened.problem().loads, a.problem().loads);
    for i in 0..40 {
        let d = (reopened.state().point(i) - a.state().point(i)).norm();
        assert!(d < 1e-9, "vertex {i} moved by {d} on reopening");
    }
    // C-s saves to the same file; :wq saves and quits.
    let mut b = reopened;
    drive(&mut b, keys("k"));
    assert!(b.is_dirty());
    drive(&mut b, vec![code(KeyCode::Char('s'), KeyModifiers::CONTROL)]);
    assert!(!b.is_dirty());
    drive(&mut b, keys("k:wq\n"));
    assert!(b.should_quit() && !b.is_dirty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Undo and redo back to the state the file holds leave nothing unsaved,
/// as in a text editor ("[+]" cleared, q quits without asking); any other
/// state is unsaved, a new edit after an undo included.
#[test]
fn undoing_back_to_the_saved_state_leaves_nothing_unsaved() {
    let mut a = default_app();
    drive(&mut a, keys("k"));
    assert!(a.is_dirty());
    drive(&mut a, keys("u"));
    assert!(!a.is_dirty(), "back to the scene as opened");
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert!(a.is_dirty(), "redone");
    let dir = scratch_dir("app-keys-undo");
    let path = dir.join("saved.json");
    drive(&mut a, keys(&format!("k:w {}\n", path.display())));
    assert!(!a.is_dirty());
    drive(&mut a, keys("uu"));
    assert!(a.is_dirty(), "the opened scene is not what the file holds now");
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert!(a.is_dirty(), "one redo short");
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert!(!a.is_dirty(), "redone up to the saved state");
    drive(&mut a, keys("kuj"));
    assert!(a.is_dirty(), "a new edit after an undo: another state");
    drive(&mut a, keys("u"));
    assert!(!a.is_dirty());
    // Undone past the save, then a new edit: a state the file never held,
    // though as many edits from the start as the saved one.
    drive(&mut a, keys("uj"));
    assert!(a.is_dirty(), "a new edit from before the save");
    drive(&mut a, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert!(a.is_dirty(), "nothing to redo: still the new edit");
    drive(&mut a, keys("u"));
    assert!(a.is_dirty(), "undone to before the save");
    drive(&mut a, keys("k"));
    drive(&mut a, keys(&format!(":w {}\n", path.display())));
    drive(&mut a, keys("ku"));
    assert!(!a.is_dirty());
    drive(&mut a, keys("q"));
    assert!(a.should_quit(), "q quits without asking");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `:w` onto the file the session is recorded to (`--record`) is refused:
/// it would replace the recording with the scene. Elsewhere it saves.
#[test]
fn saving_over_the_recording_is_refused() {
    let dir = scratch_dir("app-keys-rec");
    let rec = dir.join("session.keys");
    std::fs::write(&rec, "# a recording\n").unwrap();
    let mut a = default_app();
    a.set_recording_file(Some(rec.clone()));
    drive(&mut a, keys(&format!("k:w {}\n", rec.display())));
    let m = a.message().expect("a message");
    assert!(m.error && m.text.contains("is the file this session is recorded to"), "{m:?}");
    assert_eq!(std::fs::read_to_string(&rec).unwrap(), "# a recording\n", "the recording is kept");
    assert!(a.is_dirty());
    let other = dir.join("scene.json");
    drive(&mut a, keys(&format!(":w {}\n", other.display())));
    assert!(other.is_file() && !a.is_dirty(), "{:?}", a.message());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mouse_press_selects_and_drag_moves() {
    let mut a = default_app();
    drive(&mut a, vec![]);
    let vp = a.viewport().unwrap();
    let (col, row) = vp.world_to_cell(a.state().point(20)).unwrap();
    drive(&mut a, vec![mouse(MouseEventKind::Down(MouseButton::Left), col, row)]);
    assert_eq!(a.selected(), 20);
    drive(
        &mut a,
        vec![
            mouse(MouseEventKind::Drag(MouseButton::Left), col, row - 2),
            mouse(MouseEventKind::Drag(MouseButton::Left), col, row - 4),
            mouse(MouseEventKind::Up(MouseButton::Left), col, row - 4),
        ],
    );
    let target = vp.cell_to_world(col, row - 4);
    assert_eq!(a.state().point(20), target, "dragged to the pointer's cell centre");
    assert_eq!(a.history_len(), (1, 0), "a whole drag is one undo step");
    drive(&mut a, keys("u"));
    assert_eq!(a.state(), default_app().state());
}

/// A press too far from every vertex to grab one selects the nearest; a
/// drag then moves nothing and says why (it was dropped without a word).
#[test]
fn a_drag_after_a_press_too_far_to_grab_says_why_nothing_moves() {
    let mut a = default_app();
    drive(&mut a, vec![]);
    let vp = a.viewport().unwrap();
    let (col, row) = vp.world_to_cell(a.state().point(20)).unwrap();
    let far = row.checked_sub(6).unwrap_or(row + 6);
    let before = a.state().clone();
    drive(&mut a, vec![mouse(MouseEventKind::Down(MouseButton::Left), col, far)]);
    assert_eq!(a.selected(), 20);
    assert!(a.message().is_none_or(|m| !m.text.contains("too far")), "a press alone says nothing");
    drive(&mut a, vec![mouse(MouseEventKind::Drag(MouseButton::Left), col + 2, far), mouse(MouseEventKind::Up(MouseButton::Left), col + 2, far)]);
    assert_eq!(a.state(), &before, "nothing moved");
    let m = a.message().expect("a message");
    assert!(!m.error && m.text.contains("vertex 20 is selected but was too far"), "{m:?}");
    assert_eq!(a.history_len(), (0, 0));
}

/// A moment on a vertex whose rotation is held bends nothing; the status
/// line says the support takes it.
#[test]
fn a_moment_on_a_held_rotation_says_the_support_takes_it() {
    let mut a = default_app();
    drive(&mut a, keys("gm"));
    let m = a.message().expect("a message");
    assert!(!m.error && m.text.contains("its rotation is held"), "{m:?}");
    drive(&mut a, keys("Gm"));
    assert!(a.message().is_none_or(|m| !m.text.contains("rotation is held")), "{:?}", a.message());
    // a moment taken back (m, then M) leaves no load to speak of
    let mut a = default_app();
    drive(&mut a, keys("gmM"));
    assert!(a.message().is_none_or(|m| !m.text.contains("rotation is held")), "{:?}", a.message());
}

/// C-l paints the screen again (stray output scrolled it): a command, not
/// "no command on this key", and the frame drawn after it is the same.
#[test]
fn control_l_redraws() {
    let mut a = default_app();
    drive(&mut a, keys("3l"));
    let before = a.state().clone();
    drive(&mut a, vec![code(KeyCode::Char('l'), KeyModifiers::CONTROL)]);
    assert!(a.message().is_none(), "{:?}", a.message());
    assert_eq!(a.state(), &before);
}

/// Releasing one pin of a vertex that keeps others says what still holds
/// it and how it may move (`x` on a pinned position leaves it sliding
/// along x, which the help's "x only" could not tell).
#[test]
fn releasing_one_pin_says_what_still_holds_the_vertex() {
    let mut a = default_app();
    drive(&mut a, keys("10Gpx"));
    let m = a.message().expect("a message");
    assert_eq!(m.text, "unpin x of vertex 10; still held: y: it slides along x", "{m:?}");
    drive(&mut a, keys("tp"));
    assert!(a.message().is_none_or(|m| !m.text.contains("still held")), "pinning says nothing more: {:?}", a.message());
    drive(&mut a, keys("p"));
    assert_eq!(a.message().unwrap().text, "unpin position of vertex 10; still held: θ");
}

/// A count on a key that takes none does the command once and says so
/// (`5s` switched the model once, silently); keys that take counts, and a
/// count of 1, say nothing of it.
#[test]
fn a_count_on_a_key_that_takes_none_is_said_to_be_ignored() {
    let mut a = default_app();
    drive(&mut a, keys("5s"));
    assert_eq!(a.problem().model, flexcurve::model::ModelKind::Corotational, "switched once");
    assert_eq!(a.message().map(|m| m.text.as_str()), Some("the corotational model (count 5 ignored: this key does it once)"));
    drive(&mut a, keys("3v"));
    let m = a.message().unwrap();
    assert!(!m.error && m.text.starts_with("rest shape shown") && m.text.ends_with("(count 3 ignored: this key does it once)"), "{m:?}");
    for k in ["3l", "1s", "2u"] {
        drive(&mut a, keys(k));
        assert!(a.message().is_none_or(|m| !m.text.contains("ignored")), "{k}: {:?}", a.message());
    }
}

#[test]
fn recording_keeps_every_counted_event() {
    let mut a = default_app();
    a.start_recording();
    let mut release = KeyEvent::new(KeyCode::Char('k'), KeyModifiers::NONE);
    release.kind = KeyEventKind::Release;
    drive(&mut a, vec![key('1'), key('0'), Event::Key(release), key('l'), Event::Resize(90, 30)]);
    assert_eq!(a.recorded_events().len(), 4);
}

#[test]
fn giant_counts_are_bounded() {
    let mut a = default_app();
    drive(&mut a, keys("99999999999999999999999G"));
    assert_eq!(a.selected(), 39, "no such vertex: an error, not a hang");
    assert!(a.message().unwrap().text.contains(&app::keymap::MAX_COUNT.to_string()));
    // a number too large for an index after `:` is no vertex either (it said "unknown command")
    drive(&mut a, keys(":99999999999999999999\n"));
    let m = a.message().unwrap();
    assert!(m.error && m.text.starts_with("no vertex 99999999999999999999: the curve has vertices 0 to 39"), "{m:?}");
}

#[test]
fn readme_lists_the_key_table() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("<!-- keys:begin -->\n").expect("README has the keys:begin marker") + 20;
    let end = readme.find("<!-- keys:end -->").expect("README has the keys:end marker");
    let expected = app::commands::markdown();
    if readme[start..end] != expected {
        // Regenerate with: UPDATE_README=1 cargo test --test app_keys readme
        if std::env::var_os("UPDATE_README").is_some() {
            let updated = format!("{}{}{}", &readme[..start], expected, &readme[end..]);
            std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"), updated).unwrap();
        }
        panic!("README's key list differs from commands::markdown():\n{expected}");
    }
}

#[test]
fn esc_typed_just_before_a_key_still_counts_as_both() {
    // Terminals send Esc then q, typed quickly, as Alt+q.
    let mut a = default_app();
    drive(&mut a, vec![key('k'), code(KeyCode::Char('q'), KeyModifiers::ALT)]);
    assert_eq!(a.mode(), &Mode::ConfirmQuit);
    // Esc then a digit: the Esc clears the message, the digit starts a count
    // (it used to leave the message showing, over the count).
    let mut b = default_app();
    drive(&mut b, vec![key('z')]);
    assert!(b.message().is_some_and(|m| m.error), "{:?}", b.message());
    drive(&mut b, vec![code(KeyCode::Char('5'), KeyModifiers::ALT)]);
    let mut c = default_app();
    drive(&mut c, vec![key('z'), code(KeyCode::Esc, KeyModifiers::NONE), key('5')]);
    assert_eq!(b.message(), c.message(), "the message as after Esc 5");
    assert_eq!(b.message(), None);
    drive(&mut b, vec![key('l')]);
    drive(&mut c, vec![key('l')]);
    assert_eq!(b.state(), c.state(), "Alt+5 l moves as Esc 5 l");
    let mut d = default_app();
    drive(&mut d, vec![key('z'), code(KeyCode::Char('0'), KeyModifiers::ALT)]);
    assert_eq!(d.message(), None, "the error is cleared");
}

/// On the command line, at the quit question and in the help, an Alt key
/// is Esc then the key as well (a newcomer over SSH: `:3` Alt-g typed a g
/// into the line; at the question Alt-? did nothing); a key the question
/// does not take is an error (`play --strict` counts it), the question
/// staying.
#[test]
fn esc_typed_just_before_a_key_leaves_the_line_the_question_and_the_help() {
    let alt = |c| code(KeyCode::Char(c), KeyModifiers::ALT);
    let mut a = default_app();
    drive(&mut a, keys(":3"));
    drive(&mut a, vec![alt('g')]);
    assert_eq!(a.mode(), &Mode::Normal, "the line dropped, not run");
    assert_eq!(a.selected(), 0, "g selected the first vertex");
    drive(&mut a, keys("kq"));
    assert_eq!(a.mode(), &Mode::ConfirmQuit);
    drive(&mut a, keys("j"));
    assert_eq!(a.mode(), &Mode::ConfirmQuit, "the question stays");
    assert!(a.message().is_some_and(|m| m.error && m.text.contains("does not answer")), "{:?}", a.message());
    drive(&mut a, vec![alt('?')]);
    assert!(matches!(a.mode(), Mode::Help { .. }), "Esc stayed, ? opened the help: {:?}", a.mode());
    drive(&mut a, vec![alt('G')]);
    assert_eq!(a.mode(), &Mode::Normal, "the help closed");
    assert_eq!(a.selected(), 39, "G selected the last vertex");
    assert!(!a.should_quit());
    // Alt with an arrow is no Esc (a terminal sends it as its own sequence):
    // on the command line it moves the cursor, nothing else (a reviewer's
    // Alt-Left dropped the line and moved the vertex)
    let before = a.state().clone();
    drive(&mut a, keys(":w a b"));
    drive(&mut a, vec![code(KeyCode::Left, KeyModifiers::ALT)]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.split() == ("w a ", "b")), "{:?}", a.mode());
    assert_eq!(a.state(), &before);
    // a line left with Esc comes back with Up, as in vim
    drive(&mut a, vec![code(KeyCode::Esc, KeyModifiers::NONE)]);
    drive(&mut a, keys(":"));
    drive(&mut a, vec![code(KeyCode::Up, KeyModifiers::NONE)]);
    assert!(matches!(a.mode(), Mode::CommandLine(l) if l.text() == "w a b"), "{:?}", a.mode());
}

/// C-c with no solve to cancel (or another key that quits elsewhere) says
/// which key quits here; other keys with no command point to the help.
#[test]
fn keys_that_quit_other_programs_point_to_q() {
    let mut a = default_app();
    drive(&mut a, vec![code(KeyCode::Char('c'), KeyModifiers::CONTROL)]);
    assert_eq!(a.message().map(|m| m.text.as_str()), Some("<C-c>: no command on this key (q quits, ? lists the keys)"));
    assert!(!a.should_quit());
    drive(&mut a, vec![key('z')]);
    assert_eq!(a.message().map(|m| m.text.as_str()), Some("z: no command on this key (? lists them)"));
}

/// Moved off the canvas again and again, the vertex is followed at the same
/// zoom: every step stays one cell long (a fit would zoom out each time and
/// make each step longer than the last), and `f` still fits the curve.
#[test]
fn the_view_follows_a_vertex_moved_off_the_canvas() {
    let mut a = default_app();
    drive(&mut a, vec![]); // lays the canvas out
    let step = a.viewport().unwrap().cell_width();
    let y0 = a.state().point(39).y;
    for k in 1..=5 {
        drive(&mut a, keys("40K"));
        let vp = a.viewport().unwrap();
        assert!(vp.world_to_cell(a.state().point(39)).is_some(), "the view follows the tip");
        assert_eq!(vp.cell_width(), step);
        let y = a.problem().constraints.get(39, Dof::Y).unwrap_or_else(|| panic!("after {k}: {:?}", a.message()));
        assert!((y - (y0 + 320.0 * k as f64 * step)).abs() < 1e-9, "after {k}: {y}");
    }
    drive(&mut a, keys("f"));
    let vp = a.viewport().unwrap();
    assert!(vp.world_to_cell(a.state().point(0)).is_some() && vp.world_to_cell(a.state().point(39)).is_some());
}

#[test]
fn solving_shows_first_only_when_it_may_take_long() {
    let mut a = default_app();
    assert!(!a.expects_slow_solve(&key('k')), "timings off (tests, playback): never");
    a.set_show_timing(true);
    assert!(!a.expects_slow_solve(&key('k')), "a small move of a 40-vertex curve is quick");
    assert!(!a.expects_slow_solve(&key('g')), "a selection does not solve");
    drive(&mut a, keys("1"));
    assert!(!a.expects_slow_solve(&key('2')), "a digit does not solve");
    drive(&mut a, keys("2"));
    assert!(a.expects_slow_solve(&key('r')), "a count of 12 rotations may take long");
}

#[test]
fn a_scene_whose_first_solve_fails_still_opens() {
    // A moment on a curve that nothing holds has no equilibrium.
    let text = r#"{"version": 1, "curve": {"points": [[0, 0], [1, 0], [2, 0]]},
                   "loads": [{"vertex": 2, "moment": 0.5}]}"#;
    let mut a = App::new(Scene::parse(text).unwrap(), None).unwrap();
    let m = a.message().unwrap();
    assert!(m.error && m.text.contains("first solve failed"), "{m:?}");
    assert!(a.report().is_none());
    // Pinning vertex 0 makes it solvable: the editor carries on.
    drive(&mut a, keys("gc"));
    assert!(a.report().is_some(), "{:?}", a.message());
    assert!(a.state().theta(2) > 0.0);
}

#[test]
fn worker_thread_solves_match_and_a_cancel_changes_nothing() {
    let mut sync = default_app();
    let mut worker = default_app();
    worker.set_interrupt(|| false);
    drive(&mut sync, keys("5k3r"));
    drive(&mut worker, keys("5k3r"));
    assert_eq!(sync.state(), worker.state(), "the same solve, on another thread");

    let mut cancelled = default_app();
    cancelled.set_interrupt(|| true);
    let before = cancelled.state().clone();
    drive(&mut cancelled, keys("5k"));
    assert_eq!(cancelled.state(), &before);
    assert!(cancelled.problem().constraints.get(39, Dof::X).is_none(), "the pin of the move is not kept");
    assert!(cancelled.message().unwrap().text.contains("cancelled"));
    assert_eq!(cancelled.history_len(), (0, 0));
}

#[test]
fn twenty_four_r_winds_the_free_end_into_a_circle() {
    // The README's example: 24 steps of 15 degrees from rest, in one solve,
    // bend the cantilever into a full circle (the end meets the clamp);
    // 24 more wind it twice round.
    let mut a = default_app();
    drive(&mut a, keys("24r"));
    assert!(a.report().is_some() && a.message().is_none(), "{:?}", a.message());
    let t = a.state().theta(39);
    assert!((t - 2.0 * std::f64::consts::PI).abs() < 1e-12, "theta {t}");
    assert!(a.state().point(39).coords.norm() < 0.01 * 195.0, "{:?}", a.state().point(39));
    drive(&mut a, keys("24r"));
    assert!(a.message().is_none(), "{:?}", a.message());
    assert!((a.state().theta(39) - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    let mut b = default_app();
    drive(&mut b, keys("48r"));
    assert!(b.message().is_none(), "48r at once: {:?}", b.message());
    assert!((b.state().theta(39) - 4.0 * std::f64::consts::PI).abs() < 1e-12);
}

/// The `length` figure of the status line.
fn shown_length(a: &App) -> f64 {
    let s = a.solve_status();
    let rest = s.split("length ").nth(1).unwrap_or_else(|| panic!("no length in {s:?}"));
    rest.split(' ').next().unwrap().parse().unwrap_or_else(|e| panic!("{e}: {s:?}"))
}

#[test]
fn the_status_length_is_the_rod_length_with_its_bows() {
    // Bent into a circle (24r), the nonlinear model keeps the rod's length
    // (chords plus bows, eq. 16's correction) at the rest length while the
    // chords' polyline shrinks; the co-rotational model keeps the chords, so
    // its rod, bows included, is longer than rest. The status line shows
    // the rod, so it stays 195 under the first and grows under the second,
    // and in both it exceeds the polyline through the vertices.
    let mut a = default_app();
    assert_eq!(shown_length(&a), 195.0, "at rest, rod, polyline and rest agree");
    drive(&mut a, keys("24r"));
    assert!(a.message().is_none(), "{:?}", a.message());
    let (shown, polyline) = (shown_length(&a), a.state().length(false));
    assert!((shown - 195.0).abs() < 1e-3 * 195.0, "nonlinear: shown {shown}");
    assert!(polyline < 195.0 - 0.1, "the chords shrink: polyline {polyline}");
    assert!(shown > polyline + 0.1, "shown {shown} vs polyline {polyline}");

    let mut c = default_app();
    drive(&mut c, keys("s")); // nonlinear -> corotational
    assert_eq!(c.problem().model, flexcurve::model::ModelKind::Corotational);
    drive(&mut c, keys("24r"));
    assert!(c.message().is_none(), "{:?}", c.message());
    let (shown, polyline) = (shown_length(&c), c.state().length(false));
    assert!((polyline - 195.0).abs() < 1e-3 * 195.0, "corotational keeps the chords: {polyline}");
    assert!(shown > polyline + 0.1, "corotational: shown {shown} vs polyline {polyline}");

    drive(&mut c, keys("u"));
    assert_eq!(shown_length(&c), 195.0, "undo restores the rest length");
    drive(&mut c, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert_eq!(shown_length(&c), shown, "redo restores the bent rod's length");
}

#[test]
fn under_the_linear_model_the_status_length_measures_the_drawn_rod() {
    // The linear model's modes are linearised about the rest shape, so its
    // own `rod_length` would count a rotated segment as stretched; the
    // status line measures the drawn rod with the geometric kinematics.
    use flexcurve::model::ModelKind;
    use flexcurve::solver::Solver;
    let mut a = default_app();
    drive(&mut a, keys("ss"));
    assert_eq!(a.problem().model, ModelKind::Linear);
    assert_eq!(shown_length(&a), 195.0);
    drive(&mut a, keys("6r"));
    assert!(a.message().is_none(), "{:?}", a.message());
    let p = a.problem();
    let geometric = Solver::new(&p.curve, &p.material, ModelKind::Nonlinear).unwrap().rod_length(a.state());
    let linearised = Solver::new(&p.curve, &p.material, ModelKind::Linear).unwrap().rod_length(a.state());
    let shown = shown_length(&a);
    assert!((shown - geometric).abs() < 1e-4, "shown {shown}, geometric {geometric}");
    assert!((linearised - geometric).abs() > 1e-2, "the check can tell them apart: {linearised} vs {geometric}");
}

#[test]
fn the_status_rows_fit_narrow_terminals_and_keep_the_solve_figures() {
    // At 70 columns the solve row used to be cut at its end, losing the
    // iterations and the residual; now each row takes the longest of its
    // forms that fits, and the last solve's figures stay to the narrowest.
    let mut a = default_app();
    drive(&mut a, keys("kkk"));
    let full = a.solve_status();
    assert!(full.contains("euler-bernoulli") && full.contains("(rest 195"), "{full}");
    for width in 30..=120 {
        let s = a.solve_status_within(width);
        assert!(s.chars().count() <= width, "{width}: {s:?}");
        assert!(s.contains(" it · res "), "{width}: {s:?}");
        if width >= full.chars().count() {
            assert_eq!(s, full);
        }
        let v = a.vertex_status_within(width);
        assert!(v.chars().count() <= width, "{width}: {v:?}");
        assert!(v.contains("39/39") || v.contains("vertex 39 of 0-39"), "{width}: {v:?}");
        assert!(v.contains("x y"), "{width}: {v:?}");
    }
    assert_eq!(a.solve_status_within(70).split(" · ").next(), Some("nonlinear"), "the model stays at 70 columns");
}

/// An edit that changes nothing is no undo step and leaves the scene
/// unmodified (a reviewer's `Gd` on a free vertex marked it `[+]` and
/// `u` then "undid" it); redo selects the vertex the redone edit acted on,
/// as undo does (a reviewer's redo left the selection where it was).
#[test]
fn no_op_edits_change_nothing_and_redo_selects_the_edited_vertex() {
    let mut a = default_app();
    drive(&mut a, keys("20Gd"));
    assert!(!a.is_dirty(), "unpinning a free vertex modified the scene");
    assert_eq!(a.history_len(), (0, 0));
    assert!(a.message().is_some_and(|m| m.text.contains("nothing to change")), "{:?}", a.message());
    drive(&mut a, keys("n"));
    assert!(!a.is_dirty() && a.history_len() == (0, 0), "clearing an absent moment modified the scene");

    let mut b = default_app();
    drive(&mut b, keys("G5k20G"));
    assert_eq!(b.selected(), 20);
    drive(&mut b, keys("u"));
    assert_eq!(b.selected(), 39, "undo selects the vertex it undid");
    drive(&mut b, keys("20G"));
    drive(&mut b, vec![code(KeyCode::Char('r'), KeyModifiers::CONTROL)]);
    assert!(b.message().is_some_and(|m| m.text.contains("redone: move vertex 39")), "{:?}", b.message());
    assert_eq!(b.selected(), 39, "redo selects the vertex it redid");
    drive(&mut b, keys("u"));
    assert_eq!(b.selected(), 39);
}

/// A key no command has says so in the status line (as a script writes
/// it), so that a typo is seen, and changes nothing; a count typed before
/// it is dropped with it. Digits (a count being typed), modifier keys
/// alone and keys typed into the command line say nothing.
#[test]
fn a_key_without_a_command_says_so_and_changes_nothing() {
    let mut a = default_app();
    let before = a.state().clone();
    drive(&mut a, keys("z"));
    let m = a.message().expect("a message for z");
    assert!(m.error && m.text.starts_with("z: no command on this key"), "{m:?}");
    assert_eq!(a.state(), &before);

    let mut a = default_app();
    drive(&mut a, keys("5"));
    assert!(a.message().is_none(), "a digit starts a count: {:?}", a.message());
    drive(&mut a, vec![code(KeyCode::F(7), KeyModifiers::NONE)]);
    assert!(a.message().is_some_and(|m| m.text.starts_with("<F7>: no command")), "{:?}", a.message());
    drive(&mut a, keys("l"));
    let mut once = default_app();
    drive(&mut once, keys("l"));
    assert_eq!(a.state(), once.state(), "the count went with the unbound key: l moved once");

    // Alt with a key that has no command either: neither an Alt binding nor
    // Esc typed before a key, so it says so (Alt with a bound key is Esc
    // then that key, see esc_typed_just_before_a_key_still_counts_as_both).
    let mut a = default_app();
    drive(&mut a, vec![code(KeyCode::Char('x'), KeyModifiers::CONTROL | KeyModifiers::ALT)]);
    assert!(a.message().is_some_and(|m| m.text.starts_with("<C-A-x>: no command")), "{:?}", a.message());
    drive(&mut a, vec![code(KeyCode::Char('5'), KeyModifiers::ALT), key('l')]);
    let mut five = default_app();
    drive(&mut five, keys("5l"));
    assert_eq!(a.state(), five.state(), "Esc typed just before 5l still moves 5 steps");

    let mut a = default_app();
    drive(&mut a, vec![code(KeyCode::Modifier(crossterm::event::ModifierKeyCode::LeftShift), KeyModifiers::SHIFT)]);
    assert!(a.message().is_none(), "a modifier alone: {:?}", a.message());
    drive(&mut a, keys(":z"));
    assert!(a.message().is_none(), "typed into the command line: {:?}", a.message());
}

/// On a terminal too small for the editor keys do nothing unseen: an edit
/// typed there changes nothing and q does not open a quit question nobody
/// can read; with nothing unsaved q quits, as the screen says.
#[test]
fn keys_do_nothing_unseen_on_a_terminal_too_small() {
    let mut a = default_app();
    drive(&mut a, keys("k"));
    assert!(a.is_dirty());
    let edited = a.state().clone();
    let mut events = vec![Event::Resize(20, 4)];
    events.extend(keys("5Kq"));
    events.push(Event::Resize(80, 24));
    drive(&mut a, events);
    assert_eq!(a.state(), &edited, "an edit typed on the small screen changed the curve");
    assert!(!a.should_quit() && a.mode() == &Mode::Normal, "q on the small screen with unsaved changes");
    // (what the small screen says, whole, in 4 rows of 20)
    let mut terminal = Terminal::new(TestBackend::new(20, 4)).unwrap();
    terminal.draw(|f| f.render_widget(&a, f.area())).unwrap();
    let text: String = terminal.backend().buffer().content().iter().map(|c| c.symbol()).collect();
    assert!(text.contains("enlarge it (unsaved") && text.contains("changes)"), "{text}");

    let mut a = default_app();
    let mut events = vec![Event::Resize(20, 4)];
    events.extend(keys("q"));
    drive(&mut a, events);
    assert!(a.should_quit(), "q quits a small screen with nothing unsaved");
}
