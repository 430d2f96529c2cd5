//! `flexcurve [SCENE.json]`: the interactive editor on the terminal.
//!
//! The terminal is put in raw mode, on the alternate screen, with mouse
//! capture, and always restored: on quit, on error (a guard's `Drop`) and on
//! panic (a hook that restores before the panic message is printed). Output
//! goes through a `BufWriter` that ratatui flushes once per frame, and
//! ratatui only writes the cells that changed, so a small drag writes a few
//! hundred bytes.

use std::io::{self, BufWriter, Write};
use std::path::PathBuf;
use std::time::Duration;

use crossterm::event::{self, DisableMouseCapture, EnableMouseCapture, Event, MouseEventKind};
use crossterm::execute;
use crossterm::terminal::{EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;

use super::CliResult;
use crate::app::{self, App, EventSource};
use crate::playback::record::Recorder;
use crate::scene::Scene;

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
        Some(p) => Scene::open(p)?.0,
        None => app::default_scene(),
    };
    let mut app = App::new(scene, args.scene.clone())?;
    app.set_show_timing(true);
    app.set_monochrome(std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty()));

    // The recording file is created before the terminal changes mode, so
    // that a bad path is reported plainly.
    let mut recorder = match &args.record {
        Some(keys) => Some(
            Recorder::for_session(keys, args.scene.as_deref(), TerminalEvents::default(), crossterm::terminal::size()?)
                .map_err(|e| super::fail(format!("--record: {e}")))?,
        ),
        None => None,
    };
    let mut plain = TerminalEvents::default();
    let events: &mut dyn EventSource = match recorder.as_mut() {
        Some(r) => r,
        None => &mut plain,
    };
    let guard = TerminalGuard::enter()?;
    let mut terminal = Terminal::new(CrosstermBackend::new(BufWriter::new(io::stdout())))?;
    let result = app::run(&mut terminal, &mut app, events, &mut |_, _| {});
    drop(terminal);
    drop(guard);
    let recorded = recorder.map(|r| r.finish());
    result?;
    if let Some(Err(e)) = recorded {
        return Err(super::fail(format!("--record: the recording is incomplete: {e}")));
    }
    Ok(())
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
            restore();
            previous(info);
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

/// Events from the terminal. Mouse drags that queued up while a solve was
/// running are merged into the latest one, so dragging a long curve follows
/// the pointer instead of replaying every intermediate position.
#[derive(Default)]
struct TerminalEvents {
    pending: Option<Event>,
}

impl EventSource for TerminalEvents {
    fn next_event(&mut self) -> io::Result<Option<Event>> {
        let mut ev = match self.pending.take() {
            Some(e) => e,
            None => event::read()?,
        };
        while is_drag(&ev) && event::poll(Duration::ZERO)? {
            let next = event::read()?;
            if is_drag(&next) {
                ev = next;
            } else {
                self.pending = Some(next);
                break;
            }
        }
        Ok(Some(ev))
    }
}

fn is_drag(e: &Event) -> bool {
    matches!(e, Event::Mouse(m) if matches!(m.kind, MouseEventKind::Drag(_)))
}
