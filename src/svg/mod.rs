//! SVG in and out: [`import`] reads a path of a drawing into a curve,
//! [`export`] draws a curve (rest and deformed, polyline and smooth, pins).
//! Conventions: SVG's y points down and a scene's up, so both directions
//! write `(x, -y)`; lengths stay in SVG user units.

pub mod export;
pub mod import;
pub mod transform;

pub use export::{ExportOptions, corners, export, rest_turning, smooth};
pub use import::{ImportOptions, Imported, import};

use crate::scene::{CurveSpec, Scene};

/// The id of the rest shape's path in an exported SVG (`--rest`), which
/// [`import`] passes over unless asked for it by id.
pub const REST_ID: &str = "rest-curve";

/// Why an SVG could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SvgError {
    #[error("not a well-formed SVG/XML document: {0}")]
    Xml(String),
    #[error("{0}")]
    NotFound(String),
    #[error("line {line}, column {column}: {message}")]
    Path {
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{0}")]
    Vertices(String),
}

/// Imports a path as a scene: explicit points, default material and model,
/// no constraints, and a top-level `source` field saying where it came from
/// (`{ "svg": name, "id": path id }`).
pub fn import_scene(
    svg: &str,
    source_name: &str,
    options: &ImportOptions,
) -> Result<(Scene, Imported), SvgError> {
    let imported = import(svg, options)?;
    let mut scene = Scene::new(CurveSpec::from_points(&imported.points, imported.closed));
    let mut source = serde_json::Map::new();
    source.insert("svg".into(), source_name.into());
    if let Some(id) = &imported.id {
        source.insert("id".into(), id.clone().into());
    }
    scene.extra.insert("source".into(), source.into());
    Ok((scene, imported))
}
