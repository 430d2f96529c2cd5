//! The view: `Widget for &App`. It borrows the app and changes nothing but
//! the remembered canvas area (a `Cell`, for mouse mapping).
//!
//! Layout: the canvas fills the screen above three text rows: the selected
//! vertex, the last solve, and a message / command line. The curve is one
//! braille [`Polyline`] shape; pins and the selection are glyphs drawn over
//! the canvas (see [`LEGEND`](super::commands::LEGEND)), so they show without
//! colour.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Painter, Shape};
use ratatui::widgets::{Block, Clear, Paragraph, Widget, Wrap};

use super::commands::{COMMANDS, LEGEND, LINE_COMMANDS, MOUSE, keys_text};
use super::transform::Viewport;
use super::line_edit::LineEdit;
use super::{App, HelpTop, Mode};
use crate::model::{Dof, Point};

/// The smallest screen the layout needs.
pub const MIN_WIDTH: u16 = 30;
pub const MIN_HEIGHT: u16 = 6;
/// Text rows under the canvas.
const STATUS_ROWS: u16 = 3;

/// Points of a polyline: a state's `(x, y, theta)` triples or plain points.
#[derive(Clone, Copy, Debug)]
pub enum Coords<'a> {
    /// `q = [x0, y0, t0, x1, y1, t1, ...]`.
    Strided(&'a [f64]),
    Points(&'a [Point]),
}

impl Coords<'_> {
    fn len(&self) -> usize {
        match self {
            Coords::Strided(q) => q.len() / 3,
            Coords::Points(p) => p.len(),
        }
    }

    fn get(&self, i: usize) -> Point {
        match self {
            Coords::Strided(q) => Point::new(q[3 * i], q[3 * i + 1]),
            Coords::Points(p) => p[i],
        }
    }
}

/// A whole polyline as one canvas shape: every segment is clipped to the
/// canvas and rasterised in dots, with no per-segment allocation, so a
/// 100,000-vertex curve draws in about a millisecond.
#[derive(Clone, Copy, Debug)]
pub struct Polyline<'a> {
    pub viewport: &'a Viewport,
    pub coords: Coords<'a>,
    pub closed: bool,
    pub color: Color,
}

impl Polyline<'_> {
    /// The map from a point index to its continuous dot coordinates, the
    /// viewport's transform unrolled: dot = ((x - left) s, (top - y) s).
    fn dots(&self) -> impl Fn(usize) -> (f64, f64) + '_ {
        let left = self.viewport.x_bounds()[0];
        let top = self.viewport.y_bounds()[1];
        let s = self.viewport.scale;
        move |i| {
            let p = self.coords.get(i);
            ((p.x - left) * s, (top - p.y) * s)
        }
    }
}

impl Shape for Polyline<'_> {
    fn draw(&self, painter: &mut Painter) {
        let n = self.coords.len();
        if n == 0 {
            return;
        }
        let (w, h) = self.viewport.dots();
        let dot = self.dots();
        let (wf, hf) = (w as f64 - 0.5, h as f64 - 0.5);
        let inside = |d: (f64, f64)| d.0 >= -0.5 && d.1 >= -0.5 && d.0 < wf && d.1 < hf;
        let mut prev = dot(0);
        let mut last_dot = (usize::MAX, usize::MAX);
        if n == 1 {
            raster(prev, prev, w, h, painter, self.color);
        }
        let end = if self.closed { n } else { n - 1 };
        for i in 1..=end {
            let cur = dot(i % n);
            // Most segments of a long curve fall within one dot: paint it
            // once, without clipping or stepping.
            let a = (prev.0.round(), prev.1.round());
            let b = (cur.0.round(), cur.1.round());
            if a == b && inside(cur) {
                let d = (b.0 as usize, b.1 as usize);
                if d != last_dot {
                    painter.paint(d.0, d.1, self.color);
                    last_dot = d;
                }
            } else {
                raster(prev, cur, w, h, painter, self.color);
                last_dot = (usize::MAX, usize::MAX);
            }
            prev = cur;
        }
    }
}

/// A polyline drawn dotted: a dot every `every` dots of its length. The
/// ghost of the rest shape without colour, which a solid line would not
/// tell from the curve.
pub struct Dotted<'a> {
    pub line: Polyline<'a>,
    pub every: f64,
}

impl Shape for Dotted<'_> {
    fn draw(&self, painter: &mut Painter) {
        let l = &self.line;
        let n = l.coords.len();
        let (w, h) = l.viewport.dots();
        let point_dot = l.dots();
        let dot = |i: usize| point_dot(i % n);
        let end = if l.closed { n } else { n.saturating_sub(1) };
        // (the length left before the next dot, carried from segment to segment)
        let mut ahead = 0.0f64;
        for i in 0..end {
            let (a, b) = (dot(i), dot(i + 1));
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            let mut t = ahead;
            while t <= len {
                let f = if len > 0.0 { t / len } else { 0.0 };
                let (x, y) = ((a.0 + f * (b.0 - a.0)).round(), (a.1 + f * (b.1 - a.1)).round());
                if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
                    painter.paint(x as usize, y as usize, l.color);
                }
                t += self.every;
            }
            ahead = t - len;
        }
    }
}

/// Paints the dots of the segment `a -> b` (continuous dot coordinates)
/// that lie on the `w x h` dot grid.
fn raster(a: (f64, f64), b: (f64, f64), w: usize, h: usize, painter: &mut Painter, color: Color) {
    let Some((a, b)) = clip(a, b, (-0.5, w as f64 - 0.5), (-0.5, h as f64 - 0.5)) else { return };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let steps = dx.abs().max(dy.abs()).ceil() as usize;
    let mut last = (usize::MAX, usize::MAX);
    for k in 0..=steps {
        // The ends exactly, so that a vertex's dot is the one its marker uses.
        let (fx, fy) = if k == steps {
            b
        } else {
            let t = k as f64 / steps as f64;
            (a.0 + dx * t, a.1 + dy * t)
        };
        let x = fx.round().clamp(0.0, (w - 1) as f64) as usize;
        let y = fy.round().clamp(0.0, (h - 1) as f64) as usize;
        if (x, y) != last {
            painter.paint(x, y, color);
            last = (x, y);
        }
    }
}

/// Liang-Barsky clipping of the segment `a -> b` to a box.
fn clip(a: (f64, f64), b: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - xr.0), (dx, xr.1 - a.0), (-dy, a.1 - yr.0), (dy, yr.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// The count being typed, as the status line shows it: said where it
/// reached the cap (`99999` showed `count 9999` without a word).
fn count_text(c: usize) -> String {
    if c >= super::keymap::MAX_COUNT { format!("count {c} (the most)  ") } else { format!("count {c}  ") }
}

/// The glyph of a vertex's pins (see the legend), `None` when unpinned.
pub fn pin_glyph(x: bool, y: bool, theta: bool) -> Option<&'static str> {
    match (x, y, theta) {
        (true, true, true) => Some("#"),
        (true, true, false) => Some("+"),
        (false, false, true) => Some("o"),
        (true, false, false) => Some("|"),
        (false, true, false) => Some("-"),
        (true, false, true) => Some("I"),
        (false, true, true) => Some("="),
        (false, false, false) => None,
    }
}

impl App {
    fn style(&self, color: Color) -> Style {
        if self.monochrome { Style::default() } else { Style::default().fg(color) }
    }

    fn pins_of(&self, v: usize) -> (bool, bool, bool) {
        let c = &self.problem.constraints;
        (c.is_set(v, Dof::X), c.is_set(v, Dof::Y), c.is_set(v, Dof::Theta))
    }

    /// The status row about the selected vertex.
    pub fn vertex_status(&self) -> String {
        self.vertex_status_within(usize::MAX)
    }

    /// [`App::vertex_status`] in at most `width` columns where it can be:
    /// shorter words first, then the rotation and the moment dropped, so
    /// that a narrow terminal keeps which vertex is selected, its pins and
    /// where it is.
    pub fn vertex_status_within(&self, width: usize) -> String {
        let v = self.selected;
        let n = self.problem.curve.vertex_count();
        let (x, y, t) = self.pins_of(v);
        let pins: Vec<&str> = [(x, "x"), (y, "y"), (t, "θ")].into_iter().filter(|p| p.0).map(|p| p.1).collect();
        let pins = if pins.is_empty() { "none".to_string() } else { pins.join(" ") };
        let p = self.state.point(v);
        let at = format!("({}, {})", round(p.x, 3), round(p.y, 3));
        let theta = format!("θ {}°", round(self.state.theta(v).to_degrees(), 1));
        let m = self.moment_at(v);
        let moment = if m != 0.0 { format!("  moment {}", round(m, 4)) } else { String::new() };
        fit(
            width,
            [
                format!("vertex {v} of 0-{}  pins: {pins}  at {at}  {theta}{moment}", n - 1),
                format!("v {v}/{}  pins {pins}  {at}  {theta}{moment}", n - 1),
                format!("v {v}/{}  pins {pins}  {at}  {theta}", n - 1),
                format!("v {v}/{} {pins} {at}", n - 1),
            ],
        )
    }

    /// The status row about the model and the last solve.
    pub fn solve_status(&self) -> String {
        self.solve_status_within(usize::MAX)
    }

    /// [`App::solve_status`] in at most `width` columns where it can be:
    /// a shorter word for the length, then the rest length dropped, the
    /// theory's name shortened, the theory and the model dropped, so that a narrow terminal keeps the last solve's figures.
    pub fn solve_status_within(&self, width: usize) -> String {
        let model = self.problem.model.name();
        let theory = self.problem.material.theory;
        let short_theory = match theory {
            crate::model::Theory::EulerBernoulli => "e-b",
            crate::model::Theory::Timoshenko => "timo",
        };
        // The rod's length, bows of bent segments included: what the
        // nonlinear model keeps (the chords' polyline is shorter where the
        // rod bends).
        let length = self.rod_length.map_or_else(|| "?".to_string(), |l| round(l, 4));
        let rest = round(self.problem.curve.length(), 4);
        let solve = match &self.report {
            Some(r) => {
                let mut s = format!(" · {} it · res {}", r.iterations, self.residual_text(r.residual));
                if let (true, Some(info)) = (self.show_timing, &self.last_solve) {
                    s += &format!(" · {:.1} ms", info.elapsed.as_secs_f64() * 1e3);
                }
                s
            }
            None => " · not solved".to_string(),
        };
        let last = solve.trim_start_matches(" · ").to_string();
        fit(
            width,
            [
                format!("{model} · {} · length {length} (rest {rest}){solve}", theory.name()),
                format!("{model} · {} · len {length} (rest {rest}){solve}", theory.name()),
                format!("{model} · {} · len {length}{solve}", theory.name()),
                format!("{model} · {short_theory} · len {length}{solve}"),
                format!("{model} · len {length}{solve}"),
                format!("len {length}{solve}"),
                last,
            ],
        )
    }

    /// Residuals below 1e-8 vary in their last digits across platforms, so
    /// the deterministic display (timings off) only says they are small.
    fn residual_text(&self, r: f64) -> String {
        if r == 0.0 {
            "0".into()
        } else if !self.show_timing && r < 1e-8 {
            "<1e-8".into()
        } else {
            format!("{r:.1e}")
        }
    }

    /// The bottom row: command line, question, message or hints.
    fn bottom_line(&self, width: usize) -> Line<'_> {
        if let Mode::CommandLine(line) = &self.mode {
            return command_line(line, width);
        }
        if self.mode == Mode::ConfirmQuit {
            // (within the three rows a message may take)
            let ask = fit(
                3 * width,
                [
                    "unsaved changes: save before quitting? y = save and quit, n = quit without saving, Esc = stay".to_string(),
                    "unsaved changes: y = save and quit, n = quit, Esc = stay".to_string(),
                ],
            );
            return Line::from(Span::styled(ask, self.style(Color::Yellow).add_modifier(Modifier::BOLD)));
        }
        if self.busy {
            return Line::from(Span::styled("solving... (Esc or C-c cancels)", self.style(Color::Yellow)));
        }
        let file = match &self.path {
            Some(p) => p.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
            None => "[no file]".into(),
        };
        let modified = if self.is_dirty() { " [+]" } else { "" };
        let mut spans = Vec::new();
        if let Some(m) = &self.message {
            // (a count being typed shows before the message it would hide)
            if let Some(c) = self.keys.count {
                spans.push(Span::raw(count_text(c)));
            }
            let (prefix, color) = if m.error { ("error: ", Color::Red) } else { ("", Color::Green) };
            spans.push(Span::styled(format!("{prefix}{}", m.text), self.style(color)));
        } else {
            let count = self.keys.count.map(count_text).unwrap_or_default();
            // (the hints shorten to fit one row rather than wrap onto the canvas)
            let room = width.saturating_sub(count.chars().count());
            let hints = fit(
                room,
                [
                    format!("{file}{modified}  ? help  :w save  q quit"),
                    format!("{file}{modified}  ? help"),
                    format!("{}? help", if self.is_dirty() { "[+] " } else { "" }),
                ],
            );
            spans.push(Span::raw(format!("{count}{hints}")));
        }
        Line::from(spans)
    }

    fn draw_markers(&self, vp: &Viewport, buf: &mut Buffer) {
        let area = vp.area;
        let mut put = |col: u16, row: u16, glyph: &str, style: Style| {
            if col >= area.x && col < area.right() && row >= area.y && row < area.bottom() {
                buf[(col, row)].set_symbol(glyph).set_style(style);
            }
        };
        let pin_style = self.style(Color::Magenta).add_modifier(Modifier::BOLD);
        let mut last = usize::MAX;
        for c in self.problem.constraints.iter() {
            if c.vertex == last {
                continue;
            }
            last = c.vertex;
            let (x, y, t) = self.pins_of(c.vertex);
            if let (Some(g), Some((col, row))) = (pin_glyph(x, y, t), vp.world_to_cell(self.state.point(c.vertex))) {
                put(col, row, g, pin_style);
            }
        }
        for l in &self.problem.loads {
            if l.moment != 0.0 && !self.problem.constraints.iter().any(|c| c.vertex == l.vertex) {
                if let Some((col, row)) = vp.world_to_cell(self.state.point(l.vertex)) {
                    put(col, row, "*", pin_style);
                }
            }
        }
        let v = self.selected;
        if let Some((col, row)) = vp.world_to_cell(self.state.point(v)) {
            let sel = self.style(Color::Yellow).add_modifier(Modifier::BOLD);
            let (x, y, t) = self.pins_of(v);
            let glyph = pin_glyph(x, y, t).unwrap_or(if self.moment_at(v) != 0.0 { "*" } else { "@" });
            put(col, row, glyph, sel);
            if col > area.x {
                put(col - 1, row, "[", sel);
            }
            put(col + 1, row, "]", sel);
        }
    }

    /// The help text: every command of the table, the `:` commands, the
    /// mouse and the legend, as section titles and (keys, what they do).
    fn help_entries() -> Vec<(String, Option<&'static str>)> {
        let mut lines = vec![("Keys (counts: 10l moves 10 steps, 5G selects vertex 5)".to_string(), None)];
        lines.extend(COMMANDS.iter().map(|c| (keys_text(c), Some(c.help))));
        lines.push(("Command line".into(), None));
        lines.extend(LINE_COMMANDS.iter().map(|(k, h)| (k.to_string(), Some(*h))));
        lines.push(("Mouse".into(), None));
        lines.extend(MOUSE.iter().map(|(k, h)| (k.to_string(), Some(*h))));
        lines.push(("Markers".into(), None));
        lines.extend(LEGEND.iter().map(|(k, h)| (k.to_string(), Some(*h))));
        lines
    }

    /// [`App::help_lines_within`] at full width: one line per entry.
    pub fn help_lines() -> Vec<String> {
        Self::help_lines_within(usize::MAX)
    }

    /// The help text in lines of at most `width` columns: keys in a column
    /// of 18, their descriptions beside them, wrapped under themselves; on
    /// a narrow screen (under 40 columns) each description goes under its
    /// keys instead, indented.
    pub fn help_lines_within(width: usize) -> Vec<String> {
        Self::help_blocks_within(width).into_iter().flatten().collect()
    }

    /// [`App::help_lines_within`], each entry's lines apart.
    fn help_blocks_within(width: usize) -> Vec<Vec<String>> {
        let wrap = |text: &str, first: &str, rest: &str| -> Vec<String> {
            let options = textwrap::Options::new(width.max(first.len() + 8))
                .initial_indent(first)
                .subsequent_indent(rest)
                .word_splitter(textwrap::WordSplitter::NoHyphenation);
            textwrap::wrap(text, options).into_iter().map(|l| l.into_owned()).collect()
        };
        let mut blocks = Vec::new();
        for (keys, help) in Self::help_entries() {
            let mut lines = Vec::new();
            match help {
                None => lines.extend(wrap(&keys, "", "  ")),
                Some(help) if width >= 40 => {
                    let first = format!("  {keys:<18} ");
                    let rest = " ".repeat(21);
                    if first.len() > 21 {
                        // (keys longer than their column: the description below)
                        lines.push(first.trim_end().to_string());
                        lines.extend(wrap(help, &rest, &rest));
                    } else {
                        lines.extend(wrap(help, &first, &rest));
                    }
                }
                Some(help) => {
                    lines.push(format!("  {keys}"));
                    lines.extend(wrap(help, "      ", "      "));
                }
            }
            blocks.push(lines);
        }
        blocks
    }

    /// Scrolls the help from where the last draw showed it to the line
    /// `to(line)` of the text as that draw wrapped it, within its end.
    pub(crate) fn scroll_help(&mut self, to: impl Fn(usize) -> usize) {
        if let Mode::Help { top } = &mut self.mode {
            let blocks = Self::help_blocks_within(self.help_width.get());
            let end = usize::from(self.help_max_scroll.get());
            *top = help_top_at(&blocks, to(help_line_of(&blocks, *top).min(end)).min(end));
        }
    }

    fn draw_help(&self, area: Rect, top: HelpTop, buf: &mut Buffer) {
        // The whole width of a narrow canvas (no marker shows half beside
        // it), at most 92 columns of a wide one.
        let width = area.width.min(92);
        let text_width = usize::from(width.saturating_sub(2));
        let blocks = Self::help_blocks_within(text_width);
        let scroll = u16::try_from(help_line_of(&blocks, top)).unwrap_or(u16::MAX);
        let lines: Vec<String> = blocks.into_iter().flatten().collect();
        let height = area.height.min(lines.len() as u16 + 2);
        if width < 4 || height < 3 {
            return;
        }
        let x = area.x + (area.width - width) / 2;
        let box_area = Rect::new(x, area.y, width, height);
        let visible = height - 2;
        let max_scroll = (lines.len() as u16).saturating_sub(visible);
        // (the width and the end j stops at, of the same draw)
        self.help_max_scroll.set(max_scroll);
        self.help_width.set(text_width);
        let scroll = scroll.min(max_scroll);
        let titles: [&str; 7] = if max_scroll > 0 {
            [
                " help: j/k scroll, Space/PgDn/PgUp a page, g/G the ends; ?, q, Esc or Enter close ",
                " help: j/k scroll, Space a page; ?, q, Esc or Enter close ",
                " help: j/k scroll; ?, q, Esc or Enter close ",
                " help: j/k scroll; ?, q or Esc close ",
                " help: j/k scroll, q close ",
                " help: j/k, q ",
                " help ",
            ]
        } else {
            // (as many as above)
            let all = " help: ?, q, Esc or Enter close ";
            [all, all, all, " help: ?, q or Esc close ", " help: q close ", " help: q ", " help "]
        };
        let title = fit(usize::from(width.saturating_sub(2)), titles.map(String::from));
        Clear.render(box_area, buf);
        let text: Vec<Line> = lines.into_iter().skip(scroll as usize).map(Line::from).collect();
        Paragraph::new(text).block(Block::bordered().title(title)).render(box_area, buf);
    }
}

/// The line of the help text (its entries' lines, `blocks`, one after
/// another) that `top` names: within its entry, which a narrower wrap may
/// have made shorter.
fn help_line_of(blocks: &[Vec<String>], top: HelpTop) -> usize {
    let before: usize = blocks.iter().take(top.entry).map(Vec::len).sum();
    let within = blocks.get(top.entry).map_or(0, |b| top.row.min(b.len().saturating_sub(1)));
    before + within
}

/// The entry and line within it of line `line` of the help text (the last
/// line past its end).
fn help_top_at(blocks: &[Vec<String>], line: usize) -> HelpTop {
    let mut left = line;
    for (entry, block) in blocks.iter().enumerate() {
        if left < block.len() {
            return HelpTop { entry, row: left };
        }
        left -= block.len();
    }
    let entry = blocks.len().saturating_sub(1);
    HelpTop { entry, row: blocks.last().map_or(0, |b| b.len().saturating_sub(1)) }
}

/// The first of `variants` (longest first) that fits in `width` columns,
/// else the last.
fn fit<const N: usize>(width: usize, variants: [String; N]) -> String {
    first_that_fits(variants, |v| v.chars().count() <= width)
}

/// The first of `variants` that `fits` accepts, else the last.
fn first_that_fits<const N: usize>(variants: [String; N], fits: impl Fn(&str) -> bool) -> String {
    let mut variants = variants.into_iter().peekable();
    while let Some(v) = variants.next() {
        if variants.peek().is_none() || fits(&v) {
            return v;
        }
    }
    String::new()
}

/// The command line on one row of `width` columns: `:`, the text, and the
/// cursor, a `█` at the end or the character under it in reverse video
/// (no colour needed). Where it does not fit (a long path used to wrap and
/// lose its tail), the cursor stays in sight: the line's end is shown if
/// the cursor is near it, else its start if the cursor is near that, else
/// the stretch around the cursor, a `…` where text is cut.
fn command_line(line: &LineEdit, width: usize) -> Line<'static> {
    let columns = |t: &str| Span::raw(t).width();
    let (before, after) = line.split();
    // (the character under the cursor as the user sees it: a letter with
    // its combining accents)
    let under = unicode_segmentation::UnicodeSegmentation::graphemes(after, true).next();
    let cursor = under.map_or("█".to_string(), String::from);
    let (head, tail) = (format!(":{before}"), &after[under.map_or(0, str::len)..]);
    let (wh, wc, wt) = (columns(&head), columns(&cursor), columns(tail));
    let room = width.saturating_sub(wc);
    let (head, tail) = if room == 0 {
        (String::new(), String::new())
    } else if wh + wc + wt <= width {
        (head, tail.to_string())
    } else if wt < room {
        (format!("…{}", suffix_within(&head, room - wt - 1)), tail.to_string())
    } else if wh < room {
        let left = room - wh;
        (head, format!("{}…", prefix_within(tail, left.saturating_sub(1))))
    } else {
        // (a third of the room before the cursor, the rest after it)
        let keep = room.saturating_sub(2) / 3;
        let after = room.saturating_sub(keep + 2);
        (format!("…{}", suffix_within(&head, keep)), format!("{}…", prefix_within(tail, after)))
    };
    let cursor = if under.is_some() { Span::styled(cursor, Style::default().add_modifier(Modifier::REVERSED)) } else { Span::raw(cursor) };
    Line::from(vec![Span::raw(head), cursor, Span::raw(tail)])
}

/// The longest end of `text` at most `width` columns wide.
fn suffix_within(text: &str, width: usize) -> &str {
    let (mut start, mut used) = (text.len(), 0);
    for (i, c) in text.char_indices().rev() {
        let w = Span::raw(&text[i..i + c.len_utf8()]).width();
        if used + w > width {
            break;
        }
        (start, used) = (i, used + w);
    }
    &text[start..]
}

/// The longest start of `text` at most `width` columns wide.
fn prefix_within(text: &str, width: usize) -> &str {
    let (mut end, mut used) = (0, 0);
    for (i, c) in text.char_indices() {
        let w = Span::raw(&text[i..i + c.len_utf8()]).width();
        if used + w > width {
            break;
        }
        (end, used) = (i + c.len_utf8(), used + w);
    }
    &text[..end]
}

/// A float rounded to `digits` decimals for display, without "-0".
fn round(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') { s[1..].to_string() } else { s }
}

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        self.screen.set(Some(area));
        if self.too_small() {
            self.canvas_area.set(Rect::default());
            // (the longest that fits, wrapped: the size needed is kept)
            let then = if self.is_dirty() { "enlarge it (unsaved changes)" } else { "q quits" };
            let short = if self.is_dirty() { "unsaved" } else { "q quits" };
            let variants = [
                format!("terminal too small ({}x{}): needs {MIN_WIDTH}x{MIN_HEIGHT}; {then}", area.width, area.height),
                format!("too small: needs {MIN_WIDTH}x{MIN_HEIGHT}; {short}"),
                format!("needs {MIN_WIDTH}x{MIN_HEIGHT}; {short}"),
                format!("needs {MIN_WIDTH}x{MIN_HEIGHT}"),
                format!("{MIN_WIDTH}x{MIN_HEIGHT}"),
            ];
            let width = usize::from(area.width).max(1);
            let rows = |t: &str| textwrap::wrap(t, textwrap::Options::new(width).word_splitter(textwrap::WordSplitter::NoHyphenation)).len();
            let text = first_that_fits(variants, |t| rows(t) <= usize::from(area.height));
            Paragraph::new(text).wrap(Wrap { trim: true }).render(area, buf);
            return;
        }
        // A long message wraps onto up to three rows, taken from the canvas.
        let bottom = self.bottom_line(usize::from(area.width));
        let rows = (bottom.width() as u16).div_ceil(area.width).clamp(1, 3);
        let status_rows = STATUS_ROWS - 1 + rows;
        let canvas = Rect::new(area.x, area.y, area.width, area.height - status_rows);
        self.canvas_area.set(canvas);
        if let Some(vp) = Viewport::new(canvas, &self.view) {
            let closed = self.problem.curve.is_closed();
            let rest = Polyline {
                viewport: &vp,
                coords: Coords::Points(self.problem.curve.points()),
                closed,
                color: if self.monochrome { Color::Reset } else { Color::DarkGray },
            };
            let curve = Polyline {
                viewport: &vp,
                coords: Coords::Strided(self.state.as_slice()),
                closed,
                color: if self.monochrome { Color::Reset } else { Color::Cyan },
            };
            let (ghost, monochrome) = (self.ghost, self.monochrome);
            Canvas::default()
                .marker(Marker::Braille)
                .x_bounds(vp.x_bounds())
                .y_bounds(vp.y_bounds())
                .paint(|ctx| {
                    if ghost && monochrome {
                        ctx.draw(&Dotted { line: rest, every: 3.0 });
                        ctx.layer();
                    } else if ghost {
                        ctx.draw(&rest);
                        ctx.layer();
                    }
                    ctx.draw(&curve);
                })
                .render(canvas, buf);
            if let Some(image) = self.image.as_ref().filter(|i| i.visible) {
                image.draw(&self.state, &vp, self.monochrome, buf);
            }
            self.draw_markers(&vp, buf);
        }
        let row = |i: u16, n: u16| Rect::new(area.x, area.y + area.height - status_rows + i, area.width, n);
        let dim = self.style(Color::Gray);
        let width = usize::from(area.width);
        Paragraph::new(self.vertex_status_within(width)).style(dim).render(row(0, 1), buf);
        Paragraph::new(self.solve_status_within(width)).style(dim).render(row(1, 1), buf);
        Paragraph::new(bottom).wrap(Wrap { trim: false }).render(row(2, rows), buf);
        if let Mode::Help { top } = self.mode {
            self.draw_help(canvas, top, buf);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::line_edit::Edit;
    use super::*;

    #[test]
    fn clipping() {
        let r = (-0.5, 9.5);
        assert_eq!(clip((1.0, 1.0), (2.0, 2.0), r, r), Some(((1.0, 1.0), (2.0, 2.0))));
        assert_eq!(clip((-5.0, 1.0), (-1.0, 1.0), r, r), None);
        let ((x0, _), (x1, _)) = clip((-10.0, 5.0), (20.0, 5.0), r, r).unwrap();
        assert_eq!((x0, x1), (-0.5, 9.5));
        assert_eq!(clip((f64::NAN, 0.0), (1.0, 1.0), r, r), None);
    }

    /// A command line typed as `typed`, the cursor moved `left` characters
    /// back, as shown in `width` columns (and the columns it takes).
    fn shown(typed: &str, left: usize, width: usize) -> (String, usize) {
        let mut line = LineEdit::with_text(typed);
        for _ in 0..left {
            line.apply(Edit::Left, &[]);
        }
        let shown = command_line(&line, width);
        (shown.spans.iter().map(|s| s.content.as_ref()).collect(), shown.width())
    }

    #[test]
    fn the_command_line_keeps_its_cursor_in_the_width() {
        assert_eq!(shown("w a", 0, 10), (":w a█".into(), 5));
        assert_eq!(shown("w abcdef", 0, 6), ("…cdef█".into(), 6), "the end, where typing goes");
        assert_eq!(shown("w abc", 0, 1), ("█".into(), 1), "the cursor alone");
        assert_eq!(shown("w 漢字", 0, 4), ("…字█".into(), 4), "wide glyphs by their columns");
        let long = format!("w {}", "x".repeat(4096));
        assert_eq!(shown(&long, 0, 80).1, 80);
        // the cursor inside: near the end, the start, or in the middle
        assert_eq!(shown("w abcdefgh", 2, 8), ("…bcdefgh".into(), 8), "near the end: the end");
        assert_eq!(shown("w abcdefgh", 9, 8), (":w abcd…".into(), 8), "near the start: the start");
        let middle = format!("w {}Y{}", "x".repeat(20), "z".repeat(20));
        assert_eq!(shown(&middle, 21, 12), ("…xxxYzzzzzz…".into(), 12), "else around the cursor");
        assert_eq!(shown("w abcdefgh", 2, 1), ("g".into(), 1), "the cursor alone");
        // a letter and its combining accent under the cursor together
        let mut line = LineEdit::with_text("w e\u{301}x");
        line.apply(Edit::Left, &[]);
        line.apply(Edit::Left, &[]);
        let spans = command_line(&line, 20).spans;
        assert_eq!(spans[1].content, "e\u{301}");
        assert_eq!(spans[2].content, "x");
    }

    #[test]
    fn rounding_never_shows_minus_zero() {
        assert_eq!(round(-0.0001, 3), "0.000");
        assert_eq!(round(-1.5, 1), "-1.5");
    }

    #[test]
    fn pin_glyphs_are_distinct() {
        let mut seen = std::collections::HashSet::new();
        for x in [false, true] {
            for y in [false, true] {
                for t in [false, true] {
                    if let Some(g) = pin_glyph(x, y, t) {
                        assert!(seen.insert(g));
                        assert!(LEGEND.iter().any(|(k, _)| *k == g), "{g} is not in the legend");
                    }
                }
            }
        }
        assert_eq!(seen.len(), 7);
    }
}
