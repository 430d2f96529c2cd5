//! The one run loop, generic over the ratatui backend: the terminal editor
//! (`CrosstermBackend`) and headless playback and tests (`TestBackend`) all
//! go through [`run`].

use std::io;

use crossterm::event::Event;
use ratatui::Terminal;
use ratatui::backend::{Backend, CrosstermBackend, TestBackend};
use ratatui::buffer::Buffer;

use super::App;

/// Where the loop's input comes from: the terminal, a key script, a test.
pub trait EventSource {
    /// The next event; `Ok(None)` when there is no more input (the loop ends).
    fn next_event(&mut self) -> io::Result<Option<Event>>;
}

/// A fixed list of events (tests, playback).
impl EventSource for std::vec::IntoIter<Event> {
    fn next_event(&mut self) -> io::Result<Option<Event>> {
        Ok(self.next())
    }
}

/// What the loop does with `Event::Resize(width, height)`. A real terminal
/// has resized already (ratatui's autoresize picks it up at the next draw);
/// a `TestBackend` is resized to the event's size, so that a key script can
/// resize the screen.
pub trait ResizeBackend: Backend {
    fn resize_to(&mut self, width: u16, height: u16);
}

impl ResizeBackend for TestBackend {
    fn resize_to(&mut self, width: u16, height: u16) {
        self.resize(width, height);
    }
}

impl<W: io::Write> ResizeBackend for CrosstermBackend<W> {
    fn resize_to(&mut self, _width: u16, _height: u16) {}
}

fn io_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> io::Error {
    io::Error::other(e)
}

/// Draws the app, and hands the drawn buffer to the observer.
pub fn draw<B>(terminal: &mut Terminal<B>, app: &App, observer: &mut dyn FnMut(&App, &Buffer)) -> io::Result<()>
where
    B: Backend,
    B::Error: Send + Sync + 'static,
{
    let frame = terminal.draw(|f| f.render_widget(app, f.area())).map_err(io_err)?;
    observer(app, frame.buffer);
    Ok(())
}

/// Draws, then for each event: updates and redraws, until the app quits or
/// the source has no more events. Only key presses count. The observer is
/// called after every draw with the drawn buffer (so playback can grab
/// frames); when the last solve was slow and timings are on, a "solving..."
/// frame is drawn (and observed) before the next solve.
pub fn run<B>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    events: &mut dyn EventSource,
    observer: &mut dyn FnMut(&App, &Buffer),
) -> io::Result<()>
where
    B: ResizeBackend,
    B::Error: Send + Sync + 'static,
{
    draw(terminal, app, observer)?;
    while !app.should_quit() {
        let Some(event) = events.next_event()? else { break };
        if let Event::Resize(w, h) = event {
            terminal.backend_mut().resize_to(w, h);
            terminal.autoresize().map_err(io_err)?;
        }
        if app.expects_slow_solve(&event) {
            app.busy = true;
            draw(terminal, app, observer)?;
        }
        app.handle_event(&event);
        app.busy = false;
        if std::mem::take(&mut app.repaint) {
            // (forgets what the screen holds: every cell is written again)
            terminal.clear().map_err(io_err)?;
        }
        draw(terminal, app, observer)?;
    }
    Ok(())
}
