//! The key-script notation: parsing text into terminal events and named
//! snapshots, and formatting events back into text (for recording).
//!
//! Pure and headless: no terminal, no editor. A script is a list of
//! [`Step`]s, each either a crossterm [`Event`] (key presses, mouse events,
//! resizes) or a named screen snapshot.
//!
//! # Notation
//!
//! Keys, vim-style:
//! - a printable character is that key: `l`, `H` (an uppercase letter is
//!   reported with SHIFT, as a terminal does), `:`, `?`, digits. Counts are
//!   plain digit keys (`10l` is `1`, `0`, `l`); the editor's keymap reads them.
//! - `<Name>` is a named key, case-insensitive: `<Left>` `<Right>` `<Up>`
//!   `<Down>` `<Home>` `<End>` `<PageUp>` `<PageDown>` `<Tab>` `<CR>`
//!   (`<Enter>`, `<Return>`) `<Esc>` `<BS>` (`<Backspace>`) `<Del>` `<Insert>`
//!   `<Nul>` `<F1>`..`<F255>` `<Space>`, and `<lt>` `<gt>` `<Hash>` `<At>`
//!   for the characters `<`, `>`, `#`, `@` (`<gt>` is needed only with
//!   modifiers: `<S-gt>`); `<Char-N>` is the character with code N
//!   (decimal or `0x` hex).
//! - modifiers prefix a name or a character inside `<>`: `C-` (Ctrl), `S-`
//!   (Shift), `A-` or `M-` (Alt), `D-` (Super): `<C-r>`, `<S-Tab>`,
//!   `<S-Left>`, `<C-S-Up>`, `<A-x>`. With `C-` a letter is read as lowercase
//!   (`<C-R>` is `<C-r>`, as in vim); with `S-` it is uppercase (`<S-a>` is `A`).
//!   `<S-Tab>` is the BackTab key, as terminals report it.
//! - whitespace and line breaks between keys are ignored: a space key is
//!   `<Space>`, a tab key `<Tab>`, Enter `<CR>`.
//! - `#` starts a comment to the end of the line: the `#` key is `<Hash>`.
//!
//! Directives, for what keys cannot say, each on its own line whose first
//! non-blank character is `@` (the `@` key at the start of a line is written
//! `<At>`; elsewhere on a line `@` is a plain key, but the formatter always
//! writes `<At>`). A comment may follow a directive.
//! - `@mouse KIND COL ROW [BUTTON]`: a mouse event at terminal cell column
//!   COL, row ROW, both 0-based from the top-left corner of the terminal (the
//!   coordinates crossterm reports). KIND is `down`, `up`, `drag`, `move`,
//!   `scroll-up`, `scroll-down`, `scroll-left` or `scroll-right`, optionally
//!   prefixed by modifiers (`S-down`, `C-drag`); BUTTON, for `down`, `up` and
//!   `drag` only, is `left` (the default), `right` or `middle`.
//! - `@resize COLS ROWS`: the terminal is resized (1..=[`MAX_SIZE`] each).
//! - `@snapshot NAME`: record the screen at this point under NAME (letters,
//!   digits, `_`, `-` and `.`, at most 64 characters, unique in a script).
//! - `@cancel`: the solve started by the key or mouse event just before is
//!   cancelled, as an Esc or C-c pressed while it runs does in the editor
//!   (a recording writes it; the cancelling key itself is not a step).
//!
//! Errors carry the line and column (both 1-based, columns in characters)
//! and say what was expected: an unknown key name is never silently dropped.
//! A script has at most [`MAX_STEPS`] steps, of which at most
//! [`MAX_SNAPSHOTS`] snapshots.

use std::fmt::Write as _;

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyEventState, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};

/// At most this many steps (keys, mouse events, resizes, snapshots) in a script.
pub const MAX_STEPS: usize = 100_000;
/// At most this many `@snapshot` directives in a script.
pub const MAX_SNAPSHOTS: usize = 1_000;
/// Largest terminal side (columns or rows) accepted by `@resize`.
pub const MAX_SIZE: u16 = 1_000;
/// Longest snapshot name.
pub const MAX_NAME: usize = 64;

/// One step of a script.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    /// A terminal event: a key press, a mouse event or a resize.
    Event(Event),
    /// Record the screen as it is after the steps before, under this name.
    Snapshot(String),
    /// The solve that the event just before started was cancelled (Esc or
    /// C-c while it ran; the editor uses up that key, so it is not a key of
    /// the script). Playback cancels that solve, whatever its speed.
    Cancel,
}

/// Where a step starts in the script's text, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Pos {
    pub line: usize,
    pub column: usize,
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// A malformed script: where, and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct ScriptError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// A parsed key script: steps with the position each came from.
#[derive(Clone, Debug, Default)]
pub struct Script {
    steps: Vec<Step>,
    positions: Vec<Pos>,
}

impl Script {
    /// Parses the notation described in the module documentation.
    pub fn parse(text: &str) -> Result<Script, ScriptError> {
        Parser::default().parse(text)
    }

    /// A script from steps (positions unknown: reported as line 0).
    /// Snapshot names are not checked here; [`Script::parse`] checks them.
    pub fn from_steps(steps: Vec<Step>) -> Script {
        let positions = vec![Pos::default(); steps.len()];
        Script { steps, positions }
    }

    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// The position of step `i` in the text it was parsed from.
    pub fn position(&self, i: usize) -> Pos {
        self.positions.get(i).copied().unwrap_or_default()
    }

    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The script in canonical notation (what a recording writes).
    pub fn to_notation(&self) -> String {
        let mut out = String::new();
        let mut f = Formatter::new();
        for step in &self.steps {
            f.push(step, &mut out);
        }
        f.finish(&mut out);
        out
    }
}

impl std::str::FromStr for Script {
    type Err = ScriptError;
    fn from_str(s: &str) -> Result<Script, ScriptError> {
        Script::parse(s)
    }
}

// ---------------------------------------------------------------- parsing

#[derive(Default)]
struct Parser {
    script: Script,
    snapshots: std::collections::BTreeSet<String>,
}

fn err(line: usize, column: usize, message: impl Into<String>) -> ScriptError {
    ScriptError { line, column, message: message.into() }
}

const KEY_NAMES: &str = "Left, Right, Up, Down, Home, End, PageUp, PageDown, Tab, CR, Esc, BS, Del, Insert, \
                         Nul, F1..F255, Space, lt, gt, Hash, At, Char-N";

impl Parser {
    fn parse(mut self, text: &str) -> Result<Script, ScriptError> {
        for (i, raw) in text.split('\n').enumerate() {
            let line = raw.strip_suffix('\r').unwrap_or(raw);
            let chars: Vec<char> = line.chars().collect();
            let first = chars.iter().position(|c| !c.is_whitespace());
            match first {
                Some(j) if chars[j] == '@' => self.directive(i + 1, &chars, j)?,
                _ => self.keys(i + 1, &chars)?,
            }
        }
        Ok(self.script)
    }

    fn push(&mut self, pos: Pos, step: Step) -> Result<(), ScriptError> {
        if self.script.steps.len() >= MAX_STEPS {
            return Err(err(
                pos.line,
                pos.column,
                format!("the script is too long: at most {MAX_STEPS} steps (keys and directives); split it"),
            ));
        }
        self.script.steps.push(step);
        self.script.positions.push(pos);
        Ok(())
    }

    fn keys(&mut self, line: usize, chars: &[char]) -> Result<(), ScriptError> {
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            let pos = Pos { line, column: i + 1 };
            if c == '#' {
                break;
            } else if c.is_whitespace() {
                i += 1;
            } else if c == '<' {
                let Some(len) = chars[i + 1..].iter().position(|&c| c == '>') else {
                    return Err(err(
                        line,
                        i + 1,
                        "`<` without a closing `>` on this line: expected a key name such as <Esc>; \
                         write <lt> for the `<` key",
                    ));
                };
                let inner: String = chars[i + 1..i + 1 + len].iter().collect();
                let key = parse_key_name(&inner).map_err(|m| err(line, i + 1, m))?;
                self.push(pos, Step::Event(Event::Key(key)))?;
                i += len + 2;
            } else {
                self.push(pos, Step::Event(Event::Key(char_key(c, KeyModifiers::NONE))))?;
                i += 1;
            }
        }
        Ok(())
    }

    fn directive(&mut self, line: usize, chars: &[char], at: usize) -> Result<(), ScriptError> {
        // Tokens (with their 1-based columns) up to a comment.
        let mut tokens: Vec<(usize, String)> = Vec::new();
        let mut i = at + 1;
        while i < chars.len() {
            if chars[i] == '#' {
                break;
            }
            if chars[i].is_whitespace() {
                i += 1;
                continue;
            }
            let start = i;
            while i < chars.len() && !chars[i].is_whitespace() && chars[i] != '#' {
                i += 1;
            }
            tokens.push((start + 1, chars[start..i].iter().collect()));
        }
        let pos = Pos { line, column: at + 1 };
        let expected = "expected a directive: @mouse, @resize, @snapshot or @cancel (write <At> for the `@` key)";
        let Some((col, name)) = tokens.first().cloned() else {
            return Err(err(line, at + 1, format!("empty directive: {expected}")));
        };
        // `@` directly followed by the name; a space between is tolerated.
        let args = &tokens[1..];
        let end_col = chars.len() + 1;
        match name.as_str() {
            "mouse" => {
                let usage = "expected `@mouse KIND COL ROW [BUTTON]`, KIND one of down, up, drag, move, \
                             scroll-up, scroll-down, scroll-left, scroll-right";
                let Some((kcol, kind)) = args.first() else {
                    return Err(err(line, end_col, format!("missing mouse event kind: {usage}")));
                };
                let (mods, kind_name) = split_modifiers(kind).map_err(|m| err(line, *kcol, m))?;
                let column = number_arg(line, args.get(1), end_col, "column COL", u16::MAX)?;
                let row = number_arg(line, args.get(2), end_col, "row ROW", u16::MAX)?;
                let has_button = matches!(kind_name.to_ascii_lowercase().as_str(), "down" | "up" | "drag");
                let button = match args.get(3) {
                    None => MouseButton::Left,
                    Some((bcol, b)) if has_button => match b.to_ascii_lowercase().as_str() {
                        "left" => MouseButton::Left,
                        "right" => MouseButton::Right,
                        "middle" => MouseButton::Middle,
                        _ => {
                            return Err(err(
                                line,
                                *bcol,
                                format!("unknown mouse button `{b}`: expected left, right or middle"),
                            ));
                        }
                    },
                    Some((bcol, b)) => {
                        return Err(err(
                            line,
                            *bcol,
                            format!("unexpected `{b}`: `{kind_name}` takes no button, only COL ROW"),
                        ));
                    }
                };
                if let Some((xcol, x)) = args.get(4) {
                    return Err(err(line, *xcol, format!("unexpected `{x}` after the button: {usage}")));
                }
                let kind = match kind_name.to_ascii_lowercase().as_str() {
                    "down" => MouseEventKind::Down(button),
                    "up" => MouseEventKind::Up(button),
                    "drag" => MouseEventKind::Drag(button),
                    "move" => MouseEventKind::Moved,
                    "scroll-up" => MouseEventKind::ScrollUp,
                    "scroll-down" => MouseEventKind::ScrollDown,
                    "scroll-left" => MouseEventKind::ScrollLeft,
                    "scroll-right" => MouseEventKind::ScrollRight,
                    _ => return Err(err(line, *kcol, format!("unknown mouse event kind `{kind}`: {usage}"))),
                };
                self.push(pos, Step::Event(Event::Mouse(MouseEvent { kind, column, row, modifiers: mods })))
            }
            "resize" => {
                let cols = number_arg(line, args.first(), end_col, "COLS (1..=1000)", MAX_SIZE)?;
                let rows = number_arg(line, args.get(1), end_col, "ROWS (1..=1000)", MAX_SIZE)?;
                for (v, (c, _)) in [(cols, &args[0]), (rows, &args[1])] {
                    if v == 0 {
                        return Err(err(line, *c, "a terminal side must be at least 1"));
                    }
                }
                if let Some((xcol, x)) = args.get(2) {
                    return Err(err(line, *xcol, format!("unexpected `{x}`: expected `@resize COLS ROWS`")));
                }
                self.push(pos, Step::Event(Event::Resize(cols, rows)))
            }
            "snapshot" => {
                let Some((ncol, n)) = args.first() else {
                    return Err(err(line, end_col, "missing name: expected `@snapshot NAME`"));
                };
                check_name(n).map_err(|m| err(line, *ncol, m))?;
                if let Some((xcol, x)) = args.get(1) {
                    return Err(err(
                        line,
                        *xcol,
                        format!("unexpected `{x}`: a snapshot name is one word (letters, digits, _ - .)"),
                    ));
                }
                if self.snapshots.len() >= MAX_SNAPSHOTS {
                    return Err(err(line, at + 1, format!("too many snapshots: at most {MAX_SNAPSHOTS}")));
                }
                if !self.snapshots.insert(n.clone()) {
                    return Err(err(line, *ncol, format!("snapshot name `{n}` is used twice in this script")));
                }
                self.push(pos, Step::Snapshot(n.clone()))
            }
            "cancel" => {
                if let Some((xcol, x)) = args.first() {
                    return Err(err(line, *xcol, format!("unexpected `{x}`: `@cancel` takes nothing")));
                }
                if !matches!(self.script.steps.last(), Some(Step::Event(_))) {
                    return Err(err(
                        line,
                        col,
                        "`@cancel` must follow the key or mouse event whose solve it cancels",
                    ));
                }
                self.push(pos, Step::Cancel)
            }
            _ => Err(err(line, col, format!("unknown directive `@{name}`: {expected}"))),
        }
    }
}

fn number_arg(
    line: usize,
    tok: Option<&(usize, String)>,
    end_col: usize,
    what: &str,
    max: u16,
) -> Result<u16, ScriptError> {
    let Some((col, t)) = tok else {
        return Err(err(line, end_col, format!("missing {what}")));
    };
    match t.parse::<u32>() {
        Ok(v) if v <= max as u32 => Ok(v as u16),
        Ok(_) => Err(err(line, *col, format!("{what} is too large: at most {max}"))),
        Err(_) => Err(err(line, *col, format!("expected {what}, a whole number, found `{t}`"))),
    }
}

/// Checks a snapshot name: 1..=64 of letters, digits, `_`, `-`, `.`.
pub fn check_name(n: &str) -> Result<(), String> {
    if n.is_empty() || n.chars().count() > MAX_NAME {
        return Err(format!("a snapshot name has 1 to {MAX_NAME} characters"));
    }
    if let Some(c) = n.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))) {
        return Err(format!("`{c}` in snapshot name `{n}`: expected letters, digits, `_`, `-` or `.`"));
    }
    Ok(())
}

/// Splits `C-S-name` into modifiers and `name`. A trailing `-` is a name
/// (`<C-->` is Ctrl and the `-` key).
fn split_modifiers(s: &str) -> Result<(KeyModifiers, &str), String> {
    let mut mods = KeyModifiers::NONE;
    let mut rest = s;
    loop {
        let mut it = rest.chars();
        let (Some(m), Some('-')) = (it.next(), it.next()) else { break };
        if it.next().is_none() {
            break; // `X-` with nothing after: the name is `X-`
        }
        let flag = match m.to_ascii_uppercase() {
            'C' => KeyModifiers::CONTROL,
            'S' => KeyModifiers::SHIFT,
            'A' | 'M' => KeyModifiers::ALT,
            'D' => KeyModifiers::SUPER,
            _ => break,
        };
        if mods.contains(flag) {
            return Err(format!("modifier `{m}-` given twice in `{s}`"));
        }
        mods |= flag;
        rest = &rest[m.len_utf8() + 1..];
    }
    Ok((mods, rest))
}

/// A character key with modifiers, normalised as a terminal reports it.
fn char_key(c: char, mods: KeyModifiers) -> KeyEvent {
    normalize_key(KeyEvent::new(KeyCode::Char(c), mods))
}

/// Parses the inside of `<...>`.
fn parse_key_name(inner: &str) -> Result<KeyEvent, String> {
    if inner.is_empty() {
        return Err("empty `<>`: expected a key name such as <Esc>; write <lt> for the `<` key".into());
    }
    let (mut mods, name) = split_modifiers(inner)?;
    let mut chars = name.chars();
    if let (Some(c), None) = (chars.next(), chars.clone().next()) {
        let c = if c.is_ascii_alphabetic() && mods.contains(KeyModifiers::SHIFT) {
            c.to_ascii_uppercase()
        } else if c.is_ascii_alphabetic() && mods.contains(KeyModifiers::CONTROL) {
            c.to_ascii_lowercase()
        } else {
            c
        };
        return Ok(char_key(c, mods));
    }
    let lower = name.to_ascii_lowercase();
    let code = match lower.as_str() {
        "left" => KeyCode::Left,
        "right" => KeyCode::Right,
        "up" => KeyCode::Up,
        "down" => KeyCode::Down,
        "home" => KeyCode::Home,
        "end" => KeyCode::End,
        "pageup" => KeyCode::PageUp,
        "pagedown" => KeyCode::PageDown,
        "tab" if mods.contains(KeyModifiers::SHIFT) => KeyCode::BackTab,
        "tab" => KeyCode::Tab,
        "cr" | "enter" | "return" => KeyCode::Enter,
        "esc" => KeyCode::Esc,
        "bs" | "backspace" => KeyCode::Backspace,
        "del" | "delete" => KeyCode::Delete,
        "insert" | "ins" => KeyCode::Insert,
        "nul" => KeyCode::Null,
        "space" => KeyCode::Char(' '),
        "lt" => KeyCode::Char('<'),
        "gt" => KeyCode::Char('>'),
        "hash" => KeyCode::Char('#'),
        "at" => KeyCode::Char('@'),
        _ => {
            if let Some(n) = lower.strip_prefix('f').filter(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
            {
                match n.parse::<u8>() {
                    Ok(n) if n >= 1 => KeyCode::F(n),
                    _ => return Err(format!("no function key <{name}>: expected <F1> to <F255>")),
                }
            } else if let Some(n) = lower.strip_prefix("char-") {
                let v = match n.strip_prefix("0x") {
                    Some(h) => u32::from_str_radix(h, 16),
                    None => n.parse::<u32>(),
                };
                match v.ok().and_then(char::from_u32) {
                    Some(c) => KeyCode::Char(c),
                    None => {
                        return Err(format!(
                            "bad character code in <{name}>: expected <Char-N>, N a Unicode scalar value \
                             in decimal or 0x hex"
                        ));
                    }
                }
            } else {
                return Err(format!("unknown key name <{inner}>: expected a character or one of {KEY_NAMES}"));
            }
        }
    };
    if code == KeyCode::BackTab {
        mods |= KeyModifiers::SHIFT;
    }
    Ok(normalize_key(KeyEvent::new(code, mods)))
}

/// The form in which a terminal reports a key, and in which a script
/// replays it: a press, no state flags, SHIFT present exactly on uppercase
/// characters (an ASCII lowercase letter with SHIFT becomes uppercase, as in
/// crossterm's own key comparison), BackTab with SHIFT, Shift-Tab as BackTab.
pub fn normalize_key(mut k: KeyEvent) -> KeyEvent {
    k.kind = KeyEventKind::Press;
    k.state = KeyEventState::NONE;
    match k.code {
        KeyCode::Char(c) if c.is_ascii_lowercase() && k.modifiers.contains(KeyModifiers::SHIFT) => {
            k.code = KeyCode::Char(c.to_ascii_uppercase())
        }
        KeyCode::Char(c) if c.is_uppercase() => k.modifiers |= KeyModifiers::SHIFT,
        KeyCode::Tab if k.modifiers.contains(KeyModifiers::SHIFT) => k.code = KeyCode::BackTab,
        KeyCode::BackTab => k.modifiers |= KeyModifiers::SHIFT,
        _ => {}
    }
    k
}

/// An event in the form playback would replay it (keys normalised with
/// [`normalize_key`]; other events unchanged).
pub fn normalize(e: &Event) -> Event {
    match e {
        Event::Key(k) => Event::Key(normalize_key(*k)),
        other => other.clone(),
    }
}

// ---------------------------------------------------------------- formatting

/// The notation of one step, or why it cannot be written (an event the
/// notation has no name for: a media key, a key release, a focus change...).
pub fn format_step(step: &Step) -> Result<String, String> {
    match step {
        Step::Snapshot(name) => Ok(format!("@snapshot {name}")),
        Step::Cancel => Ok("@cancel".into()),
        Step::Event(e) => format_event(e),
    }
}

/// The notation of one event (see [`format_step`]).
pub fn format_event(e: &Event) -> Result<String, String> {
    match e {
        Event::Key(k) => format_key(k),
        Event::Mouse(m) => format_mouse(m),
        Event::Resize(c, r) if (1..=MAX_SIZE).contains(c) && (1..=MAX_SIZE).contains(r) => {
            Ok(format!("@resize {c} {r}"))
        }
        Event::Resize(c, r) => Err(format!("a terminal of {c}x{r} cells is outside 1..={MAX_SIZE}")),
        Event::FocusGained => Err("focus gained".into()),
        Event::FocusLost => Err("focus lost".into()),
        Event::Paste(_) => Err("pasted text".into()),
    }
}

fn modifier_prefix(mods: KeyModifiers, skip_shift: bool) -> Result<String, String> {
    let unknown = mods - (KeyModifiers::CONTROL | KeyModifiers::ALT | KeyModifiers::SUPER | KeyModifiers::SHIFT);
    if !unknown.is_empty() {
        return Err(format!("modifiers {unknown} have no notation"));
    }
    let mut s = String::new();
    for (flag, p) in
        [(KeyModifiers::CONTROL, "C-"), (KeyModifiers::ALT, "A-"), (KeyModifiers::SUPER, "D-"), (KeyModifiers::SHIFT, "S-")]
    {
        if mods.contains(flag) && !(skip_shift && flag == KeyModifiers::SHIFT) {
            s.push_str(p);
        }
    }
    Ok(s)
}

pub(crate) fn format_key(k: &KeyEvent) -> Result<String, String> {
    if k.kind != KeyEventKind::Press {
        return Err(format!("key {:?} ({:?}), only presses are replayed", k.code, k.kind));
    }
    let k = normalize_key(*k);
    let mods = k.modifiers;
    let named = |name: &str, skip_shift: bool| -> Result<String, String> {
        let p = modifier_prefix(mods, skip_shift)?;
        Ok(if p.is_empty() && name.len() == 1 { name.to_string() } else { format!("<{p}{name}>") })
    };
    match k.code {
        KeyCode::Char(c) => {
            let special = match c {
                '<' => Some("lt"),
                '>' if !mods.is_empty() => Some("gt"),
                '#' => Some("Hash"),
                '@' => Some("At"),
                ' ' => Some("Space"),
                _ => None,
            };
            if let Some(name) = special {
                let p = modifier_prefix(mods, false)?;
                return Ok(format!("<{p}{name}>"));
            }
            if c.is_control() || c.is_whitespace() {
                let p = modifier_prefix(mods, false)?;
                return Ok(format!("<{p}Char-0x{:x}>", c as u32));
            }
            let upper = c.is_uppercase();
            let rest = mods - KeyModifiers::SHIFT;
            if rest.is_empty() && (upper == mods.contains(KeyModifiers::SHIFT)) {
                return Ok(c.to_string());
            }
            // With modifiers: an ASCII letter is written lowercase after S-,
            // any other uppercase character keeps its implied shift.
            if c.is_ascii_alphabetic() {
                let p = modifier_prefix(mods, false)?;
                Ok(format!("<{p}{}>", c.to_ascii_lowercase()))
            } else {
                let p = modifier_prefix(mods, upper)?;
                Ok(format!("<{p}{c}>"))
            }
        }
        KeyCode::BackTab => named("Tab", false),
        KeyCode::Left => named("Left", false),
        KeyCode::Right => named("Right", false),
        KeyCode::Up => named("Up", false),
        KeyCode::Down => named("Down", false),
        KeyCode::Home => named("Home", false),
        KeyCode::End => named("End", false),
        KeyCode::PageUp => named("PageUp", false),
        KeyCode::PageDown => named("PageDown", false),
        KeyCode::Tab => named("Tab", false),
        KeyCode::Enter => named("CR", false),
        KeyCode::Esc => named("Esc", false),
        KeyCode::Backspace => named("BS", false),
        KeyCode::Delete => named("Del", false),
        KeyCode::Insert => named("Insert", false),
        KeyCode::Null => named("Nul", false),
        KeyCode::F(n) if n >= 1 => named(&format!("F{n}"), false),
        other => Err(format!("key {other:?} has no notation")),
    }
}

fn format_mouse(m: &MouseEvent) -> Result<String, String> {
    let p = modifier_prefix(m.modifiers, false)?;
    let button = |b: MouseButton| match b {
        MouseButton::Left => "",
        MouseButton::Right => " right",
        MouseButton::Middle => " middle",
    };
    let (kind, b) = match m.kind {
        MouseEventKind::Down(b) => ("down", button(b)),
        MouseEventKind::Up(b) => ("up", button(b)),
        MouseEventKind::Drag(b) => ("drag", button(b)),
        MouseEventKind::Moved => ("move", ""),
        MouseEventKind::ScrollUp => ("scroll-up", ""),
        MouseEventKind::ScrollDown => ("scroll-down", ""),
        MouseEventKind::ScrollLeft => ("scroll-left", ""),
        MouseEventKind::ScrollRight => ("scroll-right", ""),
    };
    Ok(format!("@mouse {p}{kind} {} {}{b}", m.column, m.row))
}

/// Writes steps as text a few at a time (a recording streams through it):
/// keys run on along a line up to a width, directives sit on their own
/// lines, a line breaks after `<CR>`. Steps without notation become a
/// `# not recorded: ...` comment line, so nothing is dropped unseen.
#[derive(Clone, Debug)]
pub struct Formatter {
    width: usize,
    col: usize,
}

impl Default for Formatter {
    fn default() -> Self {
        Formatter::new()
    }
}

impl Formatter {
    pub fn new() -> Formatter {
        Formatter { width: 72, col: 0 }
    }

    fn line_break(&mut self, out: &mut String) {
        if self.col > 0 {
            out.push('\n');
            self.col = 0;
        }
    }

    /// Appends a `# text` comment on its own line.
    pub fn comment(&mut self, text: &str, out: &mut String) {
        self.line_break(out);
        for l in text.lines() {
            let _ = writeln!(out, "# {l}");
        }
    }

    /// Appends one step.
    pub fn push(&mut self, step: &Step, out: &mut String) {
        match format_step(step) {
            Ok(s) if s.starts_with('@') => {
                self.line_break(out);
                out.push_str(&s);
                out.push('\n');
            }
            Ok(s) => {
                let w = s.chars().count();
                if self.col > 0 && self.col + w > self.width {
                    self.line_break(out);
                }
                out.push_str(&s);
                self.col += w;
                if s == "<CR>" {
                    self.line_break(out);
                }
            }
            Err(why) => self.comment(&format!("not recorded: {why}"), out),
        }
    }

    /// Ends the last line.
    pub fn finish(&mut self, out: &mut String) {
        self.line_break(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode, mods: KeyModifiers) -> Step {
        Step::Event(Event::Key(KeyEvent::new(code, mods)))
    }
    fn ch(c: char) -> Step {
        key(KeyCode::Char(c), KeyModifiers::NONE)
    }
    fn steps(text: &str) -> Vec<Step> {
        Script::parse(text).unwrap().steps().to_vec()
    }
    fn error(text: &str) -> ScriptError {
        Script::parse(text).unwrap_err()
    }

    #[test]
    fn counts_are_plain_digit_keys() {
        assert_eq!(steps("10l"), vec![ch('1'), ch('0'), ch('l')]);
    }

    #[test]
    fn uppercase_letters_carry_shift() {
        assert_eq!(steps("H"), vec![key(KeyCode::Char('H'), KeyModifiers::SHIFT)]);
        assert_eq!(steps("<S-h>"), steps("H"));
    }

    #[test]
    fn named_keys() {
        use KeyCode::*;
        let n = KeyModifiers::NONE;
        assert_eq!(
            steps("<Left><right><UP><Down><Tab><CR><Esc><BS><Space><lt><Hash><At><F1><F12><Del><Home>"),
            vec![
                key(Left, n),
                key(Right, n),
                key(Up, n),
                key(Down, n),
                key(Tab, n),
                key(Enter, n),
                key(Esc, n),
                key(Backspace, n),
                ch(' '),
                ch('<'),
                ch('#'),
                ch('@'),
                key(F(1), n),
                key(F(12), n),
                key(Delete, n),
                key(Home, n),
            ]
        );
        assert_eq!(steps("<Enter><Return>"), vec![key(Enter, n), key(Enter, n)]);
        assert_eq!(steps("<Char-65><Char-0x7f>"), vec![key(Char('A'), KeyModifiers::SHIFT), ch('\u{7f}')]);
    }

    #[test]
    fn modifiers() {
        use KeyCode::*;
        assert_eq!(steps("<S-Tab>"), vec![key(BackTab, KeyModifiers::SHIFT)]);
        assert_eq!(steps("<C-r>"), vec![key(Char('r'), KeyModifiers::CONTROL)]);
        assert_eq!(steps("<C-R>"), steps("<C-r>"), "vim reads <C-R> as <C-r>");
        assert_eq!(steps("<C-S-r>"), vec![key(Char('R'), KeyModifiers::CONTROL | KeyModifiers::SHIFT)]);
        assert_eq!(steps("<S-Left>"), vec![key(Left, KeyModifiers::SHIFT)]);
        assert_eq!(steps("<M-x>"), steps("<A-x>"));
        assert_eq!(steps("<A-x>"), vec![key(Char('x'), KeyModifiers::ALT)]);
        assert_eq!(steps("<C-->"), vec![key(Char('-'), KeyModifiers::CONTROL)]);
        assert_eq!(steps("<C-Space>"), vec![key(Char(' '), KeyModifiers::CONTROL)]);
        assert_eq!(steps("<D-s>"), vec![key(Char('s'), KeyModifiers::SUPER)]);
    }

    #[test]
    fn whitespace_and_comments_are_ignored() {
        let text = "  j j\n\tk # move down twice, up once <Bogus> is in a comment\n# a whole comment line\n\n";
        assert_eq!(steps(text), vec![ch('j'), ch('j'), ch('k')]);
        assert_eq!(steps("a#b\nc"), vec![ch('a'), ch('c')]);
        assert_eq!(steps("a\r\nb\r\n"), vec![ch('a'), ch('b')], "CRLF line ends");
    }

    #[test]
    fn directives() {
        let s = steps("@mouse down 10 5\n  @mouse drag 12 6 # dragging\n@mouse up 12 6\n@resize 100 30\n@snapshot after-drag\n");
        let mouse = |kind, column, row| Step::Event(Event::Mouse(MouseEvent { kind, column, row, modifiers: KeyModifiers::NONE }));
        assert_eq!(
            s,
            vec![
                mouse(MouseEventKind::Down(MouseButton::Left), 10, 5),
                mouse(MouseEventKind::Drag(MouseButton::Left), 12, 6),
                mouse(MouseEventKind::Up(MouseButton::Left), 12, 6),
                Step::Event(Event::Resize(100, 30)),
                Step::Snapshot("after-drag".into()),
            ]
        );
        let s = steps("@mouse S-down 0 0 right\n@mouse scroll-up 3 4\n@mouse move 1 2");
        assert_eq!(
            s,
            vec![
                Step::Event(Event::Mouse(MouseEvent {
                    kind: MouseEventKind::Down(MouseButton::Right),
                    column: 0,
                    row: 0,
                    modifiers: KeyModifiers::SHIFT
                })),
                mouse(MouseEventKind::ScrollUp, 3, 4),
                mouse(MouseEventKind::Moved, 1, 2),
            ]
        );
    }

    #[test]
    fn cancel_follows_an_event() {
        assert_eq!(steps("5k\n@cancel\nj"), vec![ch('5'), ch('k'), Step::Cancel, ch('j')]);
        for bad in ["@cancel", "k\n@snapshot a\n@cancel", "k\n@cancel\n@cancel"] {
            let e = error(bad);
            assert!(e.message.contains("must follow"), "{bad}: {e}");
        }
        assert!(error("k\n@cancel now").message.contains("takes nothing"));
    }

    #[test]
    fn at_is_a_key_except_at_the_start_of_a_line() {
        assert_eq!(steps("a@b"), vec![ch('a'), ch('@'), ch('b')]);
        assert_eq!(steps("<At>a"), vec![ch('@'), ch('a')]);
    }

    #[test]
    fn errors_say_where_and_what_was_expected() {
        let e = error("jj\n  k<Bogus>");
        assert_eq!((e.line, e.column), (2, 4));
        assert!(e.message.contains("unknown key name <Bogus>") && e.message.contains("Esc"), "{e}");
        let e = error("a < b");
        assert_eq!((e.line, e.column), (1, 3));
        assert!(e.message.contains("<lt>"), "{e}");
        let e = error("<>");
        assert!(e.message.contains("empty"), "{e}");
        let e = error("<C-C-x>");
        assert!(e.message.contains("twice"), "{e}");
        let e = error("<F0>");
        assert!(e.message.contains("F1"), "{e}");
        let e = error("\n@mouse down 10");
        assert_eq!((e.line, e.column), (2, 15));
        assert!(e.message.contains("missing row"), "{e}");
        let e = error("@mouse press 1 2");
        assert_eq!(e.column, 8);
        assert!(e.message.contains("unknown mouse event kind `press`"), "{e}");
        let e = error("@mouse down x 2");
        assert_eq!(e.column, 13);
        assert!(e.message.contains("whole number"), "{e}");
        let e = error("@mouse move 1 2 left");
        assert!(e.message.contains("takes no button"), "{e}");
        let e = error("@mouse down 1 2 up");
        assert!(e.message.contains("unknown mouse button"), "{e}");
        let e = error("@resize 0 10");
        assert!(e.message.contains("at least 1"), "{e}");
        let e = error("@resize 5000 10");
        assert!(e.message.contains("at most 1000"), "{e}");
        let e = error("@resize 50");
        assert!(e.message.contains("missing ROWS"), "{e}");
        let e = error("@zoom 3");
        assert_eq!((e.line, e.column), (1, 2));
        assert!(e.message.contains("unknown directive `@zoom`"), "{e}");
        let e = error("@");
        assert!(e.message.contains("empty directive"), "{e}");
        let e = error("@snapshot a\n@snapshot a");
        assert_eq!((e.line, e.column), (2, 11));
        assert!(e.message.contains("twice"), "{e}");
        let e = error("@snapshot a/b");
        assert!(e.message.contains("`/`"), "{e}");
        let e = error("@snapshot a b");
        assert!(e.message.contains("one word"), "{e}");
    }

    #[test]
    fn giant_scripts_are_rejected_with_a_clear_message() {
        let text = "l".repeat(MAX_STEPS + 1);
        let e = error(&text);
        assert_eq!((e.line, e.column), (1, MAX_STEPS + 1));
        assert!(e.message.contains("too long"), "{e}");
        assert_eq!(Script::parse(&"l".repeat(MAX_STEPS)).unwrap().len(), MAX_STEPS);
        let many: String = (0..=MAX_SNAPSHOTS).map(|i| format!("@snapshot s{i}\n")).collect();
        assert!(error(&many).message.contains("too many snapshots"));
    }

    #[test]
    fn positions_are_kept() {
        let s = Script::parse("ab\n  <Esc>\n@resize 3 4").unwrap();
        assert_eq!(s.position(1), Pos { line: 1, column: 2 });
        assert_eq!(s.position(2), Pos { line: 2, column: 3 });
        assert_eq!(s.position(3), Pos { line: 3, column: 1 });
    }

    #[test]
    fn formatting_is_canonical() {
        let s = Script::parse("10l H <S-Tab><C-R><lt><Hash><At><Space> :w<CR>q\n@mouse C-drag 3 4 right\n@snapshot x").unwrap();
        assert_eq!(s.to_notation(), "10lH<S-Tab><C-r><lt><Hash><At><Space>:w<CR>\nq\n@mouse C-drag 3 4 right\n@snapshot x\n");
    }

    #[test]
    fn unwritable_events_become_comments_not_silence() {
        let mut out = String::new();
        let mut f = Formatter::new();
        f.push(&ch('a'), &mut out);
        f.push(&Step::Event(Event::FocusLost), &mut out);
        f.push(&key(KeyCode::Media(crossterm::event::MediaKeyCode::Play), KeyModifiers::NONE), &mut out);
        f.finish(&mut out);
        assert_eq!(out, "a\n# not recorded: focus lost\n# not recorded: key Media(Play) has no notation\n");
        assert_eq!(Script::parse(&out).unwrap().steps(), &[ch('a')]);
    }

    #[test]
    fn long_runs_of_keys_wrap() {
        let s = Script::from_steps(vec![ch('l'); 200]);
        let text = s.to_notation();
        assert!(text.lines().all(|l| l.len() <= 72));
        assert_eq!(Script::parse(&text).unwrap().steps(), s.steps());
    }

    mod props {
        use super::*;
        use proptest::prelude::*;

        fn any_mods() -> impl Strategy<Value = KeyModifiers> {
            (0u8..16).prop_map(KeyModifiers::from_bits_truncate)
        }
        fn any_code() -> impl Strategy<Value = KeyCode> {
            prop_oneof![
                any::<char>().prop_map(KeyCode::Char),
                prop::sample::select(vec!['<', '>', '#', '@', ' ', '-', 'a', 'Z', '\n', '\t', 'é', 'É']).prop_map(KeyCode::Char),
                (1u8..=255).prop_map(KeyCode::F),
                prop::sample::select(vec![
                    KeyCode::Left,
                    KeyCode::Right,
                    KeyCode::Up,
                    KeyCode::Down,
                    KeyCode::Home,
                    KeyCode::End,
                    KeyCode::PageUp,
                    KeyCode::PageDown,
                    KeyCode::Tab,
                    KeyCode::BackTab,
                    KeyCode::Enter,
                    KeyCode::Esc,
                    KeyCode::Backspace,
                    KeyCode::Delete,
                    KeyCode::Insert,
                    KeyCode::Null,
                ]),
            ]
        }
        fn any_button() -> impl Strategy<Value = MouseButton> {
            prop::sample::select(vec![MouseButton::Left, MouseButton::Right, MouseButton::Middle])
        }
        fn any_step() -> impl Strategy<Value = Step> {
            prop_oneof![
                6 => (any_code(), any_mods()).prop_map(|(c, m)| Step::Event(Event::Key(KeyEvent::new(c, m)))),
                1 => (1..=MAX_SIZE, 1..=MAX_SIZE).prop_map(|(c, r)| Step::Event(Event::Resize(c, r))),
                2 => (
                    prop_oneof![
                        any_button().prop_map(MouseEventKind::Down),
                        any_button().prop_map(MouseEventKind::Up),
                        any_button().prop_map(MouseEventKind::Drag),
                        Just(MouseEventKind::Moved),
                        Just(MouseEventKind::ScrollUp),
                        Just(MouseEventKind::ScrollDown),
                        Just(MouseEventKind::ScrollLeft),
                        Just(MouseEventKind::ScrollRight),
                    ],
                    any::<u16>(),
                    any::<u16>(),
                    any_mods()
                )
                    .prop_map(|(kind, column, row, modifiers)| Step::Event(Event::Mouse(MouseEvent {
                        kind,
                        column,
                        row,
                        modifiers
                    }))),
            ]
        }

        /// The case proptest once shrank a failure of
        /// `recorded_events_round_trip` to (its seed file is not kept: the
        /// top level holds only the package's own directories): `>` with
        /// Shift, written `<S-gt>`.
        #[test]
        fn shift_greater_than_round_trips() {
            let event = Event::Key(KeyEvent::new(KeyCode::Char('>'), KeyModifiers::SHIFT));
            let text = Script::from_steps(vec![Step::Event(event.clone())]).to_notation();
            assert!(text.contains("<S-gt>"), "{text}");
            let back = Script::parse(&text).unwrap();
            assert_eq!(back.steps(), [Step::Event(normalize(&event))].as_slice(), "{text}");
        }

        proptest! {
            #[test]
            fn random_text_never_panics(text in ".{0,200}") {
                let _ = Script::parse(&text);
            }

            #[test]
            fn random_notationish_text_never_panics(
                text in prop::collection::vec(
                    prop::sample::select(vec!["<", ">", "C-", "S-", "-", "@", "#", "\n", " ", "mouse", "resize",
                        "snapshot", "down", "1", "0", "x", "Tab", "F", "Char-", "0x", "é", "\r"]),
                    0..40,
                ).prop_map(|v| v.concat())
            ) {
                let _ = Script::parse(&text);
            }

            #[test]
            fn recorded_events_round_trip(marked in prop::collection::vec((any_step(), any::<bool>()), 0..60)) {
                // A recording writes @cancel right after the event whose solve was cancelled.
                let steps: Vec<Step> = marked
                    .into_iter()
                    .flat_map(|(s, cancelled)| {
                        let cancel = cancelled && matches!(s, Step::Event(_));
                        std::iter::once(s).chain(cancel.then_some(Step::Cancel))
                    })
                    .collect();
                let text = Script::from_steps(steps.clone()).to_notation();
                let back = Script::parse(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
                let expected: Vec<Step> = steps
                    .iter()
                    .map(|s| match s { Step::Event(e) => Step::Event(normalize(e)), s => s.clone() })
                    .collect();
                prop_assert_eq!(back.steps(), expected.as_slice(), "{}", text);
            }

            #[test]
            fn parse_format_parse_is_stable(text in "[a-zA-Z0-9 :<>#@\n-]{0,80}") {
                if let Ok(s) = Script::parse(&text) {
                    let again = Script::parse(&s.to_notation()).unwrap();
                    prop_assert_eq!(again.steps(), s.steps());
                }
            }
        }
    }
}
