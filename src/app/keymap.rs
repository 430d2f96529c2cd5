//! Keys and mouse events to actions. The normal-mode bindings come from the
//! [`COMMANDS`](super::commands::COMMANDS) table; digits build a vim-style
//! count that is handed over beside the action (`10l` = `MoveRight`, 10).

use std::collections::HashMap;

use crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEventKind};

use super::Mode;
use super::action::Action;
use super::line_edit::Edit;
use super::commands::{COMMANDS, Key, parse_key};

/// The largest count: `99999999l` is clamped to this, so a typo cannot ask
/// for hours of work.
pub const MAX_COUNT: usize = 9999;

/// Lines a page key scrolls the help by.
const HELP_PAGE: usize = 10;

#[derive(Clone, Debug)]
pub struct Keymap {
    bindings: HashMap<Key, Action>,
    /// The count typed so far, if any.
    pub count: Option<usize>,
}

impl Default for Keymap {
    fn default() -> Self {
        Self::new()
    }
}

impl Keymap {
    /// The default bindings of [`COMMANDS`].
    pub fn new() -> Keymap {
        let mut bindings = HashMap::new();
        for c in COMMANDS {
            for k in c.keys {
                let key = parse_key(k).expect("the command table's keys are valid (tested)");
                bindings.insert(key, c.action);
            }
        }
        Keymap { bindings, count: None }
    }

    /// The action bound to a key in normal mode.
    pub fn lookup(&self, key: Key) -> Option<Action> {
        self.bindings.get(&key).copied()
    }

    /// Turns one event into at most one action and its count.
    pub fn map_event(&mut self, mode: &Mode, event: &Event) -> Option<(Action, Option<usize>)> {
        match event {
            Event::Key(k) => self.map_key(mode, k),
            Event::Mouse(m) => {
                if *mode != Mode::Normal {
                    return None;
                }
                let (col, row) = (m.column, m.row);
                match m.kind {
                    MouseEventKind::Down(MouseButton::Left) => Some((Action::MousePress { col, row }, None)),
                    MouseEventKind::Drag(MouseButton::Left) => Some((Action::MouseDrag { col, row }, None)),
                    MouseEventKind::Up(MouseButton::Left) => Some((Action::MouseRelease, None)),
                    MouseEventKind::ScrollUp => Some((Action::ZoomInAt { col, row }, None)),
                    MouseEventKind::ScrollDown => Some((Action::ZoomOutAt { col, row }, None)),
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// Turns one event into actions and their counts: usually one or none;
    /// an unbound Alt+key in normal mode is Esc then the key, since that is
    /// what a terminal sends for Esc typed quickly before a key.
    pub fn map_event_all(&mut self, mode: &Mode, event: &Event) -> Vec<(Action, Option<usize>)> {
        // On the command line, at the quit question and in the help, an Alt
        // key that a terminal sends as Esc and one byte (a character,
        // Backspace, Enter, Tab: what it sends for Esc typed quickly before
        // that key) is Esc then the key too: what Esc does there, which
        // leaves for the normal mode, then the key as that reads it. (`:3`
        // Alt-h typed an h into the line; at the question, Alt-? was
        // dropped.) Alt with an arrow or another key sent as its own
        // sequence is no Esc: it is read as the key (a reviewer's Alt-Left
        // on the command line dropped the line and moved the vertex).
        let esc_byte = |c: KeyCode| matches!(c, KeyCode::Char(_) | KeyCode::Backspace | KeyCode::Enter | KeyCode::Tab);
        if let Event::Key(k) = event
            && k.modifiers.contains(KeyModifiers::ALT)
            && *mode != Mode::Normal
            && esc_byte(k.code)
        {
            let mut out: Vec<_> = self.map_event(mode, &Event::Key(KeyEvent::new(KeyCode::Esc, KeyModifiers::NONE))).into_iter().collect();
            let mut plain = *k;
            plain.modifiers -= KeyModifiers::ALT;
            out.extend(self.map_event_all(&Mode::Normal, &Event::Key(plain)));
            return out;
        }
        if let (Mode::Normal, Event::Key(k)) = (mode, event) {
            let key = Key::new(k.code, k.modifiers);
            if key.mods.contains(KeyModifiers::ALT) && self.lookup(key).is_none() {
                let mut plain = *k;
                plain.modifiers -= KeyModifiers::ALT;
                self.count = None;
                let Some(then) = self.map_event(mode, &Event::Key(plain)) else {
                    // A digit after Esc starts a count (a Cancel after it
                    // would clear it), the Esc's message cleared; a key
                    // with no command, Alt or not, is reported as one.
                    return if self.count.is_some() { vec![(Action::ClearMessage, None)] } else { Vec::new() };
                };
                return vec![(Action::Cancel, None), then];
            }
        }
        self.map_event(mode, event).into_iter().collect()
    }

    fn map_key(&mut self, mode: &Mode, k: &KeyEvent) -> Option<(Action, Option<usize>)> {
        let key = Key::new(k.code, k.modifiers);
        match mode {
            Mode::Normal => {
                if let (KeyCode::Char(c @ '0'..='9'), true) = (key.code, key.mods.is_empty()) {
                    let digit = c as usize - '0' as usize;
                    let next = self.count.unwrap_or(0).saturating_mul(10).saturating_add(digit);
                    self.count = Some(next.min(MAX_COUNT));
                    return None;
                }
                let count = self.count.take();
                self.lookup(key).map(|a| (a, count))
            }
            Mode::Help { .. } => {
                self.count = None;
                match key.code {
                    KeyCode::Char('j') | KeyCode::Down => Some((Action::HelpScrollDown, None)),
                    KeyCode::Char('k') | KeyCode::Up => Some((Action::HelpScrollUp, None)),
                    // (a page is ten lines; the ends are as far as it goes)
                    KeyCode::PageDown | KeyCode::Char(' ') => Some((Action::HelpScrollDown, Some(HELP_PAGE))),
                    KeyCode::PageUp => Some((Action::HelpScrollUp, Some(HELP_PAGE))),
                    KeyCode::End | KeyCode::Char('G') => Some((Action::HelpScrollDown, Some(MAX_COUNT))),
                    KeyCode::Home | KeyCode::Char('g') => Some((Action::HelpScrollUp, Some(MAX_COUNT))),
                    KeyCode::Char('?') | KeyCode::Char('q') | KeyCode::Esc | KeyCode::Enter | KeyCode::F(1) => {
                        Some((Action::Help, None))
                    }
                    _ => None,
                }
            }
            Mode::CommandLine(_) => {
                let control = key.mods.contains(KeyModifiers::CONTROL);
                let edit = match key.code {
                    KeyCode::Enter => return Some((Action::CommandExecute, None)),
                    KeyCode::Esc => return Some((Action::Cancel, None)),
                    KeyCode::Backspace => Edit::Backspace,
                    KeyCode::Char('h') if control => Edit::Backspace,
                    KeyCode::Delete => Edit::Delete,
                    KeyCode::Left => Edit::Left,
                    KeyCode::Right => Edit::Right,
                    KeyCode::Home => Edit::Home,
                    KeyCode::Char('b') if control => Edit::Home,
                    KeyCode::End => Edit::End,
                    KeyCode::Char('e') if control => Edit::End,
                    KeyCode::Up => Edit::Older,
                    KeyCode::Down => Edit::Newer,
                    KeyCode::Char('u') if control => Edit::DeleteToStart,
                    KeyCode::Char('w') if control => Edit::DeleteWord,
                    KeyCode::Char(c) if !control => Edit::Insert(c),
                    _ => return None,
                };
                Some((Action::CommandEdit(edit), None))
            }
            Mode::ConfirmQuit => match key.code {
                KeyCode::Char('y') | KeyCode::Char('Y') => Some((Action::ConfirmYes, None)),
                KeyCode::Char('n') | KeyCode::Char('N') => Some((Action::ConfirmNo, None)),
                KeyCode::Esc | KeyCode::Char('c') => Some((Action::Cancel, None)),
                _ => None,
            },
        }
    }
}
