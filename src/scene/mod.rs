//! The scene file format (versioned JSON) and its conversion to and from the
//! model. This is the only place that knows about serde_json; the model and
//! solver never see a file.
//!
//! The core fields are a contract that users' scripts rely on:
//! `version`, `curve.points`, `curve.closed`, `material.{E,G,A,I,theory}`,
//! `model`, `constraints[].{vertex,fix,position,theta}`,
//! `loads[].{vertex,force,moment}`, and in results `state.{points,theta}` and
//! `report.{converged,iterations,residual}`. Beside them this module adds
//! curves given by a shape and a vertex count ([`shape`]) and single-axis
//! prescriptions (`constraints[].x`, `constraints[].y`).
//!
//! Conventions: lengths in the scene's own units, angles in radians,
//! counter-clockwise positive, y up.
//!
//! Unknown fields: at the top level they are kept (in [`Scene::extra`]) and
//! written back on save, so tools can store their own data there. Inside the
//! objects the program interprets (`curve`, `material`, `constraints[]`,
//! `loads[]`, `state`) an unknown field is refused with its line and column:
//! a misspelt `"postion"` must not silently drop a constraint. `report` is
//! output only and keeps unknown fields.

pub mod format;
pub mod locate;
pub mod shape;

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

pub use locate::{JsonPath, locate};
pub use shape::{ShapeKind, ShapeParams};

use crate::model::{
    Constraints, Curve, Dof, Load, Material, ModelError, ModelKind, Point, Problem, State, Theory,
    Vector,
};
use crate::solver::Report;

/// Why a scene could not be read, built or written.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    /// The text is not JSON, or a value has the wrong type.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        line: usize,
        column: usize,
        message: String,
    },
    /// A value is well-formed JSON but not acceptable; `path` names it
    /// (`constraints[1].vertex`) and `position` is its line and column when
    /// the scene was read from text.
    #[error("{}", at_message(.position, .path, .message))]
    At {
        path: String,
        position: Option<(usize, usize)>,
        message: String,
    },
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Model(#[from] ModelError),
}

fn at_message(position: &Option<(usize, usize)>, path: &str, message: &str) -> String {
    let place = if path.is_empty() {
        String::new()
    } else {
        format!("{path}: ")
    };
    match position {
        Some((l, c)) => format!("line {l}, column {c}: {place}{message}"),
        None => format!("{place}{message}"),
    }
}

impl SceneError {
    fn at(path: JsonPath, message: impl Into<String>) -> SceneError {
        SceneError::At {
            path: path.to_string(),
            position: None,
            message: message.into(),
        }
    }

    /// Adds the line and column of the offending value in `text` (the text
    /// the scene was parsed from), when the error names a path.
    pub fn locate_in(self, text: &str) -> SceneError {
        match self {
            SceneError::At {
                path,
                position: None,
                message,
            } => {
                // (a missing field, `curve.to`, at the object that lacks it)
                let mut at = JsonPath::parse(&path);
                let mut position = locate(text, &at);
                while position.is_none() && at.0.pop().is_some() && !at.0.is_empty() {
                    position = locate(text, &at);
                }
                SceneError::At {
                    path,
                    position,
                    message,
                }
            }
            e => e,
        }
    }

    /// The line and column the error points at, if any.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            SceneError::Syntax { line, column, .. } => Some((*line, *column)),
            SceneError::At { position, .. } => *position,
            _ => None,
        }
    }
}

/// The current format version.
pub const VERSION: u32 = 1;

/// A scene as written in its file. Building it ([`Scene::build`]) validates
/// it into the model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Scene {
    pub version: u32,
    pub curve: CurveSpec,
    #[serde(default)]
    pub material: MaterialSpec,
    #[serde(default = "default_model")]
    pub model: String,
    #[serde(default)]
    pub constraints: Vec<ConstraintSpec>,
    #[serde(default)]
    pub loads: Vec<LoadSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<StateSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<ReportSpec>,
    /// Top-level fields this program does not interpret, kept as written.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
    /// The text the scene was parsed from, so that [`Scene::build`] can
    /// give the line and column of a field it refuses. Never written, and
    /// ignored by `==`.
    #[serde(skip)]
    source: Source,
}

/// The text a scene was parsed from (shared by clones). Equal to every
/// other: two scenes are equal by their fields, wherever they came from.
#[derive(Clone, Default)]
struct Source(Option<std::sync::Arc<str>>);

impl PartialEq for Source {
    fn eq(&self, _: &Source) -> bool {
        true
    }
}

impl std::fmt::Debug for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(t) => write!(f, "Source({} bytes)", t.len()),
            None => f.write_str("Source(none)"),
        }
    }
}

fn default_model() -> String {
    "nonlinear".into()
}

/// The rest shape: either explicit `points` (and `closed`), or a `shape`
/// with a vertex count and its parameters (see [`shape`]).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CurveSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<ShapeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periods: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sides: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tips: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outer: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turns: Option<f64>,
}

impl CurveSpec {
    /// A curve given by explicit points.
    pub fn from_points(points: &[Point], closed: bool) -> Self {
        CurveSpec {
            points: Some(points.iter().map(|p| [p.x, p.y]).collect()),
            closed: Some(closed),
            ..Default::default()
        }
    }

    /// A curve given by a shape; set the shape's parameters on the result.
    pub fn from_shape(shape: ShapeKind, vertices: usize) -> Self {
        CurveSpec {
            shape: Some(shape),
            vertices: Some(vertices),
            ..Default::default()
        }
    }

    /// The shape parameters as set in this spec.
    pub fn params(&self) -> ShapeParams {
        ShapeParams {
            from: self.from,
            to: self.to,
            center: self.center,
            radius: self.radius,
            start: self.start,
            end: self.end,
            length: self.length,
            amplitude: self.amplitude,
            periods: self.periods,
            phase: self.phase,
            sides: self.sides,
            tips: self.tips,
            outer: self.outer,
            inner: self.inner,
            rotation: self.rotation,
            turns: self.turns,
        }
    }

    /// The rest polyline and whether it is closed, sampling the shape if the
    /// curve is given by one. Errors name the field at fault.
    pub fn resolve(&self) -> Result<(Vec<Point>, bool), SceneError> {
        let path = JsonPath::root().key("curve");
        let params = self.params().present();
        match (&self.points, self.shape) {
            (Some(_), Some(_)) => Err(SceneError::at(
                path.key("shape"),
                "give either `points` or a `shape` with `vertices`, not both",
            )),
            (None, None) => Err(SceneError::at(
                path,
                "the curve needs `points` ([[x, y], ...]) or a `shape` (one of line, arc, circle, sine, \
                 polygon, star, spiral) with `vertices`",
            )),
            (Some(points), None) => {
                if let Some(name) = params.first() {
                    return Err(SceneError::at(
                        path.key(name),
                        format!(
                            "`{name}` is a shape parameter, but the curve is given by `points`: remove it"
                        ),
                    ));
                }
                if self.vertices.is_some() {
                    return Err(SceneError::at(
                        path.key("vertices"),
                        "`vertices` goes with a `shape`; with explicit `points` the count is the number of points",
                    ));
                }
                Ok((
                    points.iter().map(|p| Point::new(p[0], p[1])).collect(),
                    self.closed.unwrap_or(false),
                ))
            }
            (None, Some(kind)) => {
                let vertices = self.vertices.ok_or_else(|| {
                    SceneError::at(
                        path.key("vertices"),
                        format!("a {} needs `vertices` (how many)", kind.name()),
                    )
                })?;
                if let Some(c) = self.closed
                    && c != kind.closed()
                {
                    let what = if kind.closed() { "closed" } else { "open" };
                    return Err(SceneError::at(
                        path.key("closed"),
                        format!(
                            "a {} is always {what}: remove `closed` or set it to {}",
                            kind.name(),
                            kind.closed()
                        ),
                    ));
                }
                let pts = shape::sample(kind, vertices, &self.params())
                    .map_err(|e| SceneError::at(path.key(e.field), e.message))?;
                Ok((pts, kind.closed()))
            }
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    #[serde(rename = "E", default = "one")]
    pub e: f64,
    #[serde(rename = "G", default = "one")]
    pub g: f64,
    #[serde(rename = "A", default = "three")]
    pub a: f64,
    #[serde(rename = "I", default = "one")]
    pub i: f64,
    #[serde(default = "default_theory")]
    pub theory: String,
}

fn one() -> f64 {
    1.0
}
fn three() -> f64 {
    3.0
}
fn default_theory() -> String {
    "euler-bernoulli".into()
}

impl Default for MaterialSpec {
    fn default() -> Self {
        MaterialSpec::from(&Material::default())
    }
}

impl From<&Material> for MaterialSpec {
    fn from(m: &Material) -> Self {
        MaterialSpec {
            e: m.e,
            g: m.g,
            a: m.a,
            i: m.i,
            theory: m.theory.name().into(),
        }
    }
}

/// Prescriptions on one vertex. `fix` holds the named dofs at their value in
/// the starting state (the scene's `state` if present, else the rest shape);
/// `position`, `x`, `y` and `theta` prescribe values.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    pub vertex: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fix: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub vertex: usize,
    #[serde(default)]
    pub force: [f64; 2],
    #[serde(default)]
    pub moment: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StateSpec {
    pub points: Vec<[f64; 2]>,
    pub theta: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReportSpec {
    pub converged: bool,
    pub iterations: usize,
    pub residual: f64,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// A scene turned into the model: the problem and the state to start from
/// (the scene's `state` if it has one, else the rest shape).
#[derive(Clone, Debug)]
pub struct Loaded {
    pub problem: Problem,
    pub state: State,
}

pub fn parse_model(name: &str) -> Result<ModelKind, SceneError> {
    ModelKind::ALL.into_iter().find(|m| m.name() == name).ok_or_else(|| {
        SceneError::at(
            JsonPath::root().key("model"),
            format!("unknown model \"{name}\": expected \"nonlinear\", \"corotational\" or \"linear\""),
        )
    })
}

pub fn parse_theory(name: &str) -> Result<Theory, SceneError> {
    match name {
        "euler-bernoulli" => Ok(Theory::EulerBernoulli),
        "timoshenko" => Ok(Theory::Timoshenko),
        _ => Err(SceneError::at(
            JsonPath::root().key("material").key("theory"),
            format!("unknown theory \"{name}\": expected \"euler-bernoulli\" or \"timoshenko\""),
        )),
    }
}

pub fn parse_dof(name: &str) -> Result<Dof, SceneError> {
    Dof::ALL.into_iter().find(|d| d.name() == name).ok_or_else(|| {
        SceneError::Invalid(format!("unknown degree of freedom \"{name}\" in \"fix\": expected \"x\", \"y\" or \"theta\""))
    })
}

/// Whether two paths name the same file, whether or not it exists yet:
/// through another spelling, a symbolic link (one to a file not made yet
/// too), or (where both exist, on Unix) a hard link.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return (x.dev(), x.ino()) == (y.dev(), y.ino());
    }
    fn resolved(p: &Path, links: usize) -> Option<std::path::PathBuf> {
        if let Ok(c) = std::fs::canonicalize(p) {
            return Some(c);
        }
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        // (a link to a file not made yet: where a write through it goes)
        if let Ok(target) = std::fs::read_link(p)
            && links < 16
        {
            return resolved(&dir.join(target), links + 1);
        }
        Some(std::fs::canonicalize(dir).ok()?.join(p.file_name()?))
    }
    match (resolved(a, 0), resolved(b, 0)) {
        (Some(a), Some(b)) => a == b,
        _ => a == b,
    }
}

/// Turns serde_json's message about `text` into one a user can act on:
/// the position goes to the error's own fields, an empty text and a text
/// that is not an object say so, and number troubles get a hint.
fn syntax_error(e: serde_json::Error, text: &str) -> SceneError {
    if text.trim().is_empty() {
        return SceneError::Invalid("the file is empty: a scene is a JSON object, {\"version\": 1, \"curve\": ...} (see the README's scene format)".into());
    }
    let mut message = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    if let Some(stripped) = message.strip_suffix(&suffix) {
        message = stripped.to_string();
    }
    // The text from the error's position on (serde_json's column counts
    // bytes from 1 and stops on the offending character, or just past it).
    // (and all the text before it: a pair may be written one number a line)
    let line_start: usize = text.split_inclusive('\n').take(e.line().saturating_sub(1)).map(str::len).sum();
    let line = text[line_start..].lines().next().unwrap_or("");
    let at = e.column().saturating_sub(1);
    let rest = line.get(at..).unwrap_or("");
    let before = text.get(..line_start + at.min(line.len())).unwrap_or("");
    let not_a_number = ["nan", "infinity", "-infinity", "inf", "-inf", "-nan"]
        .iter()
        .any(|w| rest.get(..w.len()).is_some_and(|r| r.eq_ignore_ascii_case(w)) || rest.get(1..w.len() + 1).is_some_and(|r| r.eq_ignore_ascii_case(w)));
    if let Some(kind) = message.strip_prefix("invalid type: ").and_then(|m| m.strip_suffix(", expected struct Scene")) {
        let kind = if kind == "sequence" { "a list" } else { kind };
        message = format!("the file holds {kind}, not a scene: a scene is a JSON object, {{\"version\": 1, \"curve\": ...}}");
    } else if (message.contains("expected value") || message.contains("invalid number")) && not_a_number {
        message.push_str(": JSON has no NaN or Infinity, every number must be finite");
    } else if message.contains("number out of range") {
        message.push_str(": numbers must be finite, and this one overflows to infinity");
    } else if message.contains("invalid type: string") && message.contains("expected f64") {
        message.push_str(": write numbers without quotes (JSON has no NaN or Infinity)");
    } else if message.contains("invalid type: string") && (message.contains("expected usize") || message.contains("expected u32")) {
        message.push_str(": write numbers without quotes");
    } else if message.contains("invalid type: floating point") && message.contains("usize") {
        message.push_str(": vertex indices and counts are whole numbers");
    } else if message.contains("invalid value: integer") && message.contains("usize") {
        message.push_str(": vertex indices and counts cannot be negative");
    } else if let Some(field) = message.strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')).filter(|f| ["version", "curve"].contains(f)) {
        // (a required top-level field misspelt, `"Curve"`: the scene keeps
        // it, unread, and serde_json says only that `curve` is missing)
        let top: Option<serde_json::Map<String, Value>> = serde_json::from_str(text).ok();
        if let Some(key) = top.iter().flat_map(|m| m.keys()).find(|k| k.as_str() != field && resembles(k, field)) {
            message.push_str(&format!(" (the scene has `{key}`: did you mean `{field}`?)"));
        }
    } else if message == "trailing characters" && before.trim_end().ends_with(',') {
        // (serde_json's word for a third number in a fixed pair)
        message = "a third number: a point, position or force is a pair, [x, y]".into();
    }
    // (Rust's names of number types mean nothing to a user)
    for (rust, plain) in [
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected u32", "expected a whole number, 0 or more"),
        ("expected f64", "expected a number"),
        ("expected a sequence", "expected a list, [...]"),
    ] {
        message = message.replace(rust, plain);
    }
    // The field the error is in, as a build error names it (`curve.shape:`):
    // found from the byte serde_json stopped at, in JSON that parses.
    // (a list or object of the wrong type is reported before it is read,
    // at the colon, comma or space before it: the value is the next one)
    let mut offset = line_start + at;
    while text.as_bytes().get(offset).is_some_and(|b| b.is_ascii_whitespace() || matches!(b, b':' | b',')) {
        offset += 1;
    }
    let path = locate::path_at(text, offset.min(text.len().saturating_sub(1)));
    // (serde_json points at the last character it read, column 0 before
    // the first; a value of the wrong type is pointed at where it starts,
    // as a build error's is, an unknown or missing field where serde_json
    // read its name or the object's end)
    let mut position = (e.line(), locate::char_column(line, e.column()));
    if !path.0.is_empty() {
        let about_the_value = !message.starts_with("unknown field") && !message.starts_with("missing field");
        if about_the_value && let Some(start) = locate(text, &path) {
            position = start;
        }
        message = format!("{path}: {message}");
    }
    SceneError::Syntax {
        line: position.0,
        column: position.1,
        message,
    }
}

impl Scene {
    /// A scene of a curve with default material and model, no constraints.
    pub fn new(curve: CurveSpec) -> Self {
        Scene {
            version: VERSION,
            curve,
            material: MaterialSpec::default(),
            model: default_model(),
            constraints: Vec::new(),
            loads: Vec::new(),
            state: None,
            report: None,
            extra: Map::new(),
            source: Source::default(),
        }
    }

    /// Parses a scene; syntax and type errors carry the line and column.
    /// The scene remembers its text, so that errors of a later
    /// [`Scene::build`] carry their line and column too.
    pub fn parse(text: &str) -> Result<Scene, SceneError> {
        let text = without_bom(text);
        let mut scene: Scene = serde_json::from_str(text).map_err(|e| syntax_error(e, text))?;
        if scene.version != VERSION {
            return Err(SceneError::at(
                JsonPath::root().key("version"),
                format!(
                    "unsupported scene version {}: this flexcurve reads version {VERSION}",
                    scene.version
                ),
            )
            .locate_in(text));
        }
        scene.source = Source(Some(text.into()));
        Ok(scene)
    }

    /// Parses raw bytes, refusing text that is not UTF-8 with the position
    /// of the first bad byte.
    pub fn parse_bytes(bytes: &[u8]) -> Result<Scene, SceneError> {
        Scene::parse(utf8(bytes)?)
    }

    /// Parses and builds, every error located in the text.
    pub fn read(text: &str) -> Result<(Scene, Loaded), SceneError> {
        let text = without_bom(text);
        let scene = Scene::parse(text)?;
        let loaded = scene.build().map_err(|e| e.locate_in(text))?;
        Ok((scene, loaded))
    }

    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Scene::parse_bytes(&bytes)
    }

    /// Reads, parses and builds a scene file, every error located in the text.
    pub fn open(path: &Path) -> Result<(Scene, Loaded), SceneError> {
        let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Scene::read(utf8(&bytes)?)
    }

    /// The top-level fields kept unread that look like a misspelt field of
    /// the format (`constraint`, `modle`, `Loads`), each with the field it
    /// resembles: a scene keeps fields it does not know, so such a typo
    /// would drop constraints or loads without a word.
    pub fn near_misses(&self) -> Vec<(String, &'static str)> {
        const FIELDS: [&str; 8] = ["version", "curve", "material", "model", "constraints", "loads", "state", "report"];
        self.extra
            .keys()
            .filter_map(|k| {
                FIELDS.into_iter().find(|f| resembles(k, f)).map(|f| (k.clone(), f))
            })
            .collect()
    }

    /// Angles that look like degrees where radians are read: an arc that
    /// sweeps more than a turn, a shape turned by more than one, a
    /// prescribed rotation of more than two turns in a scene without a
    /// state (loops and twists of a turn or two are real, and the editor's
    /// saved results may roll further; `"end": 90` for a quarter arc made a
    /// 10-vertex arc of 14 turns without a word). Each as a message naming
    /// the field.
    pub fn angle_slips(&self) -> Vec<String> {
        let turns = |a: f64| a.abs() / std::f64::consts::TAU;
        let radians = "angles are in radians (90 degrees is 1.5708)";
        let mut out = Vec::new();
        let c = &self.curve;
        if c.shape == Some(ShapeKind::Arc)
            && let Some(end) = c.end
        {
            let start = c.start.unwrap_or(0.0);
            // (a full circle written with rounded numbers, 0 to 6.2832, is no slip)
            if turns(end - start) > 1.0 + 1e-3 {
                out.push(format!("curve: the arc sweeps {:.1} turns (start {start}, end {end}): {radians}", turns(end - start)));
            }
        }
        if let Some(r) = c.rotation.filter(|&r| turns(r) > 1.0 + 1e-3) {
            out.push(format!("curve.rotation {r} is {:.1} turns: {radians}", turns(r)));
        }
        // (not in a saved result, with a state: the editor's twists roll a
        // rod up past two turns, the paper's figure 3 among them)
        if self.state.is_none() {
            for (i, t) in self.constraints.iter().enumerate().filter_map(|(i, c)| c.theta.map(|t| (i, t))) {
                if turns(t) > 2.0 {
                    out.push(format!("constraints[{i}].theta {t} is {:.1} turns: {radians}", turns(t)));
                }
            }
        }
        out
    }

    /// Pretty, compact JSON (see [`format`]), fields in a fixed order, ending
    /// with a newline. The same scene always gives the same bytes.
    pub fn to_json(&self) -> String {
        let value = serde_json::to_value(self).unwrap_or(Value::Null);
        format::to_string(&value)
    }

    /// Writes the scene atomically: a temporary file beside the target,
    /// flushed, then renamed over it, so a crash never leaves a truncated file.
    pub fn save_atomic(&self, path: &Path) -> Result<(), SceneError> {
        write_atomic(path, self.to_json().as_bytes())
    }

    /// Builds the model: validated curve, material, constraints and loads,
    /// and the starting state. `fix` holds dofs at their starting value.
    /// Errors name the offending field, and for a scene parsed from text
    /// ([`Scene::parse`], [`Scene::load`]) give its line and column as long
    /// as the scene is still what the text says (a scene changed since has
    /// no text to point into, and its errors only name the field).
    pub fn build(&self) -> Result<Loaded, SceneError> {
        self.build_unlocated().map_err(|e| match &self.source.0 {
            Some(text) if e.position().is_none() && self.is_parsed_from(text) => e.locate_in(text),
            _ => e,
        })
    }

    /// Whether `text` still parses to this scene (checked only when an error
    /// is to be located: fields are public and may have changed).
    fn is_parsed_from(&self, text: &str) -> bool {
        serde_json::from_str::<Scene>(text).is_ok_and(|parsed| parsed == *self)
    }

    fn build_unlocated(&self) -> Result<Loaded, SceneError> {
        let root = JsonPath::root();
        let (points, closed) = self.curve.resolve()?;
        let from_points = self.curve.points.is_some();
        let curve_path = root.key("curve");
        let curve = Curve::new(points, closed).map_err(|e| {
            let at = |i: usize| {
                if from_points {
                    curve_path.key("points").index(i)
                } else {
                    curve_path.clone()
                }
            };
            match &e {
                ModelError::TooFewVertices { .. } => SceneError::at(
                    if from_points {
                        curve_path.key("points")
                    } else {
                        curve_path.key("vertices")
                    },
                    e.to_string(),
                ),
                ModelError::ZeroLengthSegment { to, .. } => SceneError::at(at(*to), e.to_string()),
                _ => SceneError::at(curve_path.clone(), e.to_string()),
            }
        })?;

        let m = &self.material;
        let mat_path = root.key("material");
        for (name, value) in [("E", m.e), ("G", m.g), ("A", m.a), ("I", m.i)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SceneError::at(
                    mat_path.key(name),
                    format!("material constant {name} must be a positive number, found {value}"),
                ));
            }
        }
        let material = Material {
            e: m.e,
            g: m.g,
            a: m.a,
            i: m.i,
            theory: parse_theory(&m.theory)?,
        };
        let model = parse_model(&self.model)?;
        let count = curve.vertex_count();

        let state = match &self.state {
            Some(s) => {
                let sp = root.key("state");
                if s.points.len() != count {
                    return Err(SceneError::at(
                        sp.key("points"),
                        format!(
                            "the state has {} points but the curve has {count} vertices",
                            s.points.len()
                        ),
                    ));
                }
                if s.theta.len() != count {
                    return Err(SceneError::at(
                        sp.key("theta"),
                        format!(
                            "the state has {} rotations but the curve has {count} vertices",
                            s.theta.len()
                        ),
                    ));
                }
                let pts: Vec<Point> = s.points.iter().map(|p| Point::new(p[0], p[1])).collect();
                State::from_parts(&pts, &s.theta).map_err(|e| SceneError::at(sp, e.to_string()))?
            }
            None => State::rest(&curve),
        };

        let mut constraints = Constraints::new();
        for (i, c) in self.constraints.iter().enumerate() {
            let cp = root.key("constraints").index(i);
            if c.vertex >= count {
                return Err(SceneError::at(
                    cp.key("vertex"),
                    ModelError::VertexOutOfRange {
                        vertex: c.vertex,
                        count,
                        what: "constraint",
                    }
                    .to_string(),
                ));
            }
            let mut prescribed: Vec<(Dof, f64)> = Vec::new();
            for (j, name) in c.fix.iter().flatten().enumerate() {
                let dof = parse_dof(name)
                    .map_err(|e| SceneError::at(cp.key("fix").index(j), e.to_string()))?;
                // (a dof named twice is a typo, most likely for another one)
                if prescribed.iter().any(|&(d, _)| d == dof) {
                    return Err(SceneError::at(
                        cp.key("fix").index(j),
                        format!("\"{name}\" is named twice in \"fix\" (the dofs are \"x\", \"y\" and \"theta\")"),
                    ));
                }
                prescribed.push((dof, state.dof(c.vertex, dof)));
            }
            if let Some(p) = c.position {
                prescribed.push((Dof::X, p[0]));
                prescribed.push((Dof::Y, p[1]));
            }
            if let Some(x) = c.x {
                prescribed.push((Dof::X, x));
            }
            if let Some(y) = c.y {
                prescribed.push((Dof::Y, y));
            }
            if let Some(t) = c.theta {
                prescribed.push((Dof::Theta, t));
            }
            if prescribed.is_empty() {
                return Err(SceneError::at(
                    cp,
                    format!(
                        "the constraint on vertex {} prescribes nothing: give `fix`, `position`, `x`, `y` or `theta`",
                        c.vertex
                    ),
                ));
            }
            // (whether a `fix` on this vertex, here or in an earlier entry, names the dof)
            let fixes = |dof: &str| self.constraints[..=i].iter().any(|e| e.vertex == c.vertex && e.fix.iter().flatten().any(|f| f == dof));
            for (dof, value) in prescribed {
                constraints.insert(c.vertex, dof, value).map_err(|e| {
                    let hint = match e {
                        ModelError::Contradictory { dof, .. } if fixes(dof) => {
                            " (`fix` holds a dof where the starting state has it; a prescribed value must agree, \
                             or drop one of the two)"
                        }
                        ModelError::Contradictory { .. } => " (drop one of the two)",
                        _ => "",
                    };
                    SceneError::at(cp.clone(), format!("{e}{hint}"))
                })?;
            }
        }
        if let Some((a, b)) = constraints.coincident_neighbours(count, curve.is_closed()) {
            // (named by the later of the constraints that hold the two)
            let positions = |c: &ConstraintSpec| c.position.is_some() || c.x.is_some() || c.y.is_some() || c.fix.iter().flatten().any(|d| d == "x" || d == "y");
            let i = self.constraints.iter().rposition(|c| (c.vertex == a || c.vertex == b) && positions(c)).unwrap_or(0);
            return Err(SceneError::at(root.key("constraints").index(i), ModelError::CoincidentConstraints { from: a, to: b }.to_string()));
        }

        let mut loads = Vec::with_capacity(self.loads.len());
        for (i, l) in self.loads.iter().enumerate() {
            if l.vertex >= count {
                return Err(SceneError::at(
                    root.key("loads").index(i).key("vertex"),
                    ModelError::VertexOutOfRange {
                        vertex: l.vertex,
                        count,
                        what: "load",
                    }
                    .to_string(),
                ));
            }
            loads.push(Load {
                vertex: l.vertex,
                force: Vector::new(l.force[0], l.force[1]),
                moment: l.moment,
            });
        }
        let problem = Problem {
            curve,
            material,
            model,
            constraints,
            loads,
        };
        problem.validate()?;
        Ok(Loaded { problem, state })
    }

    /// This scene with an equilibrium and the report of the solve that found
    /// it (a result). The rest shape stays in `curve` as written; reading the
    /// result back starts from `state`.
    pub fn with_result(&self, state: &State, report: Option<&Report>) -> Scene {
        let mut out = self.clone();
        out.state = Some(StateSpec {
            points: state.points().iter().map(|p| [p.x, p.y]).collect(),
            theta: state.thetas(),
        });
        out.report = report.map(|r| {
            let mut extra = Map::new();
            extra.insert("substeps".into(), r.substeps.into());
            extra.insert("energy".into(), finite_json(r.energy));
            ReportSpec {
                converged: r.converged,
                iterations: r.iterations,
                residual: r.residual,
                extra,
            }
        });
        out
    }

    /// This scene after an edit: material, model, constraints and loads taken
    /// from `problem` (constraints written as explicit values, so nothing
    /// depends on the starting state), the equilibrium `state` and its report.
    /// The curve is kept as written (a shape stays a shape) when it still
    /// gives `problem.curve`, else it is replaced by explicit points; unknown
    /// top-level fields are kept.
    pub fn edited(
        &self,
        problem: &Problem,
        state: Option<&State>,
        report: Option<&Report>,
    ) -> Scene {
        let mut out = self.clone();
        let same_curve = matches!(self.curve.resolve(), Ok((pts, closed))
            if closed == problem.curve.is_closed() && pts == problem.curve.points());
        if !same_curve {
            out.curve = CurveSpec::from_points(problem.curve.points(), problem.curve.is_closed());
        }
        out.material = MaterialSpec::from(&problem.material);
        out.model = problem.model.name().into();
        out.constraints = constraint_specs(&problem.constraints);
        out.loads = problem
            .loads
            .iter()
            .map(|l| LoadSpec {
                vertex: l.vertex,
                force: [l.force.x, l.force.y],
                moment: l.moment,
            })
            .collect();
        match state {
            Some(s) => out.with_result(s, report),
            None => {
                out.state = None;
                out.report = None;
                out
            }
        }
    }
}

/// Constraints as scene entries, one per vertex in vertex order: `position`
/// when both coordinates are held, else `x` or `y`, and `theta`.
pub fn constraint_specs(constraints: &Constraints) -> Vec<ConstraintSpec> {
    let mut out: Vec<ConstraintSpec> = Vec::new();
    for c in constraints.iter() {
        if out.last().is_none_or(|s| s.vertex != c.vertex) {
            out.push(ConstraintSpec {
                vertex: c.vertex,
                ..Default::default()
            });
        }
        if let Some(s) = out.last_mut() {
            match c.dof {
                Dof::X => s.x = Some(c.value),
                Dof::Y => s.y = Some(c.value),
                Dof::Theta => s.theta = Some(c.value),
            }
        }
    }
    for s in &mut out {
        if let (Some(x), Some(y)) = (s.x, s.y) {
            s.position = Some([x, y]);
            s.x = None;
            s.y = None;
        }
    }
    out
}

/// `text` without the byte-order mark some editors (on Windows) put first:
/// JSON has none, and serde_json took it for a stray value ("line 1, column
/// 1: expected value").
fn without_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

fn utf8(bytes: &[u8]) -> Result<&str, SceneError> {
    // (located in the text without its byte-order mark, as every other error)
    let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let good = &bytes[..e.valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        let last_line = good.rsplit(|&b| b == b'\n').next().unwrap_or(good);
        let column = String::from_utf8_lossy(last_line).chars().count() + 1;
        SceneError::Syntax {
            line,
            column,
            message: "the file is not UTF-8 text".into(),
        }
    })
}

fn finite_json(v: f64) -> Value {
    serde_json::Number::from_f64(v)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

/// Writes bytes atomically (temporary file in the same directory, fsync,
/// rename) where `path` is a regular file or nothing yet. A symbolic link
/// is followed: the file it points to is replaced and the link stays. An
/// existing file keeps its permissions (and, where allowed, its owner).
/// Anything else that exists there (a device such as `/dev/null`, a named
/// pipe) is written into as it is, not replaced; a directory is refused.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    use std::io::Write;
    let io = |source| SceneError::Io {
        path: path.display().to_string(),
        source,
    };
    let target = resolve_links(path).map_err(io)?;
    let existing = std::fs::metadata(&target).ok();
    if let Some(m) = &existing {
        if m.is_dir() {
            return Err(io(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory")));
        }
        if !m.is_file() {
            // (a device or a pipe: what is written goes to it)
            return write_into(&target, bytes).map_err(io);
        }
        // A file its owner made read-only, or one this process may not write,
        // is refused: the rename would replace it all the same (a newcomer's
        // `chmod 444` scene was saved over), where `cp` or a shell's `>`
        // would fail. (Tried by opening it to write, which changes nothing.)
        if m.permissions().readonly() {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                "is read-only (make it writable, or write to another file)",
            )));
        }
        // (the system's own reason otherwise: another owner's file, say)
        std::fs::OpenOptions::new().write(true).open(&target).map_err(io)?;
    }
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if let Some(m) = &existing {
            f.set_permissions(m.permissions())?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                // (only a privileged process may give a file away: elsewhere
                // the new file is the writer's, as any new file is)
                let _ = std::os::unix::fs::fchown(&f, Some(m.uid()), Some(m.gid()));
            }
        }
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Writes `bytes` into the device or pipe at `path`. A pipe nobody reads
/// is an error, not a wait: opening it without blocking fails then (an
/// editor waiting there would not even see a signal), and once open its
/// writes block again as usual.
fn write_into(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut options = std::fs::OpenOptions::new();
    options.write(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let mut f = options.open(path).map_err(|e| match e.raw_os_error() {
        #[cfg(unix)]
        Some(libc::ENXIO) => std::io::Error::other("a pipe that no process reads"),
        _ => e,
    })?;
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: fcntl on a descriptor this function owns.
        let flags = unsafe { libc::fcntl(f.as_raw_fd(), libc::F_GETFL) };
        if flags == -1 || unsafe { libc::fcntl(f.as_raw_fd(), libc::F_SETFL, flags & !libc::O_NONBLOCK) } == -1 {
            return Err(std::io::Error::last_os_error());
        }
    }
    f.write_all(bytes)
}

/// `path` with symbolic links followed to what they name (which need not
/// exist yet); at most 40 links, as the kernel allows.
fn resolve_links(path: &Path) -> std::io::Result<std::path::PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Whether the top-level key `key` looks like a misspelling of the field
/// `field`: the same name in another case, singular or plural, or two
/// letters swapped; one edit more for the long names (an edit from a short
/// one reaches words a tool may use: `mode`, `stats`, `repo`).
fn resembles(key: &str, field: &str) -> bool {
    let lower = key.to_lowercase();
    let swapped = lower.len() == field.len() && strsim::damerau_levenshtein(&lower, field) == 1 && strsim::levenshtein(&lower, field) == 2;
    let plural = lower.strip_suffix('s') == Some(field) || field.strip_suffix('s') == Some(lower.as_str());
    lower == field || swapped || plural || (field.len() >= 7 && strsim::damerau_levenshtein(&lower, field) <= 1)
}
