//! The interactive editor: state ([`App`]), [`action`]s, the [`commands`]
//! table, the [`keymap`], one [`update`] function, the [`view`] and the
//! [`run`] loop, generic over the ratatui backend so that the terminal, the
//! tests and key playback share it.
//!
//! Data flows one way: events -> keymap -> action -> update -> App -> view.
//! The view borrows the App and changes nothing; it only remembers the last
//! canvas area (in a `Cell`) so that a mouse cell can be mapped back to the
//! world.

pub mod action;
pub mod commands;
pub mod image_layer;
pub mod keymap;
pub mod line_edit;
pub mod run;
pub mod transform;
pub mod update;
pub mod view;

use std::cell::Cell;
use std::path::PathBuf;
use std::time::Duration;

use crossterm::event::Event;
use ratatui::layout::Rect;

use crate::model::{Constraints, Load, Material, ModelKind, Point, Problem, State};
use crate::scene::{Scene, SceneError};
use crate::solver::{Report, Solver, Step};

pub use action::Action;
pub use run::{EventSource, ResizeBackend, run};
pub use transform::{View, Viewport};

/// What the keyboard is doing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    Normal,
    /// The help overlay, scrolled to show `top` first.
    Help { top: HelpTop },
    /// Typing a `:` command.
    CommandLine(line_edit::LineEdit),
    /// Quit asked with unsaved changes: save first?
    ConfirmQuit,
}

/// Where the help overlay is scrolled to: the first line shown is line
/// `row` of entry `entry`'s wrapped lines (see [`App::help_lines_within`]).
/// Kept by entry, not by line of the overlay, so that a resize, which
/// wraps the entries again, keeps what shows at the top.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HelpTop {
    pub entry: usize,
    pub row: usize,
}

/// A line for the user: information or an error.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// What the last successful solve did.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveInfo {
    pub report: Report,
    pub elapsed: Duration,
}

/// Everything an undo restores.
#[derive(Clone, Debug)]
pub(crate) struct Snapshot {
    pub constraints: Constraints,
    pub loads: Vec<Load>,
    pub model: ModelKind,
    pub material: Material,
    pub state: State,
    pub report: Option<Report>,
    /// The solve that reached `state` and its time, as the status line showed
    /// them (none where the state was not solved here: opened, say).
    pub solve: Option<SolveInfo>,
    /// The view the state was shown in.
    pub view: View,
    pub selected: usize,
    /// What the edit after this snapshot was (for "undone: ...").
    pub label: String,
    /// The state's [`Revision::current`].
    pub revision: u64,
}

/// The edit the state is and the one the file holds (see [`App::is_dirty`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Revision {
    pub current: u64,
    pub saved: u64,
    /// The latest number handed out.
    pub made: u64,
}

impl Revision {
    /// The state becomes a new edit.
    pub fn edit(&mut self) {
        self.made += 1;
        self.current = self.made;
    }
}

/// A mouse drag in progress.
#[derive(Clone, Debug)]
pub(crate) struct Drag {
    pub vertex: usize,
    pub before: Snapshot,
    pub moved: bool,
}

/// A check for "cancel the running solve" (the terminal's Esc or C-c).
pub struct Interrupt(pub Box<dyn FnMut() -> bool>);

impl std::fmt::Debug for Interrupt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Interrupt")
    }
}

/// The editor's whole state.
#[derive(Debug)]
pub struct App {
    pub(crate) scene: Scene,
    pub(crate) path: Option<PathBuf>,
    pub(crate) problem: Problem,
    pub(crate) state: State,
    pub(crate) report: Option<Report>,
    pub(crate) solver: Solver,
    /// The length of the rod in `state`, bows of bent segments included
    /// (`Solver::rod_length`), as the status line shows it: measured once
    /// per new state, not per frame. `None` if it could not be measured.
    pub(crate) rod_length: Option<f64>,
    /// A solver of the geometric (nonlinear) kinematics, kept only while
    /// the model is linear, whose linearised modes do not measure the drawn
    /// rod: it serves `rod_length` alone.
    pub(crate) length_gauge: Option<Solver>,
    pub(crate) selected: usize,
    pub(crate) view: View,
    pub(crate) mode: Mode,
    pub(crate) keys: keymap::Keymap,
    pub(crate) undo: Vec<Snapshot>,
    pub(crate) redo: Vec<Snapshot>,
    /// Which edit the state is (a number each edit makes anew; undo and
    /// redo bring an earlier one back), and which one the file holds: the
    /// scene is unsaved where they differ, so undoing back to the saved
    /// state clears "[+]", as in a text editor.
    pub(crate) revision: Revision,
    pub(crate) message: Option<Message>,
    pub(crate) last_solve: Option<SolveInfo>,
    pub(crate) ghost: bool,
    /// The scene's attached image (issue 6), shown under the curve by `i`.
    pub(crate) image: Option<image_layer::ImageLayer>,
    /// Why the scene's image could not be attached, if it names one.
    pub(crate) image_error: Option<String>,
    pub(crate) quit: bool,
    pub(crate) drag: Option<Drag>,
    /// The vertex a press selected too far from it to grab it, until the
    /// button is released (a drag then says why nothing moves).
    pub(crate) far_press: Option<usize>,
    pub(crate) busy: bool,
    pub(crate) show_timing: bool,
    pub(crate) monochrome: bool,
    pub(crate) recording: Option<Vec<Event>>,
    /// See [`App::set_recording_file`].
    pub(crate) recording_file: Option<PathBuf>,
    /// Asked while a solve runs on a worker thread: true cancels it.
    pub(crate) interrupt: Option<Interrupt>,
    /// The canvas area of the last draw (for mouse mapping).
    pub(crate) canvas_area: Cell<Rect>,
    /// The whole screen of the last draw (`None` before the first).
    pub(crate) screen: Cell<Option<Rect>>,
    /// How far the help could scroll at the last draw (`j` stops there),
    /// in lines of the width its text was wrapped to.
    pub(crate) help_max_scroll: Cell<u16>,
    pub(crate) help_width: Cell<usize>,
    /// Whether a key or press was dropped on the too-small screen since the
    /// latest resize (said once a stretch).
    pub(crate) dropped_while_small: bool,
    /// The command lines run, oldest first, for recall with Up and Down.
    pub(crate) history: Vec<String>,
    /// Whether the next draw paints every cell (C-l), not only the changed.
    pub(crate) repaint: bool,
    /// Error messages shown since the editor opened (each `fail`).
    pub(crate) error_count: u64,
}

/// The built-in scene: a straight open curve of 40 vertices, segments 5
/// units long (195 in all), clamped at vertex 0 (x, y and rotation fixed).
/// The paper's material (E 1, G 1, A 3, I 1) in its pixel-like units: a
/// slender rod (EA L^2 / EI near 1e5) that bends like a ruler and hardly
/// stretches.
pub fn default_scene() -> Scene {
    let points: Vec<String> = (0..40).map(|i| format!("[{}, 0.0]", f64::from(i) * 5.0)).collect();
    let text = format!(
        r#"{{"version": 1, "curve": {{"points": [{}], "closed": false}},
            "constraints": [{{"vertex": 0, "fix": ["x", "y", "theta"]}}]}}"#,
        points.join(", ")
    );
    Scene::parse(&text).expect("the built-in scene is valid")
}

/// How a key press with no command is named in the status line (as key
/// scripts write it), or `None` for keys that are no command's to have
/// (modifiers alone, lock and media keys).
fn unbound_key_name(k: &crossterm::event::KeyEvent) -> Option<String> {
    use crossterm::event::KeyCode;
    match k.code {
        KeyCode::Modifier(_) | KeyCode::Null | KeyCode::CapsLock | KeyCode::NumLock | KeyCode::ScrollLock | KeyCode::Media(_) => None,
        _ => Some(crate::playback::script::format_key(k).unwrap_or_else(|_| format!("{:?}", k.code))),
    }
}

impl App {
    /// Opens a scene: builds the model and solves its constraints and loads
    /// once so the curve starts at an equilibrium. A failing first solve
    /// does not refuse the scene: the curve shows its starting state and the
    /// message says why.
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Result<App, SceneError> {
        Ok(Self::open(scene, path, None)?.expect("a first solve without a cancel flag is never cancelled"))
    }

    /// [`App::new`], the first solve cancelled when `cancel` is raised (by
    /// another thread: a time limit, say): then `None`, no editor.
    pub fn open(scene: Scene, path: Option<PathBuf>, cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>) -> Result<Option<App>, SceneError> {
        let loaded = scene.build()?;
        let problem = loaded.problem;
        let mut solver = Solver::for_problem(&problem)?;
        let from_loads: &[Load] = if scene.state.is_some() { &problem.loads } else { &[] };
        let started = std::time::Instant::now();
        solver.set_cancel(cancel);
        let first = solver.solve(Step {
            from: &loaded.state,
            from_loads,
            constraints: &problem.constraints,
            loads: &problem.loads,
        });
        solver.set_cancel(None);
        // (only a raised flag cancels a solve)
        if matches!(first, Err(crate::solver::SolveError::Cancelled)) {
            return Ok(None);
        }
        let (state, report, message, last_solve) = match first {
            Ok(eq) => {
                let info = SolveInfo { report: eq.report.clone(), elapsed: started.elapsed() };
                (eq.state, Some(eq.report), None, Some(info))
            }
            Err(e) => (
                loaded.state,
                None,
                Some(Message { text: format!("the scene's first solve failed: {e}"), error: true }),
                None,
            ),
        };
        let selected = problem.curve.vertex_count() - 1;
        let (image, image_error, message) = match image_layer::ImageLayer::from_scene(&scene, path.as_deref(), &problem.curve) {
            Ok(image) => (image, None, message),
            Err(text) => (None, Some(text.clone()), message.or(Some(Message { text, error: true }))),
        };
        let mut app = App {
            scene,
            path,
            problem,
            state,
            report,
            solver,
            rod_length: None,
            length_gauge: None,
            selected,
            view: View { center: Point::new(0.0, 0.0), half: crate::model::Vector::new(1.0, 1.0) },
            mode: Mode::Normal,
            keys: keymap::Keymap::new(),
            undo: Vec::new(),
            redo: Vec::new(),
            revision: Revision::default(),
            message,
            last_solve,
            ghost: false,
            image,
            image_error,
            quit: false,
            drag: None,
            far_press: None,
            busy: false,
            show_timing: false,
            monochrome: false,
            recording: None,
            recording_file: None,
            interrupt: None,
            canvas_area: Cell::new(Rect::default()),
            help_max_scroll: Cell::new(u16::MAX),
            help_width: Cell::new(usize::MAX),
            screen: Cell::new(None),
            dropped_while_small: false,
            history: Vec::new(),
            repaint: false,
            error_count: 0,
        };
        app.view = app.fitted_view();
        app.measure_rod();
        Ok(Some(app))
    }

    /// Feeds one terminal event through the keymap and the update. Only key
    /// presses count (releases and repeats are ignored). Every event that
    /// counted is appended to the recording, if one is on.
    pub fn handle_event(&mut self, event: &Event) {
        let counted = match event {
            Event::Key(k) => k.kind == crossterm::event::KeyEventKind::Press,
            Event::Mouse(_) | Event::Resize(..) => true,
            _ => false,
        };
        if !counted {
            return;
        }
        if let Some(rec) = &mut self.recording {
            rec.push(event.clone());
        }
        if matches!(event, Event::Resize(..)) {
            self.dropped_while_small = false;
        }
        // A mouse event off the screen comes from a script only (`@mouse down
        // 400 10` on 80 columns): said, so that `play --strict` lists it,
        // where it did nothing without a word.
        // (a press or a scroll: a drag or a release that leaves the screen
        // still ends the drag it belongs to)
        if let Event::Mouse(m) = event
            && !matches!(m.kind, crossterm::event::MouseEventKind::Drag(_) | crossterm::event::MouseEventKind::Up(_) | crossterm::event::MouseEventKind::Moved)
            && let Some(screen) = self.screen.get()
            && (m.column >= screen.right() || m.row >= screen.bottom())
        {
            self.fail(format!("mouse event at column {}, row {} is off the {}x{} screen", m.column, m.row, screen.width, screen.height));
            return;
        }
        if self.too_small() && !matches!(event, Event::Resize(..)) {
            // (nothing shows what a key would do: only q, which the screen
            // offers when nothing is unsaved)
            let quits = matches!(event, Event::Key(k) if k.code == crossterm::event::KeyCode::Char('q')) && !self.is_dirty();
            let pressed = matches!(event, Event::Key(_) | Event::Mouse(crossterm::event::MouseEvent { kind: crossterm::event::MouseEventKind::Down(_), .. }));
            if quits {
                self.quit = true;
            } else if pressed && !self.dropped_while_small {
                // An error, shown once the screen is large enough, once a
                // stretch of dropped keys and presses between resizes
                // (`play --strict` lists it: a script's keys were dropped).
                // A command line being typed is dropped with them: Enter
                // would run what was left of it (`:w zz` for `:w zz.json`).
                self.dropped_while_small = true;
                let line = matches!(self.mode, Mode::CommandLine(_));
                if line {
                    self.mode = Mode::Normal;
                }
                let left = if line { "; the command line was dropped with them" } else { "" };
                self.fail(format!("keys ignored while the terminal was too small (it needs {}x{}){left}", view::MIN_WIDTH, view::MIN_HEIGHT));
            }
            return;
        }
        let actions = self.keys.map_event_all(&self.mode, event);
        if actions.is_empty() && self.mode == Mode::Normal && self.keys.count.is_none() {
            // (a digit starts a count; a key no command has says so, so that
            // a typo, or a script's, is seen: `play --strict` counts it)
            if let Event::Key(k) = event
                && let Some(name) = unbound_key_name(k)
            {
                // (keys that quit other programs point to the one that quits here)
                let quits = matches!(name.as_str(), "<C-c>" | "<C-d>" | "<C-q>" | "<C-x>" | "<C-z>");
                let hint = if quits { "q quits, ? lists the keys" } else { "? lists them" };
                self.fail(format!("{name}: no command on this key ({hint})"));
            }
        } else if actions.is_empty() && self.mode == Mode::ConfirmQuit {
            // (the question stays; a key it does not take is said, so that
            // `play --strict` counts a script's keys lost to it)
            if let Event::Key(k) = event
                && let Some(name) = unbound_key_name(k)
            {
                self.fail(format!("{name} does not answer the question: y saves and quits, n quits, Esc stays"));
            }
        }
        for (action, count) in actions {
            update::update(self, action, count);
        }
    }

    pub fn should_quit(&self) -> bool {
        self.quit
    }

    /// The current problem: curve, material, model, constraints and loads.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The current equilibrium (or the starting state if the first solve failed).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The report of the solve that found the current state.
    pub fn report(&self) -> Option<&Report> {
        self.report.as_ref()
    }

    /// The length of the rod in the current state, the bows of bent
    /// segments included (`Solver::rod_length`, with the geometric
    /// kinematics whatever the model): what the status line shows as
    /// `length`. The nonlinear model keeps it at the rest length.
    pub fn rod_length(&self) -> Option<f64> {
        self.rod_length
    }

    /// The scene the editor was opened on, as it was read.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn path(&self) -> Option<&std::path::Path> {
        self.path.as_deref()
    }

    pub fn selected(&self) -> usize {
        self.selected
    }

    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    /// How many error messages the editor has shown since it opened (one
    /// shown again unchanged by a later failure counts again).
    pub fn errors_shown(&self) -> u64 {
        self.error_count
    }

    pub fn message(&self) -> Option<&Message> {
        self.message.as_ref()
    }

    /// Whether there are edits not saved yet.
    pub fn is_dirty(&self) -> bool {
        self.revision.current != self.revision.saved
    }

    /// Whether a "solving..." frame is being shown.
    pub fn is_busy(&self) -> bool {
        self.busy
    }

    pub fn last_solve(&self) -> Option<&SolveInfo> {
        self.last_solve.as_ref()
    }

    /// Number of edits that can be undone / redone.
    pub fn history_len(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    /// Shows solve times in the status line and draws a "solving..." frame
    /// before a solve when the last one was slow. Off by default, so that
    /// tests and playback render deterministically.
    pub fn set_show_timing(&mut self, on: bool) {
        self.show_timing = on;
    }

    /// Runs every solve on a worker thread and calls `check` about every
    /// 15 ms while it runs; when `check` returns true the solve is abandoned
    /// (its thread finishes in the background, its result is dropped) and
    /// the curve stays as it was. Without it (tests, playback) solves run
    /// on the calling thread.
    pub fn set_interrupt(&mut self, check: impl FnMut() -> bool + 'static) {
        self.interrupt = Some(Interrupt(Box::new(check)));
    }

    /// Draws without colour (NO_COLOR); markers are glyphs anyway.
    pub fn set_monochrome(&mut self, on: bool) {
        self.monochrome = on;
    }

    /// The file the session's input is recorded to (`--record`): a save
    /// there is refused (it would replace the recording with the scene).
    pub fn set_recording_file(&mut self, path: Option<PathBuf>) {
        self.recording_file = path;
    }

    /// Starts recording every event that [`App::handle_event`] counts.
    pub fn start_recording(&mut self) {
        self.recording = Some(Vec::new());
    }

    /// The events recorded so far (empty when not recording).
    pub fn recorded_events(&self) -> &[Event] {
        self.recording.as_deref().unwrap_or(&[])
    }

    /// The canvas area of the last draw.
    pub fn canvas_area(&self) -> Rect {
        self.canvas_area.get()
    }

    /// The transform of the last drawn canvas with the current view.
    pub fn viewport(&self) -> Option<Viewport> {
        Viewport::new(self.canvas_area.get(), &self.view)
    }

    pub fn view(&self) -> &View {
        &self.view
    }

    /// The scene as it stands: the opened scene with the current model,
    /// theory, constraints and loads, plus `state` and `report` (the
    /// core's result format). This is what `:w` writes.
    pub fn result_scene(&self) -> Scene {
        self.scene.edited(&self.problem, Some(&self.state), self.report.as_ref())
    }

    /// Would this event start a solve that may take long? Then the run
    /// loop shows "solving..." first. Only with timings on (interactive):
    /// an event that solves (peeked through a copy of the keymap) on a curve
    /// of 500+ vertices, after a solve over 30 ms, or with a count of 10+.
    pub fn expects_slow_solve(&self, event: &Event) -> bool {
        if !self.show_timing {
            return false;
        }
        let mapped = self.keys.clone().map_event_all(&self.mode, event);
        let solves = |a: &Action| a.solves() && (self.drag.is_some() || !matches!(a, Action::MouseDrag { .. }));
        let Some(count) = mapped.iter().find(|(a, _)| solves(a)).map(|(_, c)| c.unwrap_or(1)) else {
            return false;
        };
        let slow = self.last_solve.as_ref().is_some_and(|s| s.elapsed > Duration::from_millis(30));
        slow || count >= 10 || self.problem.curve.vertex_count() >= 500
    }

    pub(crate) fn fitted_view(&self) -> View {
        let mut lo = self.state.point(0);
        let mut hi = lo;
        let mut include = |p: Point| {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        };
        for i in 0..self.state.vertex_count() {
            include(self.state.point(i));
        }
        if self.ghost {
            for p in self.problem.curve.points() {
                include(*p);
            }
        }
        View::fit(lo, hi, 0.08)
    }

    /// Whether the last draw found the terminal too small for the editor
    /// (keys then do nothing unseen: only `q` quits, with nothing unsaved).
    pub(crate) fn too_small(&self) -> bool {
        self.screen.get().is_some_and(|s| s.width < view::MIN_WIDTH || s.height < view::MIN_HEIGHT)
    }

    pub(crate) fn snapshot(&self, label: &str) -> Snapshot {
        Snapshot {
            constraints: self.problem.constraints.clone(),
            loads: self.problem.loads.clone(),
            model: self.problem.model,
            material: self.problem.material,
            state: self.state.clone(),
            report: self.report.clone(),
            solve: self.last_solve.clone(),
            view: self.view,
            selected: self.selected,
            label: label.to_string(),
            revision: self.revision.current,
        }
    }

    /// Measures `rod_length` for the current state: O(n), called whenever
    /// the state changes. The nonlinear and co-rotational solvers measure
    /// the drawn rod themselves; the linear model's modes are linearised
    /// about the rest shape (a rotated segment would seem to stretch), so a
    /// geometric gauge, built once when needed, measures it instead.
    pub(crate) fn measure_rod(&mut self) {
        if self.solver.model() != ModelKind::Linear {
            self.length_gauge = None;
            self.rod_length = Some(self.solver.rod_length(&self.state));
            return;
        }
        if self.length_gauge.is_none() {
            self.length_gauge = Solver::new(&self.problem.curve, &self.problem.material, ModelKind::Nonlinear).ok();
        }
        self.rod_length = self.length_gauge.as_ref().map(|g| g.rod_length(&self.state));
    }

    pub(crate) fn moment_at(&self, v: usize) -> f64 {
        self.problem.loads.iter().filter(|l| l.vertex == v).map(|l| l.moment).sum()
    }
}
