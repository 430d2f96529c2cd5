//! The command line being typed after `:`: its text, a cursor that moves
//! within it, and recall of the lines run before (as vim's command line:
//! Up recalls the latest earlier line that begins with the text before the
//! cursor).

/// The longest command line kept (a paste past it is cut there).
pub const MAX_LINE: usize = 4096;

/// Lines remembered for recall, at most (the oldest go first).
pub const MAX_HISTORY: usize = 100;

use serde::{Deserialize, Serialize};
use unicode_segmentation::UnicodeSegmentation;

/// One edit of the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Edit {
    Insert(char),
    /// Delete the character before the cursor.
    Backspace,
    /// Delete the character under the cursor.
    Delete,
    Left,
    Right,
    Home,
    End,
    /// Delete from the start of the line to the cursor (C-u).
    DeleteToStart,
    /// Delete the word before the cursor (C-w).
    DeleteWord,
    /// Recall the previous line run that begins with the typed text (Up).
    Older,
    /// Recall the next one, or back to the typed text (Down).
    Newer,
}

/// The command line's text and cursor (a byte offset, always on a
/// character boundary), and which earlier line is shown, if one is.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineEdit {
    text: String,
    cursor: usize,
    /// While recalling: the history entry shown, and the line and cursor as
    /// they were typed before recall began (the text before that cursor is
    /// what recalled lines begin with).
    recall: Option<(usize, LineBefore)>,
}

/// The typed line recall started from.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
struct LineBefore {
    text: String,
    cursor: usize,
}

impl LineEdit {
    pub fn new() -> Self {
        LineEdit::default()
    }

    /// A line holding `text`, the cursor at its end.
    pub fn with_text(text: &str) -> Self {
        LineEdit { text: text.to_string(), cursor: text.len(), recall: None }
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    /// The text before the cursor, and from the cursor on.
    pub fn split(&self) -> (&str, &str) {
        self.text.split_at(self.cursor)
    }

    /// Applies `edit`, recalling from `history` (oldest first). Returns
    /// `false` for a backspace on an empty line, which leaves the command
    /// line (as in vim).
    pub fn apply(&mut self, edit: Edit, history: &[String]) -> bool {
        match edit {
            Edit::Older | Edit::Newer => {}
            // (any other edit makes the recalled line the typed one)
            _ => self.recall = None,
        }
        match edit {
            Edit::Insert(c) => {
                if self.text.len() + c.len_utf8() <= MAX_LINE {
                    self.text.insert(self.cursor, c);
                    self.cursor += c.len_utf8();
                }
            }
            Edit::Backspace => {
                if self.text.is_empty() {
                    return false;
                }
                let start = self.previous_boundary();
                self.text.replace_range(start..self.cursor, "");
                self.cursor = start;
            }
            Edit::Delete => {
                let end = self.next_boundary();
                self.text.replace_range(self.cursor..end, "");
            }
            Edit::Left => self.cursor = self.previous_boundary(),
            Edit::Right => self.cursor = self.next_boundary(),
            Edit::Home => self.cursor = 0,
            Edit::End => self.cursor = self.text.len(),
            Edit::DeleteToStart => {
                self.text.replace_range(..self.cursor, "");
                self.cursor = 0;
            }
            Edit::DeleteWord => {
                // (the spaces before the cursor, then the word before them)
                let before = &self.text[..self.cursor];
                let trimmed = before.trim_end_matches(' ');
                let start = trimmed.rfind(' ').map_or(0, |i| i + 1);
                self.text.replace_range(start..self.cursor, "");
                self.cursor = start;
            }
            Edit::Older => self.recall_step(history, true),
            Edit::Newer => self.recall_step(history, false),
        }
        true
    }

    /// Where the character the user sees before the cursor starts: a
    /// grapheme cluster, so that a letter and its combining accent (`e`
    /// and U+0301) move and delete as one, the cursor never resting on the
    /// zero-width accent (where it did not show).
    fn previous_boundary(&self) -> usize {
        self.text[..self.cursor].grapheme_indices(true).next_back().map_or(0, |(i, _)| i)
    }

    /// Where the character the user sees under the cursor ends.
    fn next_boundary(&self) -> usize {
        self.text[self.cursor..].graphemes(true).next().map_or(self.cursor, |g| self.cursor + g.len())
    }

    /// One step through `history` among the lines that begin with the text
    /// before the cursor when recall began (as in vim); past the newest, the
    /// typed line again, its cursor where it was. Where nothing matches at
    /// all, nothing changes.
    fn recall_step(&mut self, history: &[String], older: bool) {
        let (at, typed) = match self.recall.take() {
            Some((at, typed)) => (Some(at), typed),
            None => (None, LineBefore { text: self.text.clone(), cursor: self.cursor }),
        };
        let prefix = &typed.text[..typed.cursor];
        let matches = |i: &usize| history[*i].starts_with(prefix);
        let next = if older {
            (0..at.unwrap_or(history.len())).rev().find(matches)
        } else {
            at.and_then(|at| (at + 1..history.len()).find(matches))
        };
        match (next, at) {
            (Some(i), _) => {
                self.text = history[i].clone();
                self.cursor = self.text.len();
                self.recall = Some((i, typed));
            }
            // (nothing older: the shown line stays)
            (None, Some(at)) if older => self.recall = Some((at, typed)),
            // (past the newest, or no match at all: the typed line as it was)
            (None, _) => (self.text, self.cursor) = (typed.text, typed.cursor),
        }
    }
}

/// Adds a line run (or left with Esc) to `history` as its newest: not an
/// empty one; an equal earlier one moves there (as in vim: Up never shows
/// one line twice); the oldest dropped past [`MAX_HISTORY`].
pub fn remember(history: &mut Vec<String>, line: &str) {
    if line.is_empty() {
        return;
    }
    history.retain(|l| l != line);
    history.push(line.to_string());
    if history.len() > MAX_HISTORY {
        history.remove(0);
    }
}

#[cfg(test)]
mod tests {
    use super::{Edit, LineEdit, MAX_HISTORY, remember};

    fn typed(s: &str) -> LineEdit {
        let mut l = LineEdit::new();
        for c in s.chars() {
            l.apply(Edit::Insert(c), &[]);
        }
        l
    }

    #[test]
    fn the_cursor_moves_and_edits_where_it_is() {
        let mut l = typed("w ot.json");
        for e in [Edit::Home, Edit::Right, Edit::Right, Edit::Right, Edit::Insert('u')] {
            l.apply(e, &[]);
        }
        assert_eq!(l.text(), "w out.json");
        assert_eq!(l.split(), ("w ou", "t.json"));
        l.apply(Edit::Delete, &[]);
        assert_eq!(l.text(), "w ou.json");
        l.apply(Edit::Backspace, &[]);
        assert_eq!(l.split(), ("w o", ".json"));
        l.apply(Edit::End, &[]);
        l.apply(Edit::Right, &[]);
        assert_eq!(l.split(), ("w o.json", ""));
        l.apply(Edit::Delete, &[]);
        assert_eq!(l.text(), "w o.json", "nothing under the cursor at the end");
        l.apply(Edit::Home, &[]);
        l.apply(Edit::Left, &[]);
        assert!(l.apply(Edit::Backspace, &[]), "a backspace at the start of a line with text stays");
        assert_eq!(l.split(), ("", "w o.json"));
    }

    #[test]
    fn wide_and_multibyte_characters_move_as_one() {
        let mut l = typed("w é漢.json");
        for _ in 0..5 {
            l.apply(Edit::Left, &[]);
        }
        assert_eq!(l.split(), ("w é漢", ".json"));
        l.apply(Edit::Backspace, &[]);
        l.apply(Edit::Left, &[]);
        l.apply(Edit::Delete, &[]);
        assert_eq!(l.text(), "w .json");
    }

    /// A letter with a combining accent is one character to the cursor
    /// (a reviewer's: the cursor rested on the zero-width accent, unseen).
    #[test]
    fn a_combining_accent_moves_and_deletes_with_its_letter() {
        let mut l = typed("w e\u{301}x");
        l.apply(Edit::Left, &[]);
        l.apply(Edit::Left, &[]);
        assert_eq!(l.split(), ("w ", "e\u{301}x"));
        l.apply(Edit::Delete, &[]);
        assert_eq!(l.text(), "w x");
        let mut l = typed("w e\u{301}");
        l.apply(Edit::Backspace, &[]);
        assert_eq!(l.text(), "w ");
    }

    #[test]
    fn backspace_on_an_empty_line_leaves_it() {
        let mut l = typed("a");
        assert!(l.apply(Edit::Backspace, &[]));
        assert!(!l.apply(Edit::Backspace, &[]));
    }

    #[test]
    fn words_and_the_start_are_deleted_up_to_the_cursor() {
        let mut l = typed("w  some/dir/out.json  ");
        l.apply(Edit::DeleteWord, &[]);
        assert_eq!(l.text(), "w  ");
        l.apply(Edit::DeleteWord, &[]);
        assert_eq!(l.text(), "");
        let mut l = typed("w out.json");
        l.apply(Edit::Left, &[]);
        l.apply(Edit::Left, &[]);
        l.apply(Edit::DeleteToStart, &[]);
        assert_eq!(l.split(), ("", "on"));
    }

    #[test]
    fn recall_walks_the_lines_that_begin_with_what_was_typed() {
        let history: Vec<String> = ["w a.json", "12", "w b.json", "q"].map(String::from).to_vec();
        let mut l = typed("w");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w b.json");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w a.json");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w a.json", "nothing older: it stays");
        l.apply(Edit::Newer, &history);
        assert_eq!(l.text(), "w b.json");
        l.apply(Edit::Newer, &history);
        assert_eq!(l.text(), "w", "past the newest: what was typed");
        assert_eq!(l.split().1, "");
        // an empty line recalls every line; an edit ends the recall
        let mut l = LineEdit::new();
        l.apply(Edit::Older, &history);
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w b.json");
        l.apply(Edit::DeleteWord, &history);
        assert_eq!(l.text(), "w ");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w b.json", "the edited line is the new prefix");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "w a.json", "past 12");
        let mut l = typed("z");
        l.apply(Edit::Older, &history);
        assert_eq!(l.text(), "z", "no match: unchanged");
        // (as in vim) the text before the cursor is what recalled lines
        // begin with; past the newest, the typed line and its cursor back;
        // no match at all leaves the cursor where it was
        let mut l = typed("w zz");
        for e in [Edit::Left, Edit::Left] {
            l.apply(e, &history);
        }
        l.apply(Edit::Older, &history);
        assert_eq!(l.split(), ("w b.json", ""));
        l.apply(Edit::Newer, &history);
        assert_eq!(l.split(), ("w ", "zz"), "the typed line, cursor and all");
        let mut l = typed("qq");
        l.apply(Edit::Left, &history);
        l.apply(Edit::Older, &history);
        assert_eq!(l.split(), ("q", ""), "q matches the line q");
        let mut l = typed("xy");
        l.apply(Edit::Left, &history);
        l.apply(Edit::Older, &history);
        assert_eq!(l.split(), ("x", "y"), "no match: nothing moves");
    }

    #[test]
    fn the_history_keeps_each_line_once_no_empty_ones_and_the_latest() {
        let mut h = Vec::new();
        for line in ["w", "w", "", "q"] {
            remember(&mut h, line);
        }
        assert_eq!(h, ["w", "q"]);
        remember(&mut h, "w");
        assert_eq!(h, ["q", "w"], "a repeat moves to the newest");
        for i in 0..2 * MAX_HISTORY {
            remember(&mut h, &i.to_string());
        }
        assert_eq!(h.len(), MAX_HISTORY);
        assert_eq!(h.last().unwrap(), &(2 * MAX_HISTORY - 1).to_string());
    }
}
