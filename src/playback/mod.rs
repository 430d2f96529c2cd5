//! Key scripts and headless playback.
//!
//! A key script (notation in [`script`]) is replayed through the editor's
//! own run loop ([`crate::app::run()`]) on a ratatui `TestBackend`: the same
//! keymap, update and view as the interactive editor, never a second
//! implementation of editing. [`run`] returns the named screens
//! (`@snapshot NAME`), the final screen and the final scene (the core's
//! result format, with `state` and `report`), ready for insta:
//!
//! ```
//! use flexcurve::{app, playback};
//! let out = playback::run(app::default_scene(), "5l @snapshot moved\n10k", (80, 24)).unwrap();
//! for (name, screen) in &out.frames {
//!     println!("{name}:\n{screen}");
//! }
//! println!("{}", playback::stable_state(&out.final_scene));
//! ```
//!
//! Playback is deterministic: the editor's solve timings are not shown, and
//! nothing depends on the clock (but a time limit, [`run_within`], which
//! fails rather than replay less), so the same scene, script and size give
//! the same frames and the same scene, byte for byte.

pub mod record;
pub mod script;

use std::cell::RefCell;
use std::io;
use std::rc::Rc;

use crossterm::event::Event;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::{Buffer, CellWidth};

use crate::app::{self, App, EventSource};
use crate::scene::{Scene, SceneError};

pub use script::{Formatter, MAX_SIZE, Pos, Script, ScriptError, Step};

/// At most this many bytes of snapshot text in one playback (all
/// `@snapshot` screens together), so a script cannot exhaust memory.
pub const MAX_FRAME_TEXT: usize = 64 << 20;

/// What a playback produced.
#[derive(Clone, Debug)]
pub struct Playback {
    /// The `@snapshot` screens, in script order: (name, screen text).
    pub frames: Vec<(String, String)>,
    /// The scene after the script: the opened scene with the edited model,
    /// constraints and loads, plus `state` and `report` (what `:w` writes).
    pub final_scene: Scene,
    /// The screen after the last step, as text.
    pub final_screen: String,
    /// Whether the script made the editor quit (on its last step).
    pub quit: bool,
    /// The errors the editor showed, each with the position of the key
    /// that led to it (an error message left showing by later keys counts
    /// once; the same error made again by another key counts again).
    pub errors: Vec<(Pos, String)>,
    /// The error the editor showed as it opened the scene, before any key
    /// (a background image that cannot be read, a failed first solve).
    pub opening_error: Option<String>,
}

/// Why a playback could not run.
#[derive(Debug, thiserror::Error)]
pub enum PlaybackError {
    #[error("key script: {0}")]
    Script(#[from] ScriptError),
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    #[error("terminal size {0}x{1}: each side must be 1 to {MAX_SIZE} cells")]
    Size(u16, u16),
    #[error("the editor quit at {at} but the script goes on at {next}: remove the steps after the quit")]
    QuitEarly { at: Pos, next: Pos },
    #[error("`@cancel` at {at}: the event before it started no solve to cancel")]
    NothingToCancel { at: Pos },
    #[error("the snapshots of this script exceed {MAX_FRAME_TEXT} bytes of screen text: take fewer or smaller ones")]
    TooMuchOutput,
    #[error("the time limit of {seconds} s ran out at {at}{}: nothing after it was replayed", if *.cancelled { ", during its solve (cancelled)" } else { "" })]
    TimedOut { seconds: f64, at: Pos, cancelled: bool },
    #[error("the time limit of {seconds} s ran out during the scene's first solve, as the editor opened it (cancelled): no key was replayed")]
    TimedOutOpening { seconds: f64 },
    #[error("editor run loop: {0}")]
    Io(#[from] io::Error),
}

/// A key script given as text or already parsed.
pub trait IntoScript {
    fn into_script(self) -> Result<Script, ScriptError>;
}

impl IntoScript for &str {
    fn into_script(self) -> Result<Script, ScriptError> {
        Script::parse(self)
    }
}

impl IntoScript for &String {
    fn into_script(self) -> Result<Script, ScriptError> {
        self.as_str().into_script()
    }
}

impl IntoScript for &Script {
    fn into_script(self) -> Result<Script, ScriptError> {
        Ok(self.clone())
    }
}

impl IntoScript for Script {
    fn into_script(self) -> Result<Script, ScriptError> {
        Ok(self)
    }
}

/// The text of a drawn buffer: one line per row, trailing blanks trimmed,
/// each line ending with `\n`; a wide symbol (two columns) is written once.
pub fn buffer_text(buf: &Buffer) -> String {
    let area = buf.area;
    let mut out = String::with_capacity((area.width as usize + 1) * area.height as usize);
    for y in area.top()..area.bottom() {
        let start = out.len();
        // Cells covered by a wide symbol (two columns) are not text.
        let mut hidden: u16 = 0;
        for x in area.left()..area.right() {
            let cell = &buf[(x, y)];
            if hidden == 0 {
                out.push_str(cell.symbol());
            }
            hidden = hidden.max(cell.cell_width()).saturating_sub(1);
        }
        let trimmed = out[start..].trim_end().len();
        out.truncate(start + trimmed);
        out.push('\n');
    }
    out
}

/// What the source and the observer share.
#[derive(Default)]
struct Shared {
    /// The screen of the last draw.
    screen: String,
    frames: Vec<(String, String)>,
    frame_text: usize,
    too_much: bool,
    /// A `@cancel` whose event started no solve.
    unused_cancel: Option<Pos>,
    /// The position of the event being handled, until a draw after it.
    at: Option<Pos>,
    errors: Vec<(Pos, String)>,
    /// The editor's count of errors shown, at the last draw.
    shown: u64,
}

/// Feeds the script's events to the run loop; takes a snapshot of the last
/// drawn screen at each `@snapshot`.
struct ScriptSource<'a> {
    script: &'a Script,
    next: usize,
    /// Told of each event as it is handed out, and how many there are.
    progress: &'a mut dyn FnMut(Progress),
    events: (usize, usize),
    /// The position of the last event handed out.
    last: Pos,
    shared: Rc<RefCell<Shared>>,
    /// Set when the event handed out is followed by `@cancel`: the editor's
    /// interrupt check takes it and cancels that event's solve.
    cancel: Rc<std::cell::Cell<bool>>,
    /// Where that `@cancel` is.
    cancel_at: Pos,
    /// When the replay must stop; whether a solve was cancelled because it
    /// had (set by the editor's interrupt check), and whether the replay
    /// stopped for it (at the last event).
    deadline: Option<std::time::Instant>,
    deadline_hit: Rc<std::cell::Cell<bool>>,
    timed_out: bool,
}

impl EventSource for ScriptSource<'_> {
    fn next_event(&mut self) -> io::Result<Option<Event>> {
        // (time that runs out after the last event changes nothing: only
        // snapshots and cancels may follow it)
        let past = self.next > 0 && passed(self.deadline);
        if self.deadline_hit.get() || (past && self.script.steps()[self.next..].iter().any(|s| matches!(s, Step::Event(_)))) {
            self.timed_out = true;
            return Ok(None);
        }
        if self.cancel.replace(false) {
            self.shared.borrow_mut().unused_cancel = Some(self.cancel_at);
            return Ok(None);
        }
        while let Some(step) = self.script.steps().get(self.next) {
            let pos = self.script.position(self.next);
            self.next += 1;
            match step {
                Step::Event(e) => {
                    self.last = pos;
                    self.shared.borrow_mut().at = Some(pos);
                    self.events.0 += 1;
                    (self.progress)(Progress { event: self.events.0, events: self.events.1, at: pos, kind: EventKind::of(e) });
                    if let Some(Step::Cancel) = self.script.steps().get(self.next) {
                        self.cancel.set(true);
                        self.cancel_at = self.script.position(self.next);
                    }
                    return Ok(Some(e.clone()));
                }
                // Taken care of with the event before it.
                Step::Cancel => {}
                Step::Snapshot(name) => {
                    let mut s = self.shared.borrow_mut();
                    s.frame_text += s.screen.len();
                    if s.frame_text > MAX_FRAME_TEXT {
                        s.too_much = true;
                        return Ok(None);
                    }
                    let screen = s.screen.clone();
                    s.frames.push((name.clone(), screen));
                }
            }
        }
        Ok(None)
    }
}

/// Replays a key script on a scene, headless, at a terminal size of
/// (columns, rows), through the editor's own run loop. The editor is opened
/// without a file (`:w` alone reports that there is none; `:w FILE` writes
/// FILE, as in the editor).
pub fn run(scene: Scene, script: impl IntoScript, size: (u16, u16)) -> Result<Playback, PlaybackError> {
    run_within(scene, script, size, None)
}

/// Opens the editor on `scene`, its first solve cancelled if `deadline`
/// passes first (then `None`): a timer thread raises the solver's cancel
/// flag, and is told to stop as soon as the solve ends.
fn open_within(scene: Scene, deadline: Option<std::time::Instant>) -> Result<Option<App>, SceneError> {
    let Some(deadline) = deadline else {
        return App::open(scene, None, None);
    };
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (done, wait) = std::sync::mpsc::channel::<()>();
    let raise = std::sync::Arc::clone(&flag);
    let timer = std::thread::spawn(move || {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(left) {
            raise.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    });
    let app = App::open(scene, None, Some(flag));
    drop(done);
    // (the timer returns as soon as `done` is dropped)
    let _ = timer.join();
    app
}

/// Whether the time limit's `deadline`, if any, has passed.
fn passed(deadline: Option<std::time::Instant>) -> bool {
    deadline.is_some_and(|d| std::time::Instant::now() >= d)
}

/// Where a replay is: the event about to be handled (1-based), of how many
/// the script has, where it is in the script and what kind of event it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    pub event: usize,
    pub events: usize,
    pub at: Pos,
    pub kind: EventKind,
}

/// What a script's event is, as a progress display names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    Key,
    Mouse,
    Resize,
    /// Paste and focus events.
    Other,
}

impl EventKind {
    pub fn of(event: &Event) -> EventKind {
        match event {
            Event::Key(_) => EventKind::Key,
            Event::Mouse(_) => EventKind::Mouse,
            Event::Resize(..) => EventKind::Resize,
            _ => EventKind::Other,
        }
    }

    /// "key", "mouse event", "resize" or "event".
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Key => "key",
            EventKind::Mouse => "mouse event",
            EventKind::Resize => "resize",
            EventKind::Other => "event",
        }
    }
}

/// [`run`] within a time limit: once `limit` has passed since the call, the
/// solve under way is cancelled and the replay stops there with
/// [`PlaybackError::TimedOut`] ([`PlaybackError::TimedOutOpening`] if that
/// is the scene's own first solve, as the editor opens it).
pub fn run_within(scene: Scene, script: impl IntoScript, size: (u16, u16), limit: Option<std::time::Duration>) -> Result<Playback, PlaybackError> {
    run_watched(scene, script, size, limit, &mut |_| {})
}

/// [`run_within`], `progress` told of each event as the replay comes to it
/// (before the editor handles it), for a progress display.
pub fn run_watched(
    scene: Scene,
    script: impl IntoScript,
    size: (u16, u16),
    limit: Option<std::time::Duration>,
    progress: &mut dyn FnMut(Progress),
) -> Result<Playback, PlaybackError> {
    let deadline = limit.and_then(|l| std::time::Instant::now().checked_add(l));
    let seconds = limit.map_or(0.0, |l| l.as_secs_f64());
    let script = script.into_script()?;
    let (w, h) = size;
    if !(1..=MAX_SIZE).contains(&w) || !(1..=MAX_SIZE).contains(&h) {
        return Err(PlaybackError::Size(w, h));
    }
    let Some(mut app) = open_within(scene, deadline)? else {
        return Err(PlaybackError::TimedOutOpening { seconds });
    };
    let opening_error = app.message().filter(|m| m.error).map(|m| m.text.clone());
    let mut terminal = Terminal::new(TestBackend::new(w, h)).map_err(io::Error::other)?;
    let shared = Rc::new(RefCell::new(Shared::default()));
    let cancel = Rc::new(std::cell::Cell::new(false));
    let deadline_hit = Rc::new(std::cell::Cell::new(false));
    if script.steps().contains(&Step::Cancel) || deadline.is_some() {
        let (flag, hit) = (Rc::clone(&cancel), Rc::clone(&deadline_hit));
        // (a cancel by the script is taken first, so that it is not left
        // pending when the time runs out in the same solve)
        app.set_interrupt(move || {
            flag.replace(false) || {
                let past = passed(deadline);
                hit.set(hit.get() || past);
                past
            }
        });
    }
    let events = script.steps().iter().filter(|s| matches!(s, Step::Event(_))).count();
    let mut source = ScriptSource {
        script: &script,
        next: 0,
        progress,
        events: (0, events),
        last: Pos::default(),
        shared: Rc::clone(&shared),
        cancel,
        cancel_at: Pos::default(),
        deadline,
        deadline_hit,
        timed_out: false,
    };
    let observer_shared = Rc::clone(&shared);
    let mut observer = move |app: &App, buf: &Buffer| {
        let mut s = observer_shared.borrow_mut();
        s.screen = buffer_text(buf);
        // (the "solving..." frame comes before the event is handled)
        if !app.is_busy() {
            let error = app.message().filter(|m| m.error).map(|m| m.text.clone());
            if let (Some(at), Some(text)) = (s.at.take(), error)
                && app.errors_shown() > s.shown
            {
                s.errors.push((at, text));
            }
            s.shown = app.errors_shown();
        }
    };
    app::run(&mut terminal, &mut app, &mut source, &mut observer)?;
    if source.timed_out || source.deadline_hit.get() {
        return Err(PlaybackError::TimedOut { seconds, at: source.last, cancelled: source.deadline_hit.get() });
    }
    let quit = app.should_quit();
    if quit && source.next < script.len() {
        return Err(PlaybackError::QuitEarly { at: source.last, next: script.position(source.next) });
    }
    let shared = std::mem::take(&mut *shared.borrow_mut());
    if shared.too_much {
        return Err(PlaybackError::TooMuchOutput);
    }
    // A cancel still pending after the last event: that event solved nothing.
    if let Some(at) = shared.unused_cancel.or(source.cancel.get().then_some(source.cancel_at)) {
        return Err(PlaybackError::NothingToCancel { at });
    }
    Ok(Playback { frames: shared.frames, final_scene: app.result_scene(), final_screen: shared.screen, quit, errors: shared.errors, opening_error })
}

/// Rounds every float in a JSON value to `decimals` decimal places (and
/// turns `-0` into `0`), so snapshots of results do not depend on the last
/// bits of floating point, which vary across platforms and compilers.
/// Integers are left as they are.
pub fn round_floats(value: &mut serde_json::Value, decimals: u32) {
    use serde_json::Value;
    match value {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(0.0);
            let scale = 10f64.powi(decimals as i32);
            let mut r = (x * scale).round() / scale;
            if r == 0.0 {
                r = 0.0;
            }
            if let Some(m) = serde_json::Number::from_f64(r) {
                *n = m;
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|v| round_floats(v, decimals)),
        Value::Object(o) => o.values_mut().for_each(|v| round_floats(v, decimals)),
        _ => {}
    }
}

/// A scene as JSON (the scene format's own layout) with its floats rounded
/// (see [`round_floats`]).
pub fn rounded_json(scene: &Scene, decimals: u32) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&scene.to_json()).expect("a scene's JSON reads back");
    round_floats(&mut v, decimals);
    let text = serde_json::to_string(&v).expect("a JSON value serialises");
    match Scene::parse(&text) {
        Ok(rounded) => rounded.to_json(),
        Err(_) => {
            let mut s = serde_json::to_string_pretty(&v).expect("a JSON value serialises");
            s.push('\n');
            s
        }
    }
}

/// A screen for a snapshot: the status line's Newton iteration count
/// (`· 13 it ·`) masked as `· N it ·` (whatever its number of digits, so
/// 9 and 10 iterations look the same). The count depends on
/// the solver's tuning and on the platform's floating point; the curve and
/// the rest of the screen do not (the editor rounds what it prints).
pub fn stable_screen(screen: &str) -> String {
    let mut out = String::with_capacity(screen.len());
    for line in screen.split_inclusive('\n') {
        let mut line = line.to_string();
        if let Some(end) = line.find(" it \u{b7} ").or_else(|| line.trim_end().strip_suffix(" it").map(str::len)) {
            let digits = line[..end].chars().rev().take_while(char::is_ascii_digit).count();
            if digits > 0 && line[..end - digits].ends_with("\u{b7} ") {
                line.replace_range(end - digits..end, "N");
            }
        }
        out.push_str(&line);
    }
    out
}

/// A scene for a snapshot: floats rounded to 6 decimals ([`rounded_json`])
/// and the report's `iterations` and `substeps` masked as `"(masked)"`
/// (see [`stable_screen`] for why). The result is for comparing, not for
/// reading back as a scene.
pub fn stable_state(scene: &Scene) -> String {
    let mut text = rounded_json(scene, 6);
    for key in ["\"iterations\": ", "\"substeps\": "] {
        let mut from = 0;
        while let Some(i) = text[from..].find(key) {
            let start = from + i + key.len();
            let digits = text[start..].chars().take_while(char::is_ascii_digit).count();
            text.replace_range(start..start + digits, "\"(masked)\"");
            from = start;
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_text_writes_wide_symbols_once_and_trims_lines() {
        let buf = Buffer::with_lines(["a\u{4e2d}b  ", "   ", "x"]);
        assert_eq!(buffer_text(&buf), "a\u{4e2d}b\n\nx\n");
    }

    #[test]
    fn snapshot_text_is_bounded() {
        let script = Script::parse("@snapshot a\n@snapshot b\n@snapshot c\nj").unwrap();
        let shared = Rc::new(RefCell::new(Shared { screen: "x".repeat(MAX_FRAME_TEXT / 2 + 1), ..Shared::default() }));
        let mut source = ScriptSource {
            script: &script,
            next: 0,
            progress: &mut |_| {},
            events: (0, 1),
            last: Pos::default(),
            shared: Rc::clone(&shared),
            cancel: Rc::default(),
            cancel_at: Pos::default(),
            deadline: None,
            deadline_hit: Rc::default(),
            timed_out: false,
        };
        assert!(source.next_event().unwrap().is_none(), "the third snapshot passes the bound: playback stops");
        let s = shared.borrow();
        assert!(s.too_much);
        assert_eq!(s.frames.len(), 1);
    }

    #[test]
    fn stable_screen_masks_only_the_iteration_count() {
        let text = "a \u{b7} length 10.4 \u{b7} 13 it \u{b7} res <1e-8\nnext 5 it \u{b7} x\nm \u{b7} 7 it\n";
        assert_eq!(
            stable_screen(text),
            "a \u{b7} length 10.4 \u{b7} N it \u{b7} res <1e-8\nnext 5 it \u{b7} x\nm \u{b7} N it\n"
        );
    }

    #[test]
    fn stable_state_masks_the_counts_in_both_layouts() {
        let mut scene = crate::app::default_scene();
        let out = run(scene.clone(), "3k", (80, 24)).unwrap();
        let masked = stable_state(&out.final_scene);
        assert!(masked.contains("\"iterations\": \"(masked)\""), "{masked}");
        assert!(masked.contains("\"substeps\": \"(masked)\""), "{masked}");
        assert!(masked.contains("\"converged\": true"), "{masked}");
        scene.curve.points.as_mut().expect("the built-in scene lists its points").truncate(2);
        let short = run(scene, "", (80, 24)).unwrap();
        let masked = stable_state(&short.final_scene);
        assert!(!masked.contains("\"iterations\": 1") && masked.contains("(masked)"), "{masked}");
    }
}
