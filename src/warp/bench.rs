//! The warping benchmark of issue 6: a 1024 x 256 image on a 1,000-vertex
//! curve, for `flexcurve bench` to time.

use super::{Canvas, Mesh, Ribbon, Texture, View, paisley, render};
use crate::model::{Curve, Point, State};

/// Everything a warp needs, built once: time [`BenchCase::run`].
#[derive(Clone, Debug)]
pub struct BenchCase {
    pub texture: Texture,
    pub ribbon: Ribbon,
    pub state: State,
    pub view: View,
}

/// Vertices of the benchmark curve, and size of its image.
pub const BENCH_VERTICES: usize = 1000;
pub const BENCH_IMAGE: (u32, u32) = (1024, 256);

/// A [`paisley`] strip of 1024 x 256 pixels on a straight rest curve of
/// 1,000 vertices (length 1000, ribbon width 250: the image's own aspect),
/// in an S-shaped state whose tangent turns by
/// `theta(s) = sin(2 pi s / L)`, drawn at the image's own scale
/// (about 1000 x 600 pixels).
pub fn bench_case() -> BenchCase {
    let n = BENCH_VERTICES;
    let length = 1000.0;
    let ds = length / (n - 1) as f64;
    let rest: Vec<Point> = (0..n).map(|i| Point::new(i as f64 * ds, 0.0)).collect();
    let curve = Curve::new(rest, false).expect("a straight polyline is a valid curve");
    let turn = |s: f64| 1.0 * (2.0 * std::f64::consts::PI * s / length).sin();
    let mut points = vec![Point::origin()];
    for i in 1..n {
        // Each segment along the mean of its end tangents (midpoint rule).
        let a = (turn((i - 1) as f64 * ds) + turn(i as f64 * ds)) / 2.0;
        let p = points[i - 1] + crate::model::Vector::new(a.cos(), a.sin()) * ds;
        points.push(p);
    }
    let theta: Vec<f64> = (0..n).map(|i| turn(i as f64 * ds)).collect();
    let state = State::from_parts(&points, &theta).expect("finite state");
    let (w, h) = BENCH_IMAGE;
    let texture = Texture::from_canvas(&paisley(w, h));
    let ribbon = Ribbon::new(&curve, length * h as f64 / w as f64, w, h).expect("valid ribbon");
    let mesh = ribbon.deformed_mesh(&state).expect("the state fits");
    let bounds = mesh.bounds().expect("a mesh has points");
    let view = View::around(bounds, w as f64 / length, 8).expect("a finite view");
    BenchCase { texture, ribbon, state, view }
}

impl BenchCase {
    /// The deformed mesh of the benchmark state.
    pub fn mesh(&self) -> Mesh {
        self.ribbon.deformed_mesh(&self.state).expect("the state fits")
    }

    /// One warp: the deformed mesh, then the drawing.
    pub fn run(&self) -> Canvas {
        render(&self.texture, &self.mesh(), &self.view)
    }
}
