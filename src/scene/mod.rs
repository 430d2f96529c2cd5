//! The scene file format (versioned JSON) and its conversion to and from the
//! model. This is the only place that knows about serde_json; the model and
//! solver never see a file.
//!
//! The core fields are a contract that users' scripts rely on:
//! `version`, `curve.points`, `curve.closed`, `material.{E,G,A,I,theory}`,
//! `model`, `constraints[].{vertex,fix,position,theta}`,
//! `loads[].{vertex,force,moment}`, and in results `state.{points,theta}` and
//! `report.{converged,iterations,residual}`.

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::model::{Constraints, Curve, Dof, Load, Material, ModelError, ModelKind, Point, Problem, State, Theory, Vector};
use crate::solver::Report;

/// Why a scene could not be read, built or written.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("line {line}, column {column}: {message}")]
    Syntax { line: usize, column: usize, message: String },
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// The current format version.
pub const VERSION: u32 = 1;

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
    /// Fields this program does not interpret, kept as written.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

fn default_model() -> String {
    "nonlinear".into()
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurveSpec {
    pub points: Vec<[f64; 2]>,
    #[serde(default)]
    pub closed: bool,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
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
    #[serde(flatten)]
    pub extra: Map<String, Value>,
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
        MaterialSpec { e: 1.0, g: 1.0, a: 3.0, i: 1.0, theory: default_theory(), extra: Map::new() }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ConstraintSpec {
    pub vertex: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fix: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct LoadSpec {
    pub vertex: usize,
    #[serde(default)]
    pub force: [f64; 2],
    #[serde(default)]
    pub moment: f64,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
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
        SceneError::Invalid(format!("unknown model \"{name}\": expected \"nonlinear\", \"corotational\" or \"linear\""))
    })
}

pub fn parse_theory(name: &str) -> Result<Theory, SceneError> {
    match name {
        "euler-bernoulli" => Ok(Theory::EulerBernoulli),
        "timoshenko" => Ok(Theory::Timoshenko),
        _ => Err(SceneError::Invalid(format!(
            "unknown theory \"{name}\": expected \"euler-bernoulli\" or \"timoshenko\""
        ))),
    }
}

pub fn parse_dof(name: &str) -> Result<Dof, SceneError> {
    Dof::ALL.into_iter().find(|d| d.name() == name).ok_or_else(|| {
        SceneError::Invalid(format!("unknown degree of freedom \"{name}\" in \"fix\": expected \"x\", \"y\" or \"theta\""))
    })
}

fn point(p: [f64; 2]) -> Point {
    Point::new(p[0], p[1])
}

impl Scene {
    /// Parses a scene; syntax and type errors carry the line and column.
    pub fn parse(text: &str) -> Result<Scene, SceneError> {
        let scene: Scene = serde_json::from_str(text)
            .map_err(|e| SceneError::Syntax { line: e.line(), column: e.column(), message: e.to_string() })?;
        if scene.version != VERSION {
            return Err(SceneError::Invalid(format!(
                "unsupported scene version {}: this flexcurve reads version {VERSION}",
                scene.version
            )));
        }
        Ok(scene)
    }

    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneError::Io { path: path.display().to_string(), source })?;
        Scene::parse(&text)
    }

    /// Pretty JSON, fields in a fixed order, ending with a newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a scene always serialises");
        s.push('\n');
        s
    }

    /// Writes the scene atomically: a temporary file beside the target,
    /// flushed, then renamed over it, so a crash never leaves a truncated file.
    pub fn save_atomic(&self, path: &Path) -> Result<(), SceneError> {
        write_atomic(path, self.to_json().as_bytes())
    }

    /// Builds the model: validated curve, material, constraints and loads,
    /// and the starting state. `fix` holds dofs at their starting value.
    pub fn build(&self) -> Result<Loaded, SceneError> {
        let points: Vec<Point> = self.curve.points.iter().copied().map(point).collect();
        let curve = Curve::new(points, self.curve.closed)?;
        let m = &self.material;
        let material = Material { e: m.e, g: m.g, a: m.a, i: m.i, theory: parse_theory(&m.theory)? };
        material.validate()?;
        let model = parse_model(&self.model)?;
        let state = match &self.state {
            Some(s) => {
                let pts: Vec<Point> = s.points.iter().copied().map(point).collect();
                let st = State::from_parts(&pts, &s.theta)?;
                st.check_fits(&curve)?;
                st
            }
            None => State::rest(&curve),
        };
        let count = curve.vertex_count();
        let mut constraints = Constraints::new();
        for c in &self.constraints {
            if c.vertex >= count {
                return Err(ModelError::VertexOutOfRange { vertex: c.vertex, count, what: "constraint" }.into());
            }
            for name in c.fix.iter().flatten() {
                let dof = parse_dof(name)?;
                constraints.insert(c.vertex, dof, state.dof(c.vertex, dof))?;
            }
            if let Some(p) = c.position {
                constraints.insert(c.vertex, Dof::X, p[0])?;
                constraints.insert(c.vertex, Dof::Y, p[1])?;
            }
            if let Some(t) = c.theta {
                constraints.insert(c.vertex, Dof::Theta, t)?;
            }
        }
        let loads = self
            .loads
            .iter()
            .map(|l| Load { vertex: l.vertex, force: Vector::new(l.force[0], l.force[1]), moment: l.moment })
            .collect();
        let problem = Problem { curve, material, model, constraints, loads };
        problem.validate()?;
        Ok(Loaded { problem, state })
    }

    /// This scene with an equilibrium and the report of the solve that found it.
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
            ReportSpec { converged: r.converged, iterations: r.iterations, residual: r.residual, extra }
        });
        out
    }
}

fn finite_json(v: f64) -> Value {
    serde_json::Number::from_f64(v).map(Value::Number).unwrap_or(Value::Null)
}

/// Writes bytes atomically (temporary file in the same directory, fsync,
/// rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    use std::io::Write;
    let io = |source| SceneError::Io { path: path.display().to_string(), source };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
