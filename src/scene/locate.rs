//! Paths into a scene's JSON (`constraints[1].vertex`) and their line and
//! column in the text, so that a check made after parsing (a vertex index out
//! of range, a contradictory constraint) points at the place to fix.
//!
//! The position is found by walking the text with serde_json's own scanner
//! (a `DeserializeSeed` that skips everything off the path and stops with an
//! error at the value), so no second JSON parser is involved.

use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};

/// One step of a path: a field of an object or an element of an array.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A path from the top of a scene to one value.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct JsonPath(pub Vec<Seg>);

impl JsonPath {
    pub fn root() -> Self {
        JsonPath(Vec::new())
    }

    /// This path extended by a field.
    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }

    /// This path extended by an array index.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }

    /// Parses the display form back (`constraints[1].vertex`).
    pub fn parse(s: &str) -> Self {
        let mut segs = Vec::new();
        for part in s.split('.').filter(|p| !p.is_empty()) {
            let mut rest = part;
            if let Some(b) = rest.find('[') {
                if b > 0 {
                    segs.push(Seg::Key(rest[..b].to_string()));
                }
                rest = &rest[b..];
                while let Some(stripped) = rest.strip_prefix('[') {
                    let end = stripped.find(']').unwrap_or(stripped.len());
                    if let Ok(i) = stripped[..end].parse() {
                        segs.push(Seg::Index(i));
                    }
                    rest = stripped.get(end + 1..).unwrap_or("");
                }
            } else {
                segs.push(Seg::Key(rest.to_string()));
            }
        }
        JsonPath(segs)
    }
}

impl fmt::Display for JsonPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

const FOUND: &str = "\u{0}flexcurve-found";

/// The line and column (both 1-based, the column in characters) where the
/// value at `path` starts in `text`, or `None` when the text does not
/// parse that far or has no such value.
pub fn locate(text: &str, path: &JsonPath) -> Option<(usize, usize)> {
    let mut de = serde_json::Deserializer::from_str(text);
    match Locate(&path.0).deserialize(&mut de) {
        Err(e) if e.to_string().starts_with(FOUND) => {
            // serde_json reports the last byte consumed (the colon or comma,
            // or the whitespace after it), counting bytes: the value starts
            // just after, past any whitespace.
            let line = e.line();
            let line_text = line_of(text, line);
            let bytes = line_text.as_bytes();
            let mut b = e.column().min(bytes.len());
            while b < bytes.len() && bytes[b].is_ascii_whitespace() {
                b += 1;
            }
            Some((line, char_column(line_text, b + 1)))
        }
        _ => None,
    }
}

/// Line `line` (1-based) of `text`, without its line break.
fn line_of(text: &str, line: usize) -> &str {
    text.split('\n').nth(line.saturating_sub(1)).unwrap_or("")
}

/// The 1-based character column of the character holding byte `byte_column`
/// (1-based, as serde_json counts) of `line_text`; at least 1.
pub fn char_column(line_text: &str, byte_column: usize) -> usize {
    let Some(at) = byte_column.checked_sub(1) else { return 1 };
    if at >= line_text.len() {
        // (past the line's last character: just after it)
        return line_text.chars().count() + 1;
    }
    line_text.char_indices().filter(|&(i, _)| i <= at).count()
}

/// The path of the innermost value of `text` (valid JSON) whose text holds
/// the byte at `offset`: where a type error serde_json reports at that
/// offset lies (`curve.shape`, `constraints[2].vertex`). The root path when
/// no field holds it (an error about the whole object, such as a missing
/// field, points at its closing brace) or the text is not valid JSON.
pub fn path_at(text: &str, offset: usize) -> JsonPath {
    let Ok(value) = serde_json::from_str::<serde_json::Value>(text) else { return JsonPath::root() };
    let mut path = JsonPath::root();
    let mut at = &value;
    // (whether the value at `path` holds the offset: it starts at or before
    // it and ends after it)
    let holds = |path: &JsonPath| {
        let start = locate(text, path).and_then(|(line, column)| byte_offset(text, line, column));
        start.map(|s| (s <= offset, s <= offset && offset < value_end(text, s)))
    };
    loop {
        let next = match at {
            serde_json::Value::Object(map) => map.iter().find_map(|(k, v)| (holds(&path.key(k)) == Some((true, true))).then(|| (path.key(k), v))),
            serde_json::Value::Array(items) => {
                // the last element starting at or before the offset (a long
                // state's points: found in a logarithmic number of walks)
                let (mut lo, mut hi) = (0, items.len());
                while lo < hi {
                    let mid = (lo + hi) / 2;
                    if holds(&path.index(mid)).is_some_and(|(before, _)| before) { lo = mid + 1 } else { hi = mid }
                }
                lo.checked_sub(1).filter(|&i| holds(&path.index(i)) == Some((true, true))).map(|i| (path.index(i), &items[i]))
            }
            _ => None,
        };
        match next {
            Some((p, v)) => (path, at) = (p, v),
            None => return path,
        }
    }
}

/// The byte offset of a 1-based line and character column.
fn byte_offset(text: &str, line: usize, column: usize) -> Option<usize> {
    let start: usize = text.split_inclusive('\n').take(line.checked_sub(1)?).map(str::len).sum();
    let line_text = text[start..].split('\n').next().unwrap_or("");
    let within = line_text.char_indices().nth(column.checked_sub(1)?).map_or(line_text.len(), |(i, _)| i);
    Some(start + within)
}

/// The byte just past the JSON value starting at byte `start` of `text`:
/// past its closing bracket or quote, or the last character of a number or
/// literal. (The text is valid JSON: brackets are matched outside strings.)
fn value_end(text: &str, start: usize) -> usize {
    let bytes = text.as_bytes();
    let (mut depth, mut i, mut in_string) = (0usize, start, false);
    while i < bytes.len() {
        let b = bytes[i];
        if in_string {
            match b {
                b'\\' => i += 1,
                b'"' => {
                    in_string = false;
                    if depth == 0 {
                        return i + 1;
                    }
                }
                _ => {}
            }
        } else {
            match b {
                b'"' => in_string = true,
                b'{' | b'[' => depth += 1,
                // (a number or literal ends before the bracket closing its container)
                b'}' | b']' | b',' | b' ' | b'\t' | b'\r' | b'\n' if depth == 0 => return i,
                b'}' | b']' if depth == 1 => return i + 1,
                b'}' | b']' => depth -= 1,
                _ => {}
            }
        }
        i += 1;
    }
    bytes.len()
}

struct Locate<'a>(&'a [Seg]);

impl<'de> DeserializeSeed<'de> for Locate<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        if self.0.is_empty() {
            return Err(de::Error::custom(FOUND));
        }
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Locate<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let want = match &self.0[0] {
            Seg::Key(k) => Some(k),
            Seg::Index(_) => None,
        };
        while let Some(k) = map.next_key::<String>()? {
            if Some(&k) == want {
                return map.next_value_seed(Locate(&self.0[1..]));
            }
            map.next_value::<IgnoredAny>()?;
        }
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let want = match &self.0[0] {
            Seg::Index(i) => Some(*i),
            Seg::Key(_) => None,
        };
        let mut i = 0;
        loop {
            if Some(i) == want {
                return seq.next_element_seed(Locate(&self.0[1..])).map(|_| ());
            }
            if seq.next_element::<IgnoredAny>()?.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "{\n  \"a\": 1,\n  \"constraints\": [\n    { \"vertex\": 0 },\n    {   \"vertex\":   12 }\n  ]\n}";

    #[test]
    fn finds_values_by_path() {
        let p = JsonPath::parse("constraints[1].vertex");
        assert_eq!(p.to_string(), "constraints[1].vertex");
        assert_eq!(locate(TEXT, &p), Some((5, 21)));
        assert_eq!(
            locate(TEXT, &JsonPath::parse("constraints[1]")),
            Some((5, 5))
        );
        assert_eq!(locate(TEXT, &JsonPath::parse("a")), Some((2, 8)));
        assert_eq!(locate(TEXT, &JsonPath::parse("constraints[7]")), None);
        assert_eq!(locate(TEXT, &JsonPath::parse("nope")), None);
        assert_eq!(locate("{ broken", &JsonPath::parse("a")), None);
    }

    #[test]
    fn finds_the_value_an_offset_lies_in() {
        let at = |needle: &str| path_at(TEXT, TEXT.find(needle).unwrap()).to_string();
        assert_eq!(at("12"), "constraints[1].vertex");
        assert_eq!(at("0 }"), "constraints[0].vertex");
        assert_eq!(at("1,"), "a");
        // between an array's elements, in an object's braces, past a value: the container
        assert_eq!(at("    {   \"vertex\""), "constraints");
        assert_eq!(at("{   \"vertex\""), "constraints[1]");
        assert_eq!(at(" }\n  ]"), "constraints[1]");
        assert_eq!(path_at(TEXT, TEXT.len() - 1).to_string(), "");
        // strings holding brackets and escaped quotes end at their own quote
        let text = "{\"s\": \"a}\\\"]\", \"t\": [1, [2, 3]]}";
        assert_eq!(path_at(text, text.find('a').unwrap()).to_string(), "s");
        assert_eq!(path_at(text, text.find('3').unwrap()).to_string(), "t[1][1]");
        assert_eq!(path_at(text, text.find("]]").unwrap()).to_string(), "t[1]");
        assert_eq!(path_at("{ broken", 3).to_string(), "");
    }
}
