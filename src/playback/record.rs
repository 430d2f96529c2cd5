//! Recording a session as a key script (`flexcurve --record FILE.keys`).
//!
//! [`Recorder`] wraps the editor's event source: every event the editor
//! reads goes through it and, if the editor counts it (key presses, mouse
//! events, resizes: the same rule as [`crate::app::App::handle_event`]),
//! is written in the notation of [`super::script`] and flushed at once, so a
//! session that ends badly still leaves its keys behind. The script starts
//! with `@resize COLS ROWS` (the terminal's size when recording began), so
//! that replaying it on the same scene with `flexcurve play` goes through the
//! same layouts and mouse mappings and reaches the same final state. A solve
//! cancelled with Esc or C-c is written as `@cancel` after the event that
//! started it (see [`CancelNote`]).

use std::io::{self, Write};
use std::path::Path;

use crossterm::event::{Event, KeyEventKind};

use super::script::{Formatter, Step};
use crate::app::EventSource;

/// Whether the editor acts on this event (and so whether it is recorded):
/// key presses, mouse events and resizes; not key releases or repeats,
/// focus changes or pastes.
pub fn counts(event: &Event) -> bool {
    match event {
        Event::Key(k) => k.kind == KeyEventKind::Press,
        Event::Mouse(_) | Event::Resize(..) => true,
        Event::FocusGained | Event::FocusLost | Event::Paste(_) => false,
    }
}

/// Tells a [`Recorder`] that the solve started by the last event was
/// cancelled. The editor's interrupt check uses up the Esc or C-c that
/// cancels a solve, so the recorder never reads that key: the check calls
/// [`CancelNote::note`] instead, and the recorder writes `@cancel`.
#[derive(Clone, Debug, Default)]
pub struct CancelNote(std::rc::Rc<std::cell::Cell<bool>>);

impl CancelNote {
    /// The solve running now has been cancelled.
    pub fn note(&self) {
        self.0.set(true);
    }

    fn take(&self) -> bool {
        self.0.replace(false)
    }
}

/// An event source that writes what it passes on.
pub struct Recorder<S: EventSource, W: Write> {
    inner: S,
    cancelled: CancelNote,
    out: W,
    formatter: Formatter,
    /// The first write error; recording stops there, editing goes on.
    error: Option<io::Error>,
}

/// What a recording's header says it was recorded on, and how to replay it.
pub fn describe(scene: Option<&Path>, keys: &Path) -> String {
    let keys = keys.display();
    match scene {
        Some(p) => format!(
            "{p}, as it was when recording started (a :w during the session rewrites it)\n\
             replay: flexcurve play {p} {keys}",
            p = p.display()
        ),
        None => format!("the built-in scene\nreplay: flexcurve play {BUILTIN} {keys}"),
    }
}

/// The scene name that `flexcurve play` reads as the editor's built-in scene.
pub const BUILTIN: &str = "@builtin";

impl<S: EventSource> Recorder<S, io::BufWriter<std::fs::File>> {
    /// Records an editor session on `scene` (None: the built-in scene) to
    /// the file `keys`, starting at the terminal size `size`.
    pub fn for_session(keys: &Path, scene: Option<&Path>, inner: S, size: (u16, u16)) -> io::Result<Self> {
        Recorder::create(keys, inner, size, &describe(scene, keys))
    }

    /// Creates (or truncates) the file and writes the script's header.
    pub fn create(path: &Path, inner: S, size: (u16, u16), scene: &str) -> io::Result<Self> {
        let file = std::fs::File::create(path)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        Recorder::new(io::BufWriter::new(file), inner, size, scene)
    }
}

impl<S: EventSource, W: Write> Recorder<S, W> {
    /// Writes the header (a comment naming the scene, and the terminal size
    /// as `@resize`) to `out`; then records every event read through it.
    /// `scene` says in the header what the session was recorded on.
    pub fn new(out: W, inner: S, size: (u16, u16), scene: &str) -> io::Result<Self> {
        let mut r = Recorder { inner, cancelled: CancelNote::default(), out, formatter: Formatter::new(), error: None };
        let mut text = String::new();
        r.formatter.comment(
            &format!("flexcurve key script recorded on {scene}"),
            &mut text,
        );
        r.formatter.push(&Step::Event(Event::Resize(size.0, size.1)), &mut text);
        r.out.write_all(text.as_bytes())?;
        r.out.flush()?;
        Ok(r)
    }

    /// The handle to give the editor's interrupt check (see [`CancelNote`]).
    pub fn cancel_note(&self) -> CancelNote {
        self.cancelled.clone()
    }

    /// Writes `@cancel` if the last event's solve was cancelled.
    fn write_cancel(&mut self) {
        if self.cancelled.take() {
            let mut text = String::new();
            self.formatter.push(&Step::Cancel, &mut text);
            self.write(&text);
        }
    }

    fn write(&mut self, text: &str) {
        if self.error.is_none()
            && let Err(e) = self.out.write_all(text.as_bytes()).and_then(|()| self.out.flush())
        {
            self.error = Some(e);
        }
    }

    /// Ends the last line and flushes; returns the first write error, if
    /// any happened while recording, and the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.write_cancel();
        let mut text = String::new();
        self.formatter.finish(&mut text);
        self.write(&text);
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }
}

impl<S: EventSource, W: Write> EventSource for Recorder<S, W> {
    fn next_event(&mut self) -> io::Result<Option<Event>> {
        // A cancel noted while the last event was handled comes before the
        // next event.
        self.write_cancel();
        let event = self.inner.next_event()?;
        if let Some(e) = &event
            && counts(e)
        {
            let mut text = String::new();
            self.formatter.push(&Step::Event(e.clone()), &mut text);
            self.write(&text);
        }
        Ok(event)
    }
}
