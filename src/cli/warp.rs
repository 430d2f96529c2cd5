//! `flexcurve warp SCENE_OR_RESULT.json IMAGE.png --width W -o OUT.png`:
//! lays the image along the scene's rest curve (its horizontal centre line on
//! the curve, its height across a ribbon `W` world units wide) and draws it
//! on the curve's current state (the file's `state` when it has one, else the
//! rest shape) as an RGBA PNG, transparent outside the ribbon.

use std::path::PathBuf;
use std::time::Instant;

use super::CliResult;
use crate::scene::write_atomic;
use crate::solver::{Solver, Step};
use crate::warp::{Resolution, Ribbon, View, encode_png, load_texture, render};

/// Largest canvas side drawn without complaint, in pixels.
const MAX_SIDE: u32 = 16384;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene or result whose curve carries the image.
    pub scene: PathBuf,
    /// The image to lay along the curve (PNG).
    pub image: PathBuf,
    /// Width of the ribbon across the curve, in world units: the image's
    /// height spans it, its top row on the left of the curve's direction.
    #[arg(long, allow_negative_numbers = true)]
    pub width: f64,
    /// Where to write the PNG.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Pixels per world unit (default: the image's own, its width over the
    /// curve's rest length, so that the rest state reproduces the image).
    #[arg(long)]
    pub scale: Option<f64>,
    /// Transparent margin around the ribbon, in pixels.
    #[arg(long, default_value_t = 8)]
    pub margin: u32,
    /// Solve the scene's constraints and loads first (as `flexcurve solve`)
    /// and draw the equilibrium.
    #[arg(long)]
    pub solve: bool,
    /// Draw the rest shape, ignoring the file's state.
    #[arg(long, conflicts_with = "solve")]
    pub rest: bool,
    /// Grid columns along the curve, at least (default: one every four image
    /// pixels, at least 16; corners always have one).
    #[arg(long)]
    pub columns: Option<usize>,
    /// Grid rows across the ribbon (default: one every 8 image pixels,
    /// 2 to 64).
    #[arg(long)]
    pub rows: Option<usize>,
    /// Print the canvas size, the mesh size and the time taken to standard
    /// error.
    #[arg(long)]
    pub stats: bool,
}

pub fn run(args: &Args) -> CliResult {
    let (scene, loaded) = super::open_scene(&args.scene)?;
    let problem = &loaded.problem;
    let state = if args.rest {
        crate::model::State::rest(&problem.curve)
    } else if args.solve {
        let mut solver = Solver::for_problem(problem)?;
        let start_loads = if scene.state.is_some() { problem.loads.as_slice() } else { &[] };
        solver
            .solve(Step {
                from: &loaded.state,
                from_loads: start_loads,
                constraints: &problem.constraints,
                loads: &problem.loads,
            })?
            .state
    } else {
        loaded.state.clone()
    };
    let texture = load_texture(&args.image)?;
    let (w, h) = (texture.width(), texture.height());
    let default = Resolution::for_image(w, h);
    let resolution = Resolution { columns: args.columns.unwrap_or(default.columns), rows: args.rows.unwrap_or(default.rows) };
    let ribbon = Ribbon::with_resolution(&problem.curve, args.width, w, h, resolution)?;
    let start = Instant::now();
    let mesh = ribbon.deformed_mesh(&state)?;
    let meshed = start.elapsed();
    let scale = args.scale.unwrap_or(w as f64 / problem.curve.length());
    let bounds = mesh.bounds().expect("a mesh has vertices");
    let view = View::around(bounds, scale, args.margin)?;
    if view.width() > MAX_SIDE || view.height() > MAX_SIDE {
        return Err(super::fail(format!(
            "the picture would be {}x{} pixels (more than {MAX_SIDE} on a side): pass a smaller --scale",
            view.width(),
            view.height()
        )));
    }
    let canvas = render(&texture, &mesh, &view);
    let drawn = start.elapsed();
    let png = encode_png(&canvas)?;
    write_atomic(&args.out, &png)?;
    if args.stats {
        eprintln!(
            "warp: {}x{} image on {} vertices, mesh {} x {} cells, canvas {}x{} pixels; mesh {:.2} ms, mesh + drawing {:.2} ms",
            w,
            h,
            problem.curve.vertex_count(),
            mesh.columns - 1,
            mesh.per_column - 1,
            canvas.width,
            canvas.height,
            meshed.as_secs_f64() * 1e3,
            drawn.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
