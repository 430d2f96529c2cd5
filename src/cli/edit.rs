//! `flexcurve [SCENE.json]`: the interactive editor on the terminal.
//!
//! The terminal is put in raw mode, on the alternate screen, with mouse
//! capture, and always restored: on quit, on error (a guard's `Drop`), on
//! panic (a hook that restores before the panic message is printed) and on
//! SIGTERM, SIGHUP or SIGQUIT (the loop ends as on quit, a solve under way
//! is cancelled, and unsaved changes go to a rescue file first). Output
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
    self, DisableMouseCapture, EnableMouseCapture, Event, KeyCode, KeyEventKind, KeyModifiers, MouseEventKind,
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
}

pub fn run(args: &Args) -> CliResult {
    let scene = match &args.scene {
        Some(p) => super::open_scene(p)?.0,
        None => app::default_scene(),
    };
    let mut app = App::new(scene, args.scene.clone())?;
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
    let signalled = Arc::clone(&signal);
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
        if signalled.load(Ordering::Relaxed) != 0 {
            return true;
        }
        let cancel = cancel_requested(&waiting);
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
    drop(terminal);
    drop(guard);
    let recorded = recorder.map(|r| r.finish());
    let sig = signal.load(Ordering::Relaxed);
    if sig != 0 {
        return Err(super::fail(stopped_by(sig as i32, &app)));
    }
    result?;
    if let Some(Err(e)) = recorded {
        return Err(super::fail(format!("--record: the recording is incomplete: {e}")));
    }
    Ok(())
}

/// The signals that end the editor cleanly.
const TERMINATING: [i32; 3] = [signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP, signal_hook::consts::SIGQUIT];

/// Where unsaved changes go when a signal ends the editor: beside the
/// scene's file (`NAME.rescue.json`), or `flexcurve-rescue.json` in the
/// working directory for a scene without one.
pub fn rescue_path(scene: Option<&Path>) -> PathBuf {
    match scene {
        Some(p) => {
            let stem = p.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
            p.with_file_name(format!("{stem}.rescue.json"))
        }
        None => PathBuf::from("flexcurve-rescue.json"),
    }
}

/// Saves unsaved changes to the rescue file (atomically) after signal
/// `sig` ended the editor, and says what happened.
fn stopped_by(sig: i32, app: &App) -> String {
    let name = match sig {
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "SIGQUIT",
    };
    if !app.is_dirty() {
        return format!("stopped by {name} (no unsaved changes)");
    }
    let path = rescue_path(app.path());
    match app.result_scene().save_atomic(&path) {
        Ok(()) => format!("stopped by {name}: unsaved changes saved to {}", path.display()),
        Err(e) => format!("stopped by {name}: unsaved changes lost, the rescue file {} could not be written: {e}", path.display()),
    }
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
fn cancel_requested(queue: &Queue) -> bool {
    while event::poll(Duration::ZERO).unwrap_or(false) {
        let Ok(e) = event::read() else { return false };
        if let Event::Key(k) = &e {
            let ctrl_c = k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
            if k.kind == KeyEventKind::Press && (k.code == KeyCode::Esc || ctrl_c) {
                return true;
            }
        }
        queue.borrow_mut().push_back(e);
    }
    false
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

    /// The next event, or `None` once a terminating signal came (waiting
    /// for input a fifth of a second at a time, so that it is seen).
    fn read(&self) -> io::Result<Option<Event>> {
        if let Some(e) = self.queue.borrow_mut().pop_front() {
            return Ok(Some(e));
        }
        loop {
            if self.signal.load(Ordering::Relaxed) != 0 {
                return Ok(None);
            }
            if event::poll(Duration::from_millis(200))? {
                return event::read().map(Some);
            }
        }
    }

    fn ready(&self) -> io::Result<bool> {
        Ok(!self.queue.borrow().is_empty() || event::poll(Duration::ZERO)?)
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
