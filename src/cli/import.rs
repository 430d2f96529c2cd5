//! `flexcurve import DRAWING.svg --vertices N [--id ID] [--corner-angle DEG]
//! [--out SCENE.json]`: reads the first `<path>` of an SVG (or the one with
//! the given id) into a scene of N vertices, written to standard output or
//! to the file. See [`crate::svg::import`] for how the path is read.

use std::path::PathBuf;

use super::CliResult;
use crate::svg::{ImportOptions, import_scene};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The SVG file to read.
    pub svg: PathBuf,
    /// Vertices of the curve (at least 2 for an open path, 3 for a closed one).
    #[arg(long, short = 'n')]
    pub vertices: usize,
    /// The id of the path to read (default: the first <path> of the document).
    #[arg(long)]
    pub id: Option<String>,
    /// Joints of the path turning by more than this many degrees are sharp
    /// corners and become vertices.
    #[arg(long, default_value_t = 10.0)]
    pub corner_angle: f64,
    /// Where to write the scene (standard output when omitted or `-`).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args) -> CliResult {
    super::not_the_input(args.out.as_deref(), &args.svg, "the SVG being read: the scene would replace it")?;
    let name = args.svg.display().to_string();
    let bytes = std::fs::read(&args.svg).map_err(|e| super::fail(format!("{name}: {e}")))?;
    let text =
        std::str::from_utf8(&bytes).map_err(|_| super::fail(format!("{name}: not UTF-8 text")))?;
    if !(args.corner_angle.is_finite() && args.corner_angle >= 0.0) {
        return Err(super::fail(
            "--corner-angle must be a non-negative number of degrees",
        ));
    }
    let options = ImportOptions {
        vertices: args.vertices,
        id: args.id.clone(),
        corner_angle: args.corner_angle.to_radians(),
    };
    let file_name = args
        .svg
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or(name.clone());
    let (scene, imported) = import_scene(text, &file_name, &options)
        .map_err(|e| super::fail(format!("{name}: {e}")))?;
    // Check that the result is a valid scene before writing it.
    scene
        .build()
        .map_err(|e| super::fail(format!("{name}: the imported curve is not usable: {e}")))?;
    if imported.subpaths > 1 {
        eprintln!(
            "note: the path has {} subpaths; imported the first",
            imported.subpaths
        );
    }
    let json = scene.to_json();
    super::output(args.out.as_deref(), &json)?;
    Ok(())
}
