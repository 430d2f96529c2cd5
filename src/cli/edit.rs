//! `flexcurve [SCENE.json]`: the interactive editor on the terminal.
//!
//! The terminal is put in raw mode, on the alternate screen, with mouse
//! capture, and always restored: on quit, on error (a guard's `Drop`), on
//! panic (a hook that restores before the panic message is printed) and on
//! SIGTERM, SIGHUP or SIGQUIT (the loop ends as on quit, a solve under way
//! is cancelled, and unsaved changes go to a rescue file first). A terminal
//! that goes away without a signal (its emulator killed while a shell, not
//! the editor, leads the session) ends it the same way: the editor waits on
//! the terminal with poll(2) itself and stops when that reports a hang-up,
//! instead of letting crossterm read a dead terminal (crossterm 0.29 then
//! retries its read forever at full CPU, crossterm issue #793). Output
//! goes through a `BufWriter` that ratatui flushes once per frame, and
//! ratatui only writes the cells that changed, so a small drag writes a few
//! hundred bytes.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crossterm::event::{
    self, DisableMouseCapture, EnableMouseCapture, Event, KeyCode, KeyEventKind, KeyModifiers, MouseEvent, MouseEventKind,
};
use crossterm::execute;
use crossterm::terminal::{EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;

use super::CliResult;
use crate::app::{self, App, EventSource};
use crate::playback::record::Recorder;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scene to edit (a built-in default scene when omitted).
    pub scene: Option<PathBuf>,
    /// Record the session's input to this key script (replay it with
    /// `flexcurve play`; notation in the README's "Key scripts").
    #[arg(long, value_name = "FILE.keys")]
    pub record: Option<PathBuf>,
    /// The subcommand a new scene's name is one or two letters off, if any
    /// (`slove`: `solve`), for the status line to ask about.
    #[arg(skip)]
    pub near_subcommand: Option<String>,
}

pub fn run(args: &Args) -> CliResult {
    // (the recording would overwrite the scene as the editor starts)
    if let (Some(keys), Some(scene)) = (&args.record, &args.scene)
        && super::same_file(keys, scene)
    {
        let why = format!("{} is the scene being edited: give the recording a file of its own (FILE.keys)", keys.display());
        return Err(super::fail(format!("--record: {why}")));
    }
    // A scene file that does not exist yet is a new one, as in a text
    // editor: the built-in scene, which `:w` writes there.
    let new_file = match &args.scene {
        Some(p) => match std::fs::metadata(p) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
                if !dir.is_dir() {
                    return Err(super::fail(format!("{}: no such file, nor a directory {} to create it in", p.display(), dir.display())));
                }
                true
            }
            _ => false,
        },
        None => false,
    };
    // (the warnings of a scene file, shown on the status line; the built-in
    // scene has none)
    let (scene, warnings) = match &args.scene {
        Some(p) if !new_file => {
            let (scene, loaded) = super::open_scene_quietly(p)?;
            let warnings = super::scene_warnings(&scene, &loaded);
            (scene, warnings)
        }
        _ => (app::default_scene(), Vec::new()),
    };
    let mut app = App::new(scene, args.scene.clone())?;
    if new_file {
        let asked = args.near_subcommand.as_ref().map_or(String::new(), |c| format!(" (did you mean `flexcurve {c}`?)"));
        app.message = Some(app::Message { text: format!("new file: the built-in scene; :w writes it{asked}"), error: false });
    }
    // (rescues left by editors a signal or a hang-up ended)
    let left: Vec<PathBuf> = rescue_paths(args.scene.as_deref()).into_iter().filter(|p| p.is_file()).collect();
    // (also for a file never saved: its session's work is only there)
    let opening_info = app.message.as_ref().is_some_and(|m| !m.error);
    if (app.message.is_none() || opening_info)
        && let Some(last) = left.last()
    {
        let more = if left.len() > 1 { format!(" (the latest of {} rescues)", left.len()) } else { String::new() };
        let text = format!("{} holds unsaved changes of an earlier session{more}: open it to take them back, then delete it", last.display());
        app.message = Some(app::Message { text, error: false });
    }
    // (after the opening's errors and the rescue, which matter more)
    if app.message.is_none()
        && let Some(w) = warnings.first()
    {
        app.message = Some(app::Message { text: format!("warning: {w}"), error: false });
    }
    app.set_recording_file(args.record.clone());
    app.set_show_timing(true);
    app.set_monochrome(std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty()));

    // The recording file is created before the terminal changes mode, so
    // that a bad path is reported plainly.
    // Events read while a solve runs (other than the Esc or C-c that
    // cancels it) wait in this queue for the loop.
    let queue: Queue = Rc::default();
    let waiting = Rc::clone(&queue);
    // A terminating signal sets this to its number: the loop then ends as
    // on quit (the default action would leave the terminal raw, on the
    // alternate screen).
    let signal = Arc::new(AtomicUsize::new(0));
    for sig in TERMINATING {
        signal_hook::flag::register_usize(sig, Arc::clone(&signal), sig as usize)?;
    }
    let stopping = Arc::clone(&signal);
    let mut recorder = match &args.record {
        Some(keys) => Some(
            Recorder::for_session(keys, args.scene.as_deref(), TerminalEvents::new(&queue, &signal), crossterm::terminal::size()?)
                .map_err(|e| super::fail(format!("--record: {e}")))?,
        ),
        None => None,
    };
    // A cancel uses up its key, so the recording is told of it (@cancel).
    let note = recorder.as_ref().map(Recorder::cancel_note);
    app.set_interrupt(move || {
        if stopping.load(Ordering::Relaxed) != 0 {
            return true;
        }
        let cancel = cancel_requested(&waiting, &stopping);
        if cancel && let Some(n) = &note {
            n.note();
        }
        cancel
    });
    let mut plain = TerminalEvents::new(&queue, &signal);
    let events: &mut dyn EventSource = match recorder.as_mut() {
        Some(r) => r,
        None => &mut plain,
    };
    {
        use std::io::IsTerminal;
        if !(io::stdin().is_terminal() && io::stdout().is_terminal()) {
            return Err(super::fail(
                "the editor needs a terminal on standard input and output; to replay keys without one, use `flexcurve play SCENE KEYS`",
            ));
        }
    }
    let guard = TerminalGuard::enter()?;
    // Large enough for a whole 300x100 frame: even a full redraw is one write.
    let mut terminal = Terminal::new(CrosstermBackend::new(BufWriter::with_capacity(1 << 18, io::stdout())))?;
    let result = app::run(&mut terminal, &mut app, events, &mut |_, _| {});
    // Unsaved changes are rescued before the terminal is let go of (a
    // terminal that failed to draw or read keeps the edits too).
    let sig = signal.load(Ordering::Relaxed);
    let stopped = match &result {
        _ if sig != 0 => Some(stopped_by(sig, &app)),
        Err(e) => Some(format!("{e}{}", rescue(&app))),
        Ok(()) => None,
    };
    if terminal.show_cursor().is_err() {
        // (a terminal gone: ratatui's drop would show the cursor again and
        // report its failure with eprintln!, which panics on a dead stderr)
        std::mem::forget(terminal);
    } else {
        drop(terminal);
    }
    drop(guard);
    let recorded = recorder.map(|r| r.finish());
    if let Some(message) = stopped {
        return Err(super::fail(message));
    }
    if let Some(Err(e)) = recorded {
        return Err(super::fail(format!("--record: the recording is incomplete: {e}")));
    }
    Ok(())
}

/// The signals that end the editor cleanly.
const TERMINATING: [i32; 3] = [signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP, signal_hook::consts::SIGQUIT];

/// What the stop flag holds when the terminal hung up without a signal
/// (no signal has this number).
const HANGUP: usize = usize::MAX;

/// Where unsaved changes go when a signal ends the editor: beside the
/// scene's file (`NAME.rescue.json`), or `flexcurve-rescue.json` in the
/// working directory for a scene without one; where that is taken (a
/// rescue not taken back yet), the first free of `NAME.rescue-2.json`,
/// `-3`... (up to 99), so that no rescue overwrites another.
pub fn rescue_path(scene: Option<&Path>) -> PathBuf {
    let all = rescue_paths(scene);
    all.iter().find(|p| !p.exists()).unwrap_or(&all[all.len() - 1]).clone()
}

/// Every name [`rescue_path`] may give, in its order.
fn rescue_paths(scene: Option<&Path>) -> Vec<PathBuf> {
    let (dir, stem) = match scene {
        Some(p) => {
            let stem = p.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
            (p.parent().map(Path::to_path_buf).unwrap_or_default(), format!("{stem}.rescue"))
        }
        None => (PathBuf::new(), "flexcurve-rescue".to_string()),
    };
    (1..=99).map(|k| dir.join(if k == 1 { format!("{stem}.json") } else { format!("{stem}-{k}.json") })).collect()
}

/// Saves unsaved changes to the rescue file (atomically) after signal
/// `sig` (or [`HANGUP`]) ended the editor, and says what happened.
fn stopped_by(sig: usize, app: &App) -> String {
    let name = match sig {
        HANGUP => "the terminal hanging up",
        s if s == signal_hook::consts::SIGTERM as usize => "SIGTERM",
        s if s == signal_hook::consts::SIGHUP as usize => "SIGHUP",
        _ => "SIGQUIT",
    };
    match rescue(app) {
        r if r.is_empty() => format!("stopped by {name} (no unsaved changes)"),
        r => format!("stopped by {name}{r}"),
    }
}

/// Saves unsaved changes, if any, to the rescue file (atomically): says
/// where they went (`": unsaved changes saved to ..."`), or nothing.
fn rescue(app: &App) -> String {
    if !app.is_dirty() {
        return String::new();
    }
    let path = rescue_path(app.path());
    match app.result_scene().save_atomic(&path) {
        Ok(()) => format!(": unsaved changes saved to {}", path.display()),
        Err(e) => format!(": unsaved changes lost, the rescue file {} could not be written: {e}", path.display()),
    }
}

/// The terminal as poll(2) on standard input sees it (crossterm reads
/// standard input when it is a terminal, as the editor requires).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tty {
    /// Input to read, or nothing yet after `timeout`.
    Open,
    /// Hung up: its other end closed (`POLLHUP`, `POLLERR`, `POLLNVAL`).
    Gone,
}

/// Waits up to `timeout` for the terminal to have input or hang up.
fn tty_wait(timeout: Duration) -> Tty {
    let mut fd = libc::pollfd { fd: libc::STDIN_FILENO, events: libc::POLLIN, revents: 0 };
    let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
    // SAFETY: one valid pollfd, the count says one.
    let n = unsafe { libc::poll(&mut fd, 1, ms) };
    // (n < 0: interrupted by a signal, which the caller looks at next)
    if n > 0 && fd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 { Tty::Gone } else { Tty::Open }
}

/// Whether crossterm has an event ready, without waiting; a hung-up
/// terminal sets `stop` to [`HANGUP`] and has none. crossterm is asked only
/// right after poll(2) found the terminal open (it reads a dead one
/// forever): the hang-up would have to come in the microseconds between.
fn event_ready(stop: &AtomicUsize) -> io::Result<bool> {
    if tty_wait(Duration::ZERO) == Tty::Gone {
        stop.store(HANGUP, Ordering::Relaxed);
        return Ok(false);
    }
    event::poll(Duration::ZERO)
}

/// Restores the terminal (raw mode off, main screen, no mouse capture, cursor
/// shown). Safe to call more than once.
fn restore() {
    let _ = disable_raw_mode();
    let mut out = io::stdout();
    let _ = execute!(out, DisableMouseCapture, LeaveAlternateScreen, crossterm::cursor::Show);
    let _ = out.flush();
}

/// Holds the terminal in editor mode; dropping it restores the terminal.
struct TerminalGuard;

impl TerminalGuard {
    fn enter() -> io::Result<TerminalGuard> {
        enable_raw_mode()?;
        // From here on, every way out restores the terminal.
        let guard = TerminalGuard;
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            // A solve's worker thread catches its own panics and the editor
            // reports them in the status line: only the main thread's panic
            // ends the editor, so only it restores the terminal and prints.
            if std::thread::current().name() == Some("main") {
                restore();
                previous(info);
            }
        }));
        execute!(io::stdout(), EnterAlternateScreen, EnableMouseCapture)?;
        Ok(guard)
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore();
        // The panic hook stays: restoring twice is harmless.
    }
}

/// Events read but not handled yet.
type Queue = Rc<RefCell<VecDeque<Event>>>;

/// Called while a solve runs: reads the terminal without waiting; an Esc or
/// C-c press cancels the solve (and is used up), anything else is queued.
/// A hung-up terminal cancels it too (and sets `stop`).
fn cancel_requested(queue: &Queue, stop: &AtomicUsize) -> bool {
    while event_ready(stop).unwrap_or(false) {
        let Ok(e) = event::read() else { return false };
        if let Event::Key(k) = &e {
            let ctrl_c = k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
            if k.kind == KeyEventKind::Press && (k.code == KeyCode::Esc || ctrl_c) {
                // (the keys typed ahead and the drag's moves queued while
                // the solve ran are dropped with it, so that the cancel
                // leaves the editor at rest; presses, releases (one ends a
                // drag), scrolls and resizes are kept)
                queue.borrow_mut().retain(|e| !matches!(e, Event::Key(_) | Event::Mouse(MouseEvent { kind: MouseEventKind::Drag(_), .. })));
                return true;
            }
        }
        queue.borrow_mut().push_back(e);
    }
    stop.load(Ordering::Relaxed) == HANGUP
}

/// Events from the terminal (queued ones first). Mouse drags that queued up
/// while a solve was running are merged into the latest one, so dragging a
/// long curve follows the pointer instead of replaying every intermediate
/// position.
struct TerminalEvents {
    queue: Queue,
    /// The terminating signal received, if any (0: none).
    signal: Arc<AtomicUsize>,
}

impl TerminalEvents {
    fn new(queue: &Queue, signal: &Arc<AtomicUsize>) -> TerminalEvents {
        TerminalEvents { queue: Rc::clone(queue), signal: Arc::clone(signal) }
    }

    /// The next event, or `None` once a terminating signal came or the
    /// terminal hung up (waiting for input a fifth of a second at a time,
    /// so that a signal is seen).
    fn read(&self) -> io::Result<Option<Event>> {
        if let Some(e) = self.queue.borrow_mut().pop_front() {
            return Ok(Some(e));
        }
        loop {
            if self.signal.load(Ordering::Relaxed) != 0 {
                return Ok(None);
            }
            if event_ready(&self.signal)? {
                return event::read().map(Some);
            }
            if tty_wait(Duration::from_millis(200)) == Tty::Gone {
                self.signal.store(HANGUP, Ordering::Relaxed);
            }
        }
    }

    fn ready(&self) -> io::Result<bool> {
        Ok(!self.queue.borrow().is_empty() || event_ready(&self.signal)?)
    }
}

impl EventSource for TerminalEvents {
    fn next_event(&mut self) -> io::Result<Option<Event>> {
        let Some(mut ev) = self.read()? else { return Ok(None) };
        while is_drag(&ev) && self.ready()? {
            let Some(next) = self.read()? else { break };
            if is_drag(&next) {
                ev = next;
            } else {
                self.queue.borrow_mut().push_front(next);
                break;
            }
        }
        Ok(Some(ev))
    }
}

fn is_drag(e: &Event) -> bool {
    matches!(e, Event::Mouse(m) if matches!(m.kind, MouseEventKind::Drag(_)))
}
