//! The one table of commands: name, action, default keys and help text. The
//! keymap, the `?` help overlay and the README's key list are all generated
//! from [`COMMANDS`], so they cannot disagree.
//!
//! Keys are written in vim notation: a plain character (`h`, `G`, `?`), or a
//! name in angle brackets with optional `C-` (control), `S-` (shift) and
//! `A-` (alt) prefixes: `<Left>`, `<S-Tab>`, `<C-r>`, `<Esc>`, `<CR>`.

use crossterm::event::{KeyCode, KeyModifiers};

use super::action::Action;

/// One named command of the normal mode.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    pub name: &'static str,
    pub action: Action,
    pub keys: &'static [&'static str],
    pub help: &'static str,
}

const fn cmd(name: &'static str, action: Action, keys: &'static [&'static str], help: &'static str) -> Command {
    Command { name, action, keys, help }
}

/// Every normal-mode command, in the order the help lists them.
pub const COMMANDS: &[Command] = &[
    cmd("move-left", Action::MoveLeft, &["h", "<Left>"], "move the selected vertex left (counts multiply: 10h)"),
    cmd("move-down", Action::MoveDown, &["j", "<Down>"], "move the selected vertex down"),
    cmd("move-up", Action::MoveUp, &["k", "<Up>"], "move the selected vertex up"),
    cmd("move-right", Action::MoveRight, &["l", "<Right>"], "move the selected vertex right"),
    cmd("move-left-large", Action::MoveLeftLarge, &["H", "<S-Left>"], "move left, large step (8 small steps)"),
    cmd("move-down-large", Action::MoveDownLarge, &["J", "<S-Down>"], "move down, large step"),
    cmd("move-up-large", Action::MoveUpLarge, &["K", "<S-Up>"], "move up, large step"),
    cmd("move-right-large", Action::MoveRightLarge, &["L", "<S-Right>"], "move right, large step"),
    cmd("next-vertex", Action::NextVertex, &["<Tab>", "]"], "select the next vertex"),
    cmd("prev-vertex", Action::PrevVertex, &["<S-Tab>", "["], "select the previous vertex"),
    cmd("first-vertex", Action::FirstVertex, &["g", "<Home>"], "select the first vertex (vertex 0)"),
    cmd("last-vertex", Action::LastVertex, &["G", "<End>"], "select the last vertex; with a count, vertex N (5G)"),
    cmd("undo", Action::Undo, &["u"], "undo the last edit"),
    cmd("redo", Action::Redo, &["<C-r>"], "redo"),
    cmd("pin-position", Action::PinPosition, &["p"], "pin / unpin the position (x and y) here"),
    cmd("pin-rotation", Action::PinRotation, &["t"], "pin / unpin the rotation (theta)"),
    cmd("pin-x", Action::PinX, &["x"], "pin / unpin x only (slides vertically)"),
    cmd("pin-y", Action::PinY, &["y"], "pin / unpin y only (slides horizontally)"),
    cmd("clamp", Action::Clamp, &["c"], "clamp / unclamp: x, y and theta together"),
    cmd("unpin", Action::Unpin, &["d"], "release every pin of the selected vertex"),
    cmd("rotate-ccw", Action::RotateCcw, &["r"], "rotate the vertex 15 degrees counter-clockwise (prescribed)"),
    cmd("rotate-cw", Action::RotateCw, &["R"], "rotate the vertex 15 degrees clockwise (prescribed)"),
    cmd("moment-ccw", Action::MomentCcw, &["m"], "add a counter-clockwise moment step (a load)"),
    cmd("moment-cw", Action::MomentCw, &["M"], "add a clockwise moment step"),
    cmd("clear-moment", Action::ClearMoment, &["n"], "remove the moment on the selected vertex"),
    cmd("cycle-model", Action::CycleModel, &["s"], "switch model: nonlinear, corotational, linear"),
    cmd("toggle-theory", Action::ToggleTheory, &["b"], "switch beam theory: Euler-Bernoulli / Timoshenko"),
    cmd("toggle-ghost", Action::ToggleGhost, &["v"], "show / hide the rest shape as a ghost"),
    cmd("toggle-image", Action::ToggleImage, &["i"], "show / hide the scene's attached image under the curve"),
    cmd("zoom-in", Action::ZoomIn, &["+", "="], "zoom in"),
    cmd("zoom-out", Action::ZoomOut, &["-"], "zoom out"),
    cmd("pan-left", Action::PanLeft, &["<C-Left>"], "pan the view left"),
    cmd("pan-down", Action::PanDown, &["<C-Down>"], "pan the view down"),
    cmd("pan-up", Action::PanUp, &["<C-Up>"], "pan the view up"),
    cmd("pan-right", Action::PanRight, &["<C-Right>"], "pan the view right"),
    cmd("fit", Action::Fit, &["f"], "fit the curve to the view"),
    cmd("redraw", Action::Redraw, &["<C-l>"], "paint the whole screen again (after stray output)"),
    cmd("help", Action::Help, &["?", "<F1>"], "show / hide this help"),
    cmd("command-line", Action::CommandLine, &[":"], "type a command (see below)"),
    cmd("save", Action::Save, &["<C-s>"], "save the scene (atomically)"),
    cmd("quit", Action::Quit, &["q"], "quit (asks first when there are unsaved changes)"),
    cmd("cancel", Action::Cancel, &["<Esc>"], "clear the count and the message"),
];

/// The commands typed after `:` (name, help), then the keys that edit the line.
pub const LINE_COMMANDS: &[(&str, &str)] = &[
    (":w", "save to the scene's file"),
    (":w FILE", "save to FILE (it becomes the scene's file; not over a non-scene)"),
    (":w! FILE", "save to FILE, over whatever it holds"),
    (":wq :x", "save and quit"),
    (":q", "quit (asks when there are unsaved changes)"),
    (":q!", "quit without saving"),
    (":N", "select vertex N (a number)"),
    ("<Left> <Right>", "move the cursor in the line"),
    ("<Home> <End>", "move it to the line's start / end (C-b and C-e too)"),
    ("<BS> <Del>", "delete before / under the cursor (BS on an empty line leaves it)"),
    ("<C-u> <C-w>", "delete to the line's start / the word before the cursor"),
    ("<Up> <Down>", "recall earlier lines that begin with the text before the cursor"),
];

/// What the mouse does.
pub const MOUSE: &[(&str, &str)] = &[
    ("left press", "select the nearest vertex"),
    ("left drag", "drag the vertex within 3 cells of the press (a prescribed position)"),
    ("wheel", "zoom in / out at the pointer"),
];

/// The glyphs drawn on the canvas (glyph, meaning).
pub const LEGEND: &[(&str, &str)] = &[
    ("[ ]", "the selected vertex is between the brackets"),
    ("@", "selected vertex, no pin"),
    ("+", "position pinned (x and y): also a moved vertex's handle"),
    ("#", "clamped: x, y and rotation pinned"),
    ("o", "rotation pinned only"),
    ("|", "x pinned only: slides vertically"),
    ("-", "y pinned only: slides horizontally"),
    ("I", "x and rotation pinned"),
    ("=", "y and rotation pinned"),
    ("*", "a moment is applied here"),
];

/// A key as the keymap matches it: code and modifiers, with the shift of a
/// printable character folded into the character (`H`, not `S-h`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Key {
    pub code: KeyCode,
    pub mods: KeyModifiers,
}

impl Key {
    /// Normalises a key event's code and modifiers: shift is dropped from
    /// characters (the character already says it) and from `BackTab`.
    pub fn new(code: KeyCode, mods: KeyModifiers) -> Key {
        let mods = mods & (KeyModifiers::CONTROL | KeyModifiers::SHIFT | KeyModifiers::ALT);
        match code {
            KeyCode::Char(_) | KeyCode::BackTab => Key { code, mods: mods - KeyModifiers::SHIFT },
            _ => Key { code, mods },
        }
    }
}

/// Why a key notation could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad key \"{key}\": {reason}")]
pub struct KeyError {
    pub key: String,
    pub reason: String,
}

/// Reads one key in vim notation (`h`, `<S-Tab>`, `<C-r>`, `<lt>`).
pub fn parse_key(text: &str) -> Result<Key, KeyError> {
    let err = |reason: &str| KeyError { key: text.to_string(), reason: reason.to_string() };
    let mut chars = text.chars();
    match (chars.next(), chars.next()) {
        (None, _) => return Err(err("empty")),
        (Some(c), None) => return Ok(Key::new(KeyCode::Char(c), KeyModifiers::NONE)),
        _ => {}
    }
    let inner = text
        .strip_prefix('<')
        .and_then(|t| t.strip_suffix('>'))
        .ok_or_else(|| err("expected one character or a name in <...>"))?;
    let mut mods = KeyModifiers::NONE;
    let mut rest = inner;
    loop {
        let Some((m, tail)) = rest.split_once('-') else { break };
        if tail.is_empty() {
            break; // `<C-->`: the key is `-`
        }
        mods |= match m {
            "C" | "c" => KeyModifiers::CONTROL,
            "S" | "s" => KeyModifiers::SHIFT,
            "A" | "a" | "M" | "m" => KeyModifiers::ALT,
            _ => return Err(err("unknown modifier: expected C-, S- or A-")),
        };
        rest = tail;
    }
    let code = match rest.to_ascii_lowercase().as_str() {
        "left" => KeyCode::Left,
        "right" => KeyCode::Right,
        "up" => KeyCode::Up,
        "down" => KeyCode::Down,
        "tab" if mods.contains(KeyModifiers::SHIFT) => KeyCode::BackTab,
        "tab" => KeyCode::Tab,
        "esc" => KeyCode::Esc,
        "cr" | "enter" | "return" => KeyCode::Enter,
        "bs" | "backspace" => KeyCode::Backspace,
        "del" => KeyCode::Delete,
        "space" => KeyCode::Char(' '),
        "lt" => KeyCode::Char('<'),
        "home" => KeyCode::Home,
        "end" => KeyCode::End,
        "pageup" => KeyCode::PageUp,
        "pagedown" => KeyCode::PageDown,
        f if f.len() > 1 && f.starts_with('f') && f[1..].parse::<u8>().is_ok_and(|n| (1..=12).contains(&n)) => {
            KeyCode::F(f[1..].parse().expect("checked"))
        }
        _ => {
            let mut cs = rest.chars();
            match (cs.next(), cs.next()) {
                (Some(c), None) => KeyCode::Char(c),
                _ => return Err(err("unknown key name")),
            }
        }
    };
    Ok(Key::new(code, mods))
}

/// The keys of a command, as written in the table, joined for display.
pub fn keys_text(c: &Command) -> String {
    c.keys.join(" ")
}

/// The README's key-binding list, generated from the tables (the README test
/// checks that the README contains exactly this text).
pub fn markdown() -> String {
    let mut s = String::from("| Keys | Command | What it does |\n|---|---|---|\n");
    for c in COMMANDS {
        let keys: Vec<String> = c.keys.iter().map(|k| format!("`{}`", k.replace('|', "\\|"))).collect();
        s += &format!("| {} | {} | {} |\n", keys.join(" "), c.name, c.help);
    }
    s += "\nCommand line (after `:`):\n\n| Command | What it does |\n|---|---|\n";
    for (k, h) in LINE_COMMANDS {
        s += &format!("| `{k}` | {h} |\n");
    }
    s += "\nMouse:\n\n| Input | What it does |\n|---|---|\n";
    for (k, h) in MOUSE {
        s += &format!("| {k} | {h} |\n");
    }
    s += "\nMarkers on the canvas (no colour needed):\n\n| Glyph | Meaning |\n|---|---|\n";
    for (k, h) in LEGEND {
        s += &format!("| `{}` | {h} |\n", k.replace('|', "\\|"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn every_key_parses_and_is_bound_once() {
        let mut seen = HashSet::new();
        for c in COMMANDS {
            assert!(!c.keys.is_empty(), "{} has no key", c.name);
            for k in c.keys {
                let key = parse_key(k).unwrap_or_else(|e| panic!("{}: {e}", c.name));
                assert!(seen.insert(key), "{k} is bound twice");
                assert!(!matches!(key.code, KeyCode::Char('0'..='9')), "{k}: digits are counts");
            }
        }
    }

    #[test]
    fn notation() {
        assert_eq!(parse_key("h").unwrap(), Key::new(KeyCode::Char('h'), KeyModifiers::NONE));
        assert_eq!(parse_key("<C-r>").unwrap(), Key::new(KeyCode::Char('r'), KeyModifiers::CONTROL));
        assert_eq!(parse_key("<S-Tab>").unwrap(), Key::new(KeyCode::BackTab, KeyModifiers::NONE));
        assert_eq!(parse_key("<S-Left>").unwrap(), Key::new(KeyCode::Left, KeyModifiers::SHIFT));
        assert_eq!(parse_key("<lt>").unwrap(), Key::new(KeyCode::Char('<'), KeyModifiers::NONE));
        assert_eq!(parse_key("<C-->").unwrap(), Key::new(KeyCode::Char('-'), KeyModifiers::CONTROL));
        // What a terminal sends for H: shift + 'H'.
        assert_eq!(Key::new(KeyCode::Char('H'), KeyModifiers::SHIFT), parse_key("H").unwrap());
        assert!(parse_key("<Nope>").is_err());
        assert!(parse_key("<X-a>").is_err());
        assert!(parse_key("ab").is_err());
    }
}
