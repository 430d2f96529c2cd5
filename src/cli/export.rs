//! `flexcurve export SCENE_OR_RESULT.json [-o OUT.svg] [--rest]
//! [--polyline | --smooth] [--no-pins] [--levels K] [--corner-angle DEG]`:
//! draws the curve as SVG: the deformed curve (the result's `state`, else the
//! rest shape) as polyline and smooth path, pins marked, the rest shape on
//! request. See [`crate::svg::export`].

use std::path::PathBuf;

use super::CliResult;
use crate::svg::{ExportOptions, export};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene or result to draw.
    pub scene: PathBuf,
    /// Where to write the SVG (standard output when omitted or `-`).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Also draw the rest shape (dashed grey).
    #[arg(long)]
    pub rest: bool,
    /// Draw only the polyline of the vertices.
    #[arg(long, conflicts_with = "smooth")]
    pub polyline: bool,
    /// Draw only the smooth (subdivided) curve.
    #[arg(long)]
    pub smooth: bool,
    /// Leave out the pin markers.
    #[arg(long)]
    pub no_pins: bool,
    /// Subdivision levels of the smooth curve (each doubles the segments).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=8))]
    pub levels: u32,
    /// Vertices where the rest curve turns by more than this many degrees
    /// stay sharp corners of the smooth curve.
    #[arg(long, default_value_t = 30.0)]
    pub corner_angle: f64,
}

pub fn run(args: &Args) -> CliResult {
    super::not_the_input(args.out.as_deref(), &args.scene, "the scene being drawn: the SVG would replace it")?;
    let (_, loaded) = super::open_scene(&args.scene)?;
    if !(args.corner_angle.is_finite() && args.corner_angle >= 0.0) {
        return Err(super::fail(
            "--corner-angle must be a non-negative number of degrees",
        ));
    }
    let options = ExportOptions {
        polyline: !args.smooth,
        smooth: !args.polyline,
        rest: args.rest,
        pins: !args.no_pins,
        levels: args.levels,
        corner_angle: args.corner_angle.to_radians(),
    };
    let svg = export(&loaded.problem, &loaded.state, &options);
    super::output(args.out.as_deref(), &svg)?;
    Ok(())
}
