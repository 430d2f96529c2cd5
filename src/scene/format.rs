//! A deterministic, pretty but compact JSON writer for scenes.
//!
//! - Objects are written one field per line, indented by two spaces, except a
//!   small object (only scalars and arrays of scalars inside) that fits on the
//!   rest of the line, which is written inline: `{ "vertex": 0, "fix": ["x"] }`.
//! - Arrays of scalars and arrays of short scalar arrays (points) are filled
//!   into lines of at most [`WIDTH`] columns, so a curve of a thousand points
//!   takes a few hundred lines, not several thousand.
//! - Scalars are written by serde_json (shortest round-trip float digits), so
//!   every number reads back to the same `f64`; the same value always gives
//!   the same bytes.

use serde_json::Value;

/// The line width the writer fills to.
pub const WIDTH: usize = 100;

/// Writes `value` as pretty, compact JSON ending with a newline.
pub fn to_string(value: &Value) -> String {
    let mut out = String::new();
    write(&mut out, value, 0, 0, true);
    out.push('\n');
    out
}

fn scalar(v: &Value) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn is_flat(v: &Value) -> bool {
    match v {
        Value::Array(a) => a.iter().all(is_scalar),
        Value::Object(_) => false,
        _ => true,
    }
}

/// The one-line form of a scalar, flat array or small object; `None` when the
/// value nests deeper.
fn inline(v: &Value) -> Option<String> {
    match v {
        Value::Array(a) if a.iter().all(is_flat) => {
            let items: Vec<String> = a.iter().map(|x| inline(x).unwrap_or_default()).collect();
            Some(format!("[{}]", items.join(", ")))
        }
        Value::Array(_) => None,
        Value::Object(m) if m.is_empty() => Some("{}".into()),
        Value::Object(m) if m.values().all(is_flat) => {
            let items: Vec<String> = m
                .iter()
                .map(|(k, x)| {
                    format!(
                        "{}: {}",
                        scalar(&Value::String(k.clone())),
                        inline(x).unwrap_or_default()
                    )
                })
                .collect();
            Some(format!("{{ {} }}", items.join(", ")))
        }
        Value::Object(_) => None,
        _ => Some(scalar(v)),
    }
}

fn indent(out: &mut String, n: usize) {
    out.extend(std::iter::repeat_n(' ', n));
}

/// Writes `v` starting at column `col`, with nested lines indented by `ind`.
fn write(out: &mut String, v: &Value, ind: usize, col: usize, top: bool) {
    if !top
        && let Some(s) = inline(v)
        && col + s.len() <= WIDTH
    {
        out.push_str(&s);
        return;
    }
    match v {
        Value::Object(m) if !m.is_empty() => {
            out.push_str("{\n");
            let n = m.len();
            for (i, (k, x)) in m.iter().enumerate() {
                indent(out, ind + 2);
                let key = scalar(&Value::String(k.clone()));
                out.push_str(&key);
                out.push_str(": ");
                write(out, x, ind + 2, ind + 2 + key.len() + 2, false);
                if i + 1 < n {
                    out.push(',');
                }
                out.push('\n');
            }
            indent(out, ind);
            out.push('}');
        }
        Value::Array(a) if !a.is_empty() && a.iter().all(is_flat) => {
            // Fill lines with the inline items.
            out.push_str("[\n");
            let items: Vec<String> = a.iter().map(|x| inline(x).unwrap_or_default()).collect();
            let mut line_len = 0;
            for (i, s) in items.iter().enumerate() {
                let piece = if i + 1 < items.len() {
                    format!("{s},")
                } else {
                    s.clone()
                };
                if line_len > 0 && ind + 2 + line_len + 1 + piece.len() > WIDTH {
                    out.push('\n');
                    line_len = 0;
                }
                if line_len == 0 {
                    indent(out, ind + 2);
                } else {
                    out.push(' ');
                    line_len += 1;
                }
                out.push_str(&piece);
                line_len += piece.len();
            }
            out.push('\n');
            indent(out, ind);
            out.push(']');
        }
        Value::Array(a) if !a.is_empty() => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                indent(out, ind + 2);
                write(out, x, ind + 2, ind + 2, false);
                if i + 1 < a.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            indent(out, ind);
            out.push(']');
        }
        _ => out.push_str(&inline(v).unwrap_or_else(|| scalar(v))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn small_things_inline_long_arrays_fill_lines() {
        let pts: Vec<[f64; 2]> = (0..40).map(|i| [i as f64, 0.5]).collect();
        let v = json!({
            "version": 1,
            "curve": { "points": pts, "closed": false },
            "material": { "E": 1.0, "theory": "euler-bernoulli" },
            "constraints": [ { "vertex": 0, "fix": ["x", "y"] } ],
            "empty": [],
        });
        let s = to_string(&v);
        assert!(
            s.contains("\"material\": { \"E\": 1.0, \"theory\": \"euler-bernoulli\" }"),
            "{s}"
        );
        assert!(
            s.contains("    { \"vertex\": 0, \"fix\": [\"x\", \"y\"] }"),
            "{s}"
        );
        assert!(s.contains("\"empty\": []"), "{s}");
        for line in s.lines() {
            assert!(line.len() <= WIDTH, "{line}");
        }
        assert!(s.contains("[0.0, 0.5], [1.0, 0.5],"), "{s}");
        let back: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
        assert!(s.ends_with("}\n"));
    }

    #[test]
    fn floats_round_trip_exactly() {
        let xs = [0.1 + 0.2, 1e-300, -123456.789e10, std::f64::consts::PI];
        let v = json!({ "x": xs });
        let back: Value = serde_json::from_str(&to_string(&v)).unwrap();
        let ys: Vec<f64> = back["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(ys, xs);
    }
}
