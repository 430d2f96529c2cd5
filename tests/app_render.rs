//! Render tests of the editor on ratatui's TestBackend, at a fixed size,
//! with insta snapshots of the glyphs (no styles: markers must show without
//! colour).

use crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers};
use flexcurve::app::{self, App};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;

/// The buffer as text: one line per row, glyphs only, trailing spaces cut.
fn text(buf: &Buffer) -> String {
    let area = buf.area;
    let mut out = String::new();
    for y in area.top()..area.bottom() {
        let mut line = String::new();
        for x in area.left()..area.right() {
            line.push_str(buf[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn key(c: char) -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
}

fn keys(s: &str) -> Vec<Event> {
    s.chars().map(key).collect()
}

/// Runs the real loop on `events` at `w x h` and returns the final screen.
fn screen(app: &mut App, w: u16, h: u16, events: Vec<Event>) -> String {
    let mut terminal = Terminal::new(TestBackend::new(w, h)).unwrap();
    let mut last = String::new();
    app::run(&mut terminal, app, &mut events.into_iter(), &mut |_, buf| last = text(buf)).unwrap();
    last
}

fn default_app() -> App {
    App::new(app::default_scene(), None).unwrap()
}

#[test]
fn default_scene() {
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, vec![]));
}

#[test]
fn a_selection() {
    // 12G selects vertex 12: brackets around an @ in the middle of the curve.
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, keys("12G")));
}

#[test]
fn pins_of_each_kind() {
    // Bend the tip up 8 cells (a prescribed position: '+'), then pin vertex 8 x only
    // ('|'), 16 y only ('-'), 24 rotation ('o'), 30 clamp ('#'), 34 x and
    // rotation ('I'), 20 y and rotation ('='); vertex 0 is clamped already.
    let script = "8k8Gx16Gy24Gt30Gc34Gxt20Gyt";
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, keys(script)));
}

#[test]
fn help_overlay() {
    insta::assert_snapshot!(screen(&mut default_app(), 100, 60, keys("?")));
}

#[test]
fn help_overlay_scrolled_on_a_small_screen() {
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, keys("?jjjjj")));
}

/// On a narrow terminal the help fills the canvas's width (no vertex
/// marker shows half beside it) and puts each description under its keys,
/// wrapped, instead of cutting it off at the border.
#[test]
fn help_overlay_on_a_narrow_screen() {
    insta::assert_snapshot!(screen(&mut default_app(), 36, 14, keys("?j")));
}

/// Scrolling the help stops at its end: one `k` after scrolling past it
/// moves back at once.
#[test]
fn help_scrolling_stops_at_the_end() {
    let past = format!("?{}", "j".repeat(200));
    let at_end = screen(&mut default_app(), 80, 24, keys(&past));
    let back = screen(&mut default_app(), 80, 24, keys(&format!("{past}k")));
    assert_ne!(at_end, back, "k moves the help back up after j went past its end");
    assert!(at_end.contains("a moment is applied here"), "the end shows the legend's last line:\n{at_end}");
}

/// The help scrolls from where it shows after the terminal grew (a scroll
/// past the end of a small screen's help is no debt to pay back), by a
/// page with PageDown, to its ends with G and g.
#[test]
fn help_scrolls_from_what_shows_after_a_resize_and_by_pages() {
    let page = |events: Vec<Event>| screen(&mut default_app(), 80, 24, events);
    let mut grown = keys("?");
    grown.extend([Event::Resize(30, 6)]);
    grown.extend(keys(&"j".repeat(300)));
    grown.push(Event::Resize(80, 24));
    let at_end = page(grown.clone());
    grown.extend(keys("k"));
    assert_ne!(page(grown), at_end, "one k after growing moves the help");
    assert_eq!(page(keys("?G")), page(keys(&format!("?{}", "j".repeat(300)))), "G goes to the end");
    assert_eq!(page(keys("?Gg")), page(keys("?")), "g goes back to the top");
    let pd = Event::Key(KeyEvent::new(KeyCode::PageDown, KeyModifiers::NONE));
    assert_eq!(page(vec![key('?'), pd]), page(keys(&format!("?{}", "j".repeat(10)))), "PageDown scrolls ten lines");
}

/// The first line inside the help's box on a screen.
fn help_top_line(screen: &str) -> String {
    let lines: Vec<&str> = screen.lines().collect();
    let title = lines.iter().position(|l| l.contains(" help")).expect("the help shows");
    lines[title + 1].split('│').nth(1).expect("a line inside the box").to_string()
}

/// A resize keeps what the help shows at its top: the entry there at 100
/// columns (keys beside their descriptions) is at the top at 40 (its
/// description wrapped under its keys), and back.
#[test]
fn a_resize_keeps_the_help_entry_at_the_top() {
    let mut events = keys(&format!("?{}", "j".repeat(12)));
    let wide = help_top_line(&screen(&mut default_app(), 100, 30, events.clone()));
    let entry_keys = wide.get(2..20).expect("keys in their column").trim().to_string();
    assert!(!entry_keys.is_empty(), "{wide:?}");
    events.push(Event::Resize(40, 12));
    let narrow = help_top_line(&screen(&mut default_app(), 100, 30, events.clone()));
    assert_eq!(narrow.trim(), entry_keys, "at 40 columns the top shows {narrow:?}, not the entry of {wide:?}");
    events.push(Event::Resize(100, 30));
    assert_eq!(help_top_line(&screen(&mut default_app(), 100, 30, events)), wide);
}

/// The help's lines fit every width and say everything the one-line form
/// says, word for word, in order.
#[test]
fn help_lines_wrap_to_the_width_and_lose_no_word() {
    let words = |lines: &[String]| lines.iter().flat_map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>()).collect::<Vec<_>>();
    let full = flexcurve::app::App::help_lines();
    for width in [28, 34, 39, 40, 58, 78, 90] {
        let lines = flexcurve::app::App::help_lines_within(width);
        for l in &lines {
            assert!(l.chars().count() <= width, "width {width}: {l:?}");
        }
        assert_eq!(words(&lines), words(&full), "width {width}");
    }
}

#[test]
fn a_failed_solve_says_so() {
    // Release vertex 0: nothing holds the curve, so a moment has no
    // equilibrium; the message says so and the curve stays put.
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, keys("gdGm")));
}

#[test]
fn a_too_small_terminal() {
    insta::assert_snapshot!("20x5", screen(&mut default_app(), 20, 5, keys("kkk")));
    insta::assert_snapshot!("1x1", screen(&mut default_app(), 1, 1, keys("kkk")));
    // The longest text that fits: the size needed always shows (at 12x3 it
    // was cut to "terminal too / small / (12x3):").
    for (w, h) in [(12, 3), (10, 2), (29, 5), (40, 2)] {
        let shown = screen(&mut default_app(), w, h, vec![]);
        assert!(shown.replace('\n', " ").contains("needs 30x6"), "{w}x{h}: {shown}");
    }
}

#[test]
fn a_resize_redraws_at_the_new_size() {
    let events = vec![key('k'), Event::Resize(50, 12), key('k')];
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, events));
}

#[test]
fn rest_ghost_and_command_line() {
    insta::assert_snapshot!(screen(&mut default_app(), 80, 24, keys("3Kv:w")));
}

/// Without colour the ghost of the rest shape is dotted, so that it is told
/// from the curve (both were solid braille in the terminal's colour); `v`
/// says what it did.
#[test]
fn without_colour_the_ghost_is_dotted() {
    let mut a = default_app();
    a.set_monochrome(true);
    let shown = screen(&mut a, 80, 24, keys("3Kv"));
    assert!(shown.contains("rest shape shown, dotted"), "{shown}");
    // the rest shape's row (the straight rod, from the clamp `#`): gaps between its dots
    let row = shown.lines().find(|l| l.trim_start().starts_with('#')).unwrap_or_else(|| panic!("{shown}"));
    let drawn: Vec<char> = row.trim_start().chars().skip(1).take(40).collect();
    assert!(drawn.iter().filter(|&&c| c == ' ').count() >= 8, "dotted: {row:?}");
    let mut colour = default_app();
    let solid = screen(&mut colour, 80, 24, keys("3Kv"));
    let row = solid.lines().find(|l| l.trim_start().starts_with('#')).unwrap();
    assert!(!row.trim_start().chars().skip(1).take(40).any(|c| c == ' '), "solid in colour: {row:?}");
}

/// A command line wider than the screen keeps to its row and shows its
/// end, where typing goes, behind a `…` (it used to wrap at the space and
/// lose its tail, cursor and all).
#[test]
fn a_long_command_line_scrolls_to_its_end() {
    let long = ":w /tmp/a_very_long_file_name_here_and_more_and_more.json";
    let shown = screen(&mut default_app(), 30, 8, keys(long));
    let last = shown.lines().last().unwrap();
    let tail = last.strip_prefix('…').unwrap_or_else(|| panic!("{shown}"));
    assert!(tail.chars().count() == 29 && format!("{long}█").ends_with(tail), "{shown}");
    assert!(!shown.contains("/tmp/a_very"), "one row: {shown}");
    let short = screen(&mut default_app(), 30, 8, keys(":w a.json"));
    assert_eq!(short.lines().last().unwrap(), ":w a.json█");
    // exactly the width fits whole; one column more is cut
    let fits = screen(&mut default_app(), 30, 8, keys(":w 01234567890123456789012345"));
    assert_eq!(fits.lines().last().unwrap(), ":w 01234567890123456789012345█");
    let over = screen(&mut default_app(), 30, 8, keys(":w 012345678901234567890123456"));
    assert_eq!(over.lines().last().unwrap(), "… 012345678901234567890123456█");
}

/// The cursor moved into the command line shows as the character under
/// it in reverse video (no colour), the text after it beside it; on a line
/// wider than the screen the cursor stays in sight and the text past it is
/// cut behind a `…`.
#[test]
fn the_command_line_cursor_shows_inside_the_line() {
    let left = |n: usize| vec![Event::Key(KeyEvent::new(KeyCode::Left, KeyModifiers::NONE)); n];
    let mut events = keys(":w out.json");
    events.extend(left(5));
    let mut terminal = Terminal::new(TestBackend::new(30, 8)).unwrap();
    let mut last: Option<Buffer> = None;
    app::run(&mut terminal, &mut default_app(), &mut events.into_iter(), &mut |_, buf| last = Some(buf.clone())).unwrap();
    let buf = last.unwrap();
    assert_eq!(text(&buf).lines().last().unwrap().trim_end(), ":w out.json");
    let row = buf.area.height - 1;
    let reversed: Vec<u16> = (0..30).filter(|&x| buf[(x, row)].modifier.contains(ratatui::style::Modifier::REVERSED)).collect();
    assert_eq!(reversed, [6], "the cursor on the '.'");
    assert_eq!(buf[(6, row)].symbol(), ".");
    // a long line, the cursor near its start: the start shown, the rest cut
    let long = ":w /tmp/a_very_long_file_name_here_and_more_and_more.json";
    let mut events = keys(long);
    events.push(Event::Key(KeyEvent::new(KeyCode::Home, KeyModifiers::NONE)));
    events.extend(vec![Event::Key(KeyEvent::new(KeyCode::Right, KeyModifiers::NONE)); 3]);
    let shown = screen(&mut default_app(), 30, 8, events);
    let last = shown.lines().last().unwrap();
    assert!(last.starts_with(":w /tmp/a_very") && last.ends_with('…') && last.chars().count() == 30, "{shown}");
    // the cursor far into it: scrolled so that it is in sight
    let mut events = keys(long);
    events.extend(left(10));
    let shown = screen(&mut default_app(), 30, 8, events);
    let last = shown.lines().last().unwrap();
    assert!(last.starts_with('…') && last.ends_with("and_more.json") && last.chars().count() == 30, "{shown}");
}

/// Counts what reaches the terminal: bytes, writes and flushes.
#[derive(Clone, Default)]
struct Meter(std::rc::Rc<std::cell::Cell<(usize, usize, usize)>>);

impl std::io::Write for Meter {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let (bytes, writes, flushes) = self.0.get();
        self.0.set((bytes + b.len(), writes + 1, flushes));
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let (bytes, writes, flushes) = self.0.get();
        self.0.set((bytes, writes, flushes + 1));
        Ok(())
    }
}

#[test]
fn a_small_move_writes_a_few_hundred_bytes_in_one_write() {
    use ratatui::backend::CrosstermBackend;
    use ratatui::layout::Rect;
    use ratatui::{TerminalOptions, Viewport};
    let meter = Meter::default();
    // The editor's own arrangement: a BufWriter, flushed by ratatui per frame.
    let backend = CrosstermBackend::new(std::io::BufWriter::with_capacity(8192, meter.clone()));
    let options = TerminalOptions { viewport: Viewport::Fixed(Rect::new(0, 0, 80, 24)) };
    let mut terminal = Terminal::with_options(backend, options).unwrap();
    let mut a = default_app();
    terminal.draw(|f| f.render_widget(&a, f.area())).unwrap();
    let first = meter.0.get();
    a.handle_event(&key('k'));
    terminal.draw(|f| f.render_widget(&a, f.area())).unwrap();
    let (bytes, writes, flushes) = meter.0.get();
    let (bytes, writes, flushes) = (bytes - first.0, writes - first.1, flushes - first.2);
    assert!(bytes < 1000, "a one-cell move wrote {bytes} bytes");
    assert!(bytes > 20, "and it did write the change ({bytes} bytes)");
    assert_eq!(writes, 1, "the frame reaches the terminal in one write");
    assert!(flushes >= 1, "and is flushed");
}

/// A count typed past the cap says so where it shows (`99999` showed
/// `count 9999` without a word); one below it shows as typed.
#[test]
fn a_capped_count_says_it_is_the_most() {
    let capped = screen(&mut default_app(), 80, 24, keys("99999"));
    assert!(capped.contains("count 9999 (the most)"), "{capped}");
    let typed = screen(&mut default_app(), 80, 24, keys("123"));
    assert!(typed.contains("count 123 ") && !typed.contains("(the most)"), "{typed}");
}
