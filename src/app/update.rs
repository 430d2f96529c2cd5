//! The one function that changes the editor: [`update`] applies an action
//! (with its count) to the [`App`]. Every edit of the mechanics goes through
//! [`App::apply_edit`]: it solves from the current equilibrium, and only a
//! successful solve changes anything (and becomes one undo step); a failed
//! solve leaves the curve, the pins and the loads as they were and says why.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::action::Action;
use super::line_edit::{self, LineEdit};
use super::{App, Drag, HelpTop, Message, Mode, SolveInfo};
use crate::model::{Constraints, Dof, Load, Material, ModelKind, Point, State, Theory, Vector};
use crate::solver::{Equilibrium, SolveError, Solver, Step};

/// Rotation of one `r` / `R` press (radians).
pub const ROTATION_STEP: f64 = PI / 12.0;
/// Large moves are this many small moves.
pub const LARGE_STEP: f64 = 8.0;
/// Zoom factor of one `+` / `-` press.
pub const ZOOM_STEP: f64 = 1.25;
/// How far a mouse press may be from a vertex to grab it for a drag, in cells.
pub const GRAB_CELLS: f64 = 3.0;

/// What an edit changes: the mechanics apart from the curve.
#[derive(Clone, Debug)]
pub(crate) struct Edit {
    pub constraints: Constraints,
    pub loads: Vec<Load>,
    pub model: ModelKind,
    pub material: Material,
}

/// Applies one action; `count` is the vim count typed before it, if any.
pub fn update(app: &mut App, action: Action, count: Option<usize>) {
    // A count of 0 is read as 1 (moves did one step and undo none), but by
    // `G`, whose count is a vertex: `0G` selects vertex 0.
    let count = if matches!(action, Action::LastVertex) { count } else { count.map(|c| c.max(1)) };
    app.busy = false;
    let n = count.unwrap_or(1).max(1) as f64;
    let vcount = app.problem.curve.vertex_count();
    let selected = app.selected;
    if !matches!(action, Action::MouseDrag { .. } | Action::MouseRelease) {
        app.message = None;
    }
    // (help scrolling: a line, or the count's lines for a page)
    let lines = u16::try_from(count.unwrap_or(1).max(1)).unwrap_or(u16::MAX);
    match action {
        Action::MoveLeft => app.move_selected(-n, 0.0),
        Action::MoveRight => app.move_selected(n, 0.0),
        Action::MoveUp => app.move_selected(0.0, n),
        Action::MoveDown => app.move_selected(0.0, -n),
        Action::MoveLeftLarge => app.move_selected(-n * LARGE_STEP, 0.0),
        Action::MoveRightLarge => app.move_selected(n * LARGE_STEP, 0.0),
        Action::MoveUpLarge => app.move_selected(0.0, n * LARGE_STEP),
        Action::MoveDownLarge => app.move_selected(0.0, -n * LARGE_STEP),
        Action::NextVertex => {
            let step = count.unwrap_or(1) % vcount;
            app.selected = (app.selected + step) % vcount;
        }
        Action::PrevVertex => {
            let step = count.unwrap_or(1) % vcount;
            app.selected = (app.selected + vcount - step) % vcount;
        }
        Action::FirstVertex => app.selected = 0,
        Action::LastVertex => match count {
            None => app.selected = vcount - 1,
            Some(v) => app.goto_vertex(v),
        },
        Action::GotoVertex(v) => app.goto_vertex(v),
        // (the view follows the restored selection back, as it followed
        // the edit: else `300l u` left the curve off the canvas)
        Action::Undo => {
            app.step_history(count.unwrap_or(1), App::undo_once, ["undone", "undo"]);
            app.keep_in_view();
        }
        Action::Redo => {
            app.step_history(count.unwrap_or(1), App::redo_once, ["redone", "redo"]);
            app.keep_in_view();
        }
        Action::PinPosition => app.toggle_pins(&[Dof::X, Dof::Y], "pin position"),
        Action::PinRotation => app.toggle_pins(&[Dof::Theta], "pin rotation"),
        Action::PinX => app.toggle_pins(&[Dof::X], "pin x"),
        Action::PinY => app.toggle_pins(&[Dof::Y], "pin y"),
        Action::Clamp => app.toggle_pins(&[Dof::X, Dof::Y, Dof::Theta], "clamp"),
        Action::Unpin => {
            let v = app.selected;
            let mut e = app.current_edit();
            e.constraints.clear_vertex(v);
            app.apply_edit(e, &format!("unpin vertex {v}"));
        }
        Action::RotateCcw => app.rotate_selected(n * ROTATION_STEP),
        Action::RotateCw => app.rotate_selected(-n * ROTATION_STEP),
        Action::MomentCcw => app.add_moment(n * app.moment_step()),
        Action::MomentCw => app.add_moment(-n * app.moment_step()),
        Action::ClearMoment => {
            let v = app.selected;
            let mut e = app.current_edit();
            for l in e.loads.iter_mut().filter(|l| l.vertex == v) {
                l.moment = 0.0;
            }
            e.loads.retain(|l| l.moment != 0.0 || l.force != Vector::zeros());
            app.apply_edit(e, &format!("clear the moment on vertex {v}"));
        }
        Action::CycleModel => {
            let mut e = app.current_edit();
            let i = ModelKind::ALL.iter().position(|m| *m == e.model).unwrap_or(0);
            e.model = ModelKind::ALL[(i + 1) % ModelKind::ALL.len()];
            let label = format!("switch to the {} model", e.model.name());
            // (said: a narrow status row drops the model's name)
            if app.apply_edit(e, &label) {
                app.info(format!("the {} model", app.problem.model.name()));
            }
        }
        Action::ToggleTheory => {
            let mut e = app.current_edit();
            e.material.theory = match e.material.theory {
                Theory::EulerBernoulli => Theory::Timoshenko,
                Theory::Timoshenko => Theory::EulerBernoulli,
            };
            let label = format!("switch to {} theory", e.material.theory.name());
            if app.apply_edit(e, &label) {
                app.info(format!("{} theory", app.problem.material.theory.name()));
            }
        }
        Action::ToggleGhost => {
            app.ghost = !app.ghost;
            let how = if app.monochrome { "dotted" } else { "in grey" };
            app.info(if app.ghost { format!("rest shape shown, {how} (v hides it)") } else { "rest shape hidden".into() });
        }
        Action::ToggleImage => match &mut app.image {
            Some(layer) => {
                layer.visible = !layer.visible;
                let said = if layer.visible { "image shown under the curve (i hides it)" } else { "image hidden (i shows it)" };
                app.info(said);
            }
            None => match &app.image_error {
                Some(why) => app.fail(format!("the scene's image is not shown: {why}")),
                None => app.fail("no image attached: add \"image\": {\"path\": \"strip.png\", \"width\": 20} to the scene".into()),
            },
        },
        Action::ZoomIn => app.view = app.view.zoomed(ZOOM_STEP.powf(n.min(50.0)), app.view.center),
        Action::ZoomOut => app.view = app.view.zoomed(ZOOM_STEP.powf(-n.min(50.0)), app.view.center),
        Action::PanLeft => app.pan(-n, 0.0),
        Action::PanRight => app.pan(n, 0.0),
        Action::PanUp => app.pan(0.0, n),
        Action::PanDown => app.pan(0.0, -n),
        Action::Fit => app.view = app.fitted_view(),
        Action::Help => {
            app.mode = match app.mode {
                Mode::Help { .. } => Mode::Normal,
                _ => Mode::Help { top: HelpTop::default() },
            }
        }
        // (from where the last draw showed it, in its lines: a terminal
        // grown since scrolls less far)
        Action::HelpScrollDown => app.scroll_help(|row| row.saturating_add(usize::from(lines))),
        Action::HelpScrollUp => app.scroll_help(|row| row.saturating_sub(usize::from(lines))),
        Action::CommandLine => app.mode = Mode::CommandLine(LineEdit::new()),
        Action::CommandEdit(edit) => {
            if let Mode::CommandLine(line) = &mut app.mode
                && !line.apply(edit, &app.history)
            {
                app.mode = Mode::Normal;
            }
        }
        Action::CommandExecute => {
            if let Mode::CommandLine(line) = std::mem::replace(&mut app.mode, Mode::Normal) {
                let line = line.text().trim();
                line_edit::remember(&mut app.history, line);
                app.execute_line(line);
            }
        }
        Action::Cancel => {
            // (a line left with Esc is recalled with Up, as in vim)
            if let Mode::CommandLine(line) = &app.mode {
                line_edit::remember(&mut app.history, line.text().trim());
            }
            app.mode = Mode::Normal;
            app.keys.count = None;
        }
        // (the message is cleared above, as by every action)
        Action::ClearMessage => {}
        Action::Redraw => app.repaint = true,
        Action::ConfirmYes => {
            app.mode = Mode::Normal;
            if app.save(None, false) {
                app.quit = true;
            }
        }
        Action::ConfirmNo => app.quit = true,
        Action::Save => {
            app.save(None, false);
        }
        Action::Quit => {
            if app.is_dirty() {
                app.mode = Mode::ConfirmQuit;
            } else {
                app.quit = true;
            }
        }
        Action::ForceQuit => app.quit = true,
        Action::MousePress { col, row } => app.mouse_press(col, row),
        Action::MouseDrag { col, row } => app.mouse_drag(col, row),
        Action::MouseRelease => app.mouse_release(),
        Action::ZoomInAt { col, row } => app.zoom_at(col, row, ZOOM_STEP),
        Action::ZoomOutAt { col, row } => app.zoom_at(col, row, 1.0 / ZOOM_STEP),
    }
    if app.selected != selected && !matches!(action, Action::MousePress { .. }) {
        app.keep_in_view();
    }
    // (a count on a key that takes none did the command once: said, so
    // that `5s` in a script is not read as five model switches)
    if let Some(c) = count.filter(|&c| c > 1)
        && ignores_count(action)
        && app.message.as_ref().is_none_or(|m| !m.error)
    {
        let note = format!("count {c} ignored: this key does it once");
        let text = match app.message.take() {
            Some(m) => format!("{} ({note})", m.text),
            None => note,
        };
        app.info(text);
    }
}

/// Whether a normal-mode command does the same whatever its count.
fn ignores_count(action: Action) -> bool {
    matches!(
        action,
        Action::FirstVertex
            | Action::PinPosition
            | Action::PinRotation
            | Action::PinX
            | Action::PinY
            | Action::Clamp
            | Action::Unpin
            | Action::ClearMoment
            | Action::CycleModel
            | Action::ToggleTheory
            | Action::ToggleGhost
            | Action::ToggleImage
            | Action::Fit
            | Action::Help
            | Action::CommandLine
            | Action::Save
            | Action::Quit
            | Action::Redraw
    )
}

/// How a solve on the worker thread ended.
enum Worker {
    Done(Solver, Result<Equilibrium, SolveError>),
    Cancelled,
    /// The solver panicked (a bug): its message.
    Crashed(String),
}

/// Solves on a worker thread, asking `check` every 15 ms whether to give up.
/// A panic of the solver is caught and reported, never left to take the
/// editor down (the terminal's panic hook only acts on the main thread).
fn solve_on_worker(
    mut solver: Solver,
    from: &State,
    from_loads: &[Load],
    edit: &Edit,
    check: &mut dyn FnMut() -> bool,
) -> Worker {
    // A cancel that is already pending cancels this solve however fast it
    // would be, so that a recorded cancel replays the same on any machine.
    if check() {
        return Worker::Cancelled;
    }
    let (tx, rx) = mpsc::channel();
    let (from, from_loads) = (from.clone(), from_loads.to_vec());
    let (constraints, loads) = (edit.constraints.clone(), edit.loads.clone());
    // Raised on cancel, so that the abandoned solve stops at its next
    // iteration instead of keeping a core busy.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    solver.set_cancel(Some(stop.clone()));
    std::thread::spawn(move || {
        let step = Step { from: &from, from_loads: &from_loads, constraints: &constraints, loads: &loads };
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| solver.solve(step)));
        solver.set_cancel(None);
        let _ = tx.send(match outcome {
            Ok(r) => Worker::Done(solver, r),
            Err(payload) => Worker::Crashed(panic_text(payload.as_ref())),
        });
    });
    loop {
        match rx.recv_timeout(Duration::from_millis(15)) {
            Ok(done) => return done,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if check() {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    return Worker::Cancelled;
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => return Worker::Crashed("the solver thread died".into()),
        }
    }
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    match (payload.downcast_ref::<&str>(), payload.downcast_ref::<String>()) {
        (Some(s), _) => s.to_string(),
        (_, Some(s)) => s.clone(),
        _ => "a panic".into(),
    }
}

impl App {
    pub(crate) fn current_edit(&self) -> Edit {
        Edit {
            constraints: self.problem.constraints.clone(),
            loads: self.problem.loads.clone(),
            model: self.problem.model,
            material: self.problem.material,
        }
    }

    /// Solves `edit` from the current equilibrium. On success the edit and
    /// its equilibrium become current and the previous ones one undo step;
    /// on failure nothing changes and the message says why. Returns whether
    /// it succeeded.
    pub(crate) fn apply_edit(&mut self, edit: Edit, label: &str) -> bool {
        self.apply_edit_inner(edit, label, true)
    }

    fn apply_edit_inner(&mut self, edit: Edit, label: &str, record_undo: bool) -> bool {
        // An edit that changes nothing (unpinning a free vertex, say) is no
        // undo step and leaves the scene unmodified.
        let p = &self.problem;
        if edit.constraints == p.constraints && edit.loads == p.loads && edit.model == p.model && edit.material == p.material {
            self.info(format!("{label}: nothing to change"));
            return false;
        }
        let rebuild = edit.model != self.problem.model || edit.material != self.problem.material;
        let mut fresh = None;
        if rebuild {
            match Solver::new(&self.problem.curve, &edit.material, edit.model) {
                Ok(s) => fresh = Some(s),
                Err(e) => {
                    self.fail(format!("{label}: {e}"));
                    return false;
                }
            }
        }
        let started = Instant::now();
        let result = match &mut self.interrupt {
            None => fresh.as_mut().unwrap_or(&mut self.solver).solve(Step {
                from: &self.state,
                from_loads: &self.problem.loads,
                constraints: &edit.constraints,
                loads: &edit.loads,
            }),
            Some(check) => {
                let rebuilt = fresh.is_some();
                let solver = fresh.take().unwrap_or_else(|| self.solver.clone());
                match solve_on_worker(solver, &self.state, &self.problem.loads, &edit, &mut check.0) {
                    // A failed solve of the editor's own solver is kept, as a
                    // solve in place keeps it: the next solve starts from the
                    // same internals (its predictor's factor and corrections)
                    // with or without an interrupt, so a script replays the
                    // same with `--timeout` or `@cancel` as without.
                    Worker::Done(solver, result) if result.is_err() && !rebuilt => {
                        self.solver = solver;
                        result
                    }
                    Worker::Done(solver, result) => {
                        fresh = Some(solver);
                        result
                    }
                    Worker::Cancelled => {
                        self.info(format!("{label}: solve cancelled (the curve is unchanged)"));
                        return false;
                    }
                    Worker::Crashed(why) => {
                        self.fail(format!("{label}: the solver crashed ({why}); the curve is unchanged"));
                        return false;
                    }
                }
            }
        };
        let elapsed = started.elapsed();
        match result {
            Ok(eq) => {
                if record_undo {
                    let snap = self.snapshot(label);
                    self.push_undo(snap);
                }
                if let Some(s) = fresh {
                    self.solver = s;
                }
                self.problem.constraints = edit.constraints;
                self.problem.loads = edit.loads;
                self.problem.model = edit.model;
                self.problem.material = edit.material;
                self.state = eq.state;
                self.measure_rod();
                self.last_solve = Some(SolveInfo { report: eq.report.clone(), elapsed });
                self.report = Some(eq.report);
                self.revision.edit();
                true
            }
            Err(e) => {
                self.fail(format!("{label} failed: {e} (the curve is unchanged)"));
                false
            }
        }
    }

    pub(crate) fn push_undo(&mut self, snap: super::Snapshot) {
        self.undo.push(snap);
        self.redo.clear();
        // Bound the memory of the history: about 24 million numbers of states.
        let per = 3 * self.state.vertex_count().max(1);
        let max = (24_000_000 / per).clamp(20, 1000);
        if self.undo.len() > max {
            let excess = self.undo.len() - max;
            self.undo.drain(..excess);
        }
    }

    fn restore(&mut self, snap: super::Snapshot) {
        if snap.model != self.problem.model || snap.material != self.problem.material {
            if let Ok(s) = Solver::new(&self.problem.curve, &snap.material, snap.model) {
                self.solver = s;
            }
        }
        self.problem.constraints = snap.constraints;
        self.problem.loads = snap.loads;
        self.problem.model = snap.model;
        self.problem.material = snap.material;
        self.state = snap.state;
        self.measure_rod();
        self.report = snap.report;
        self.selected = snap.selected.min(self.problem.curve.vertex_count() - 1);
        // The status line shows the solve that reached this state, its time
        // included, as it did before (not the undone solve's time beside
        // this state's iterations).
        self.last_solve = snap.solve;
        self.revision.current = snap.revision;
        // Where the restored selection is off the canvas (the edit took the
        // view with it), the view it was seen in comes back with it: scrolled
        // just enough, the curve stayed off the canvas but for its tip.
        let seen = self.viewport().is_none_or(|vp| vp.world_to_cell(self.state.point(self.selected)).is_some());
        if !seen {
            self.view = snap.view;
        }
    }

    /// Takes back up to `count` edits, one at a time by `once` (undo or
    /// redo: the label of the edit, `None` when there is none left); where
    /// more than one was, the message names them all, in the order taken
    /// (`2u` named the last only), and where fewer than asked, says so
    /// (`2u` with one edit said "nothing to undo").
    fn step_history(&mut self, count: usize, once: fn(&mut App) -> Option<String>, [done, verb]: [&str; 2]) {
        let mut labels = Vec::new();
        for _ in 0..count {
            let Some(label) = once(self) else { break };
            labels.push(label);
        }
        let edits = if labels.len() > 1 { format!("{done} {} edits", labels.len()) } else { done.to_string() };
        let short = if labels.len() < count { format!(" (nothing more to {verb})") } else { String::new() };
        if !labels.is_empty() && (labels.len() > 1 || !short.is_empty()) {
            self.info(format!("{edits}: {}{short}", labels.join(", ")));
        }
    }

    fn undo_once(&mut self) -> Option<String> {
        let Some(snap) = self.undo.pop() else {
            self.info("nothing to undo");
            return None;
        };
        let label = snap.label.clone();
        // (redone, it selects the vertex it acted on, as undoing it does)
        let mut current = self.snapshot(&label);
        current.selected = snap.selected;
        self.restore(snap);
        self.redo.push(current);
        self.info(format!("undone: {label}"));
        Some(label)
    }

    fn redo_once(&mut self) -> Option<String> {
        let Some(snap) = self.redo.pop() else {
            self.info("nothing to redo");
            return None;
        };
        let label = snap.label.clone();
        let mut current = self.snapshot(&label);
        current.selected = snap.selected;
        self.restore(snap);
        self.undo.push(current);
        self.info(format!("redone: {label}"));
        Some(label)
    }

    pub(crate) fn fail(&mut self, text: String) {
        self.message = Some(Message { text, error: true });
        self.error_count += 1;
    }

    pub(crate) fn info(&mut self, text: impl Into<String>) {
        self.message = Some(Message { text: text.into(), error: false });
    }

    /// World length of one small keyboard step: a cell's width on the last
    /// drawn canvas, or a 64th of the view before anything was drawn.
    pub(crate) fn step(&self) -> f64 {
        match self.viewport() {
            Some(vp) => vp.cell_width(),
            None => self.view.half.x.max(self.view.half.y) / 32.0,
        }
    }

    /// A moment step: the moment that bends the whole rest curve through
    /// 1/16 turn, `E I (2 pi / 16) / L`.
    pub(crate) fn moment_step(&self) -> f64 {
        let m = &self.problem.material;
        m.e * m.i * (2.0 * PI / 16.0) / self.problem.curve.length()
    }

    fn goto_vertex(&mut self, v: usize) {
        let count = self.problem.curve.vertex_count();
        if v < count {
            self.selected = v;
        } else {
            self.fail(format!("no vertex {v}: the curve has vertices 0 to {}", count - 1));
        }
    }

    fn move_selected(&mut self, cells_x: f64, cells_y: f64) {
        let step = self.step();
        let v = self.selected;
        let p = self.state.point(v);
        self.move_vertex_to(v, Point::new(p.x + cells_x * step, p.y + cells_y * step), true);
        self.keep_in_view();
    }

    /// After a keyboard edit or selection: if the selected vertex left the
    /// canvas, scroll the view to bring it back a tenth of the canvas inside
    /// the edge it crossed, keeping the zoom: a step stays one cell long
    /// however far the vertex is taken (a fit here would zoom out and make
    /// every further step longer). `f` fits the curve.
    fn keep_in_view(&mut self) {
        let Some(vp) = self.viewport() else { return };
        let p = self.state.point(self.selected);
        if vp.world_to_cell(p).is_some() {
            return;
        }
        // along each axis it is off, to a tenth of the canvas inside
        let scroll = |v: f64, [lo, hi]: [f64; 2]| -> f64 {
            let m = 0.1 * (hi - lo);
            if v < lo {
                v - (lo + m)
            } else if v > hi {
                v - (hi - m)
            } else {
                0.0
            }
        };
        self.view.center.x += scroll(p.x, vp.x_bounds());
        self.view.center.y += scroll(p.y, vp.y_bounds());
    }

    fn move_vertex_to(&mut self, v: usize, to: Point, record_undo: bool) -> bool {
        let mut e = self.current_edit();
        e.constraints.set(v, Dof::X, to.x);
        e.constraints.set(v, Dof::Y, to.y);
        self.apply_edit_inner(e, &format!("move vertex {v}"), record_undo)
    }

    fn rotate_selected(&mut self, angle: f64) {
        let v = self.selected;
        let mut e = self.current_edit();
        e.constraints.set(v, Dof::Theta, self.state.theta(v) + angle);
        self.apply_edit(e, &format!("rotate vertex {v}"));
        self.keep_in_view();
    }

    fn add_moment(&mut self, moment: f64) {
        let v = self.selected;
        let mut e = self.current_edit();
        match e.loads.iter_mut().find(|l| l.vertex == v) {
            Some(l) => l.moment += moment,
            None => e.loads.push(Load { vertex: v, force: Vector::zeros(), moment }),
        }
        e.loads.retain(|l| l.moment.abs() > 1e-12 * moment.abs() || l.force != Vector::zeros());
        let held = e.constraints.is_set(v, Dof::Theta) && e.loads.iter().any(|l| l.vertex == v && l.moment != 0.0);
        if self.apply_edit(e, &format!("moment on vertex {v}")) && held {
            self.info(format!("moment on vertex {v}: its rotation is held, so the support takes the moment (t unpins it)"));
        }
        self.keep_in_view();
    }

    /// Pins the dofs at their current values, or, if they are all pinned
    /// already, releases them.
    fn toggle_pins(&mut self, dofs: &[Dof], label: &str) {
        let v = self.selected;
        let mut e = self.current_edit();
        let all = dofs.iter().all(|d| e.constraints.is_set(v, *d));
        for &d in dofs {
            if all {
                e.constraints.remove(v, d);
            } else if !e.constraints.is_set(v, d) {
                e.constraints.set(v, d, self.state.dof(v, d));
            }
        }
        let what = if all { "un" } else { "" };
        let label = format!("{what}{label} of vertex {v}");
        // (a pin released from a vertex that keeps others changes how it
        // may move: `x` on a pinned position leaves it sliding along x)
        let kept: Vec<&str> = [(Dof::X, "x"), (Dof::Y, "y"), (Dof::Theta, "θ")].into_iter().filter(|(d, _)| e.constraints.is_set(v, *d)).map(|(_, n)| n).collect();
        if self.apply_edit(e, &label) && all && !kept.is_empty() {
            let slides = match kept.as_slice() {
                ["x"] | ["x", "θ"] => ": it slides along y",
                ["y"] | ["y", "θ"] => ": it slides along x",
                _ => "",
            };
            self.info(format!("{label}; still held: {}{slides}", kept.join(" ")));
        }
    }

    fn pan(&mut self, x: f64, y: f64) {
        let d = 0.125 * self.view.half.x.max(self.view.half.y);
        self.view.center += Vector::new(x * d, y * d);
    }

    fn zoom_at(&mut self, col: u16, row: u16, factor: f64) {
        let at = self.viewport().map(|vp| vp.cell_to_world(col, row)).unwrap_or(self.view.center);
        self.view = self.view.zoomed(factor, at);
    }

    /// The vertex drawn nearest to a cell, and its distance in cell widths
    /// (a row counts as two widths, as it looks).
    fn nearest_vertex(&self, col: u16, row: u16) -> Option<(usize, f64)> {
        let vp = self.viewport()?;
        let target = vp.cell_to_world(col, row);
        let mut best = (0, f64::INFINITY);
        for i in 0..self.state.vertex_count() {
            let d = (self.state.point(i) - target).norm_squared();
            if d < best.1 {
                best = (i, d);
            }
        }
        Some((best.0, best.1.sqrt() / vp.cell_width()))
    }

    fn mouse_press(&mut self, col: u16, row: u16) {
        self.drag = None;
        self.far_press = None;
        let Some(vp) = self.viewport() else { return };
        let a = vp.area;
        if col < a.x || row < a.y || col >= a.x + a.width || row >= a.y + a.height {
            return;
        }
        if let Some((v, dist)) = self.nearest_vertex(col, row) {
            self.selected = v;
            if dist <= GRAB_CELLS {
                self.drag = Some(Drag { vertex: v, before: self.snapshot(&format!("drag vertex {v}")), moved: false });
            } else {
                self.far_press = Some(v);
            }
        }
    }

    fn mouse_drag(&mut self, col: u16, row: u16) {
        let Some(vp) = self.viewport() else { return };
        if let Some(v) = self.far_press.take() {
            // (said once a press: the selection changed, the curve did not)
            self.info(format!("vertex {v} is selected but was too far from the press to drag (over {GRAB_CELLS} cells): press on it to drag it"));
        }
        let Some(drag) = &self.drag else { return };
        let v = drag.vertex;
        let to = vp.cell_to_world(col, row);
        if self.move_vertex_to(v, to, false)
            && let Some(d) = &mut self.drag
        {
            d.moved = true;
        }
    }

    fn mouse_release(&mut self) {
        self.far_press = None;
        if let Some(d) = self.drag.take()
            && d.moved
        {
            self.push_undo(d.before);
        }
    }

    fn execute_line(&mut self, line: &str) {
        let (cmd, arg) = match line.split_once(char::is_whitespace) {
            Some((c, a)) => (c, Some(a.trim()).filter(|a| !a.is_empty())),
            None => (line, None),
        };
        match (cmd, arg) {
            ("", None) => {}
            ("w" | "w!", path) => {
                self.save(path.map(file_name), cmd == "w!");
            }
            ("wq" | "x" | "wq!" | "x!", path) => {
                if self.save(path.map(file_name), cmd.ends_with('!')) {
                    self.quit = true;
                }
            }
            ("q", None) => update(self, Action::Quit, None),
            ("q!", None) => self.quit = true,
            _ => match cmd.parse::<usize>() {
                Ok(v) if arg.is_none() => self.goto_vertex(v),
                // (a number too large for an index is no vertex either)
                Err(_) if arg.is_none() && !cmd.is_empty() && cmd.bytes().all(|b| b.is_ascii_digit()) => {
                    self.fail(format!("no vertex {cmd}: the curve has vertices 0 to {}", self.state.vertex_count() - 1))
                }
                _ => self.fail(format!("unknown command \":{line}\": try :w, :w FILE, :w! FILE, :wq, :x, :q, :q! or :N")),
            },
        }
    }

    /// Saves the scene with its state and report, atomically, to `to` (which
    /// becomes the scene's file) or to the scene's file. Returns whether it
    /// saved. Unless `force` (`:w!`), another file that exists and is not a
    /// scene is not written over (a mistyped `:w notes.json` replaced it):
    /// a scene is, so that a script's `:w out.json` runs again.
    fn save(&mut self, to: Option<PathBuf>, force: bool) -> bool {
        let own = |p: &PathBuf| self.path.as_ref().is_some_and(|q| crate::scene::same_file(p, q));
        let elsewhere = to.as_ref().is_some_and(|p| !own(p));
        let Some(path) = to.or_else(|| self.path.clone()) else {
            self.fail("no file name: save with :w FILE".into());
            return false;
        };
        if self.recording_file.as_deref().is_some_and(|r| crate::scene::same_file(r, &path)) {
            self.fail(format!("not saved: {} is the file this session is recorded to; save with :w FILE", path.display()));
            return false;
        }
        if elsewhere && !force && std::fs::metadata(&path).is_ok_and(|m| m.is_file()) && crate::scene::Scene::load(&path).is_err() {
            self.fail(format!("not saved: {} exists and is not a scene; :w! {} writes over it", path.display(), path.display()));
            return false;
        }
        match self.result_scene().save_atomic(&path) {
            Ok(()) => {
                self.info(format!("saved {}", path.display()));
                self.path = Some(path);
                self.revision.saved = self.revision.current;
                true
            }
            Err(e) => {
                self.fail(format!("not saved: {e}"));
                false
            }
        }
    }
}

/// The file a `:w FILE` names: a leading `~/` is the home directory, as a
/// shell would read it (the command line is not a shell: nothing else is
/// expanded).
fn file_name(arg: &str) -> PathBuf {
    match (arg.strip_prefix("~/"), std::env::var_os("HOME")) {
        (Some(rest), Some(home)) if !home.is_empty() => PathBuf::from(home).join(rest),
        _ => PathBuf::from(arg),
    }
}

#[cfg(test)]
mod tests {
    use super::file_name;
    use std::path::PathBuf;

    #[test]
    fn a_file_name_after_w_reads_a_leading_tilde_as_home() {
        let home = std::env::var_os("HOME").filter(|h| !h.is_empty()).expect("HOME is set");
        assert_eq!(file_name("~/a.json"), PathBuf::from(&home).join("a.json"));
        assert_eq!(file_name("a~/b.json"), PathBuf::from("a~/b.json"));
        assert_eq!(file_name("~a.json"), PathBuf::from("~a.json"), "another user's home is not read");
        assert_eq!(file_name("/tmp/x.json"), PathBuf::from("/tmp/x.json"));
    }
}
