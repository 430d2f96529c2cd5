//! Deforming an image with the curve's centre line (the paper's figure 9):
//! a grid mesh around the curve is bound to the curve's local frames, follows
//! them as the curve deforms, and carries the image as a texture.
//!
//! This module is headless: the mapping ([`Ribbon`], [`Mesh`]) and the
//! rasterizer ([`render`], [`sample_grid`]) work on plain RGBA buffers. Only
//! the conversions to and from the `image` crate ([`Texture::from_image`],
//! [`Canvas::to_image`], [`load_texture`], [`encode_png`]) need the `app`
//! feature.
//!
//! ## The mapping
//! An image of `w x h` pixels is laid along the rest curve, of length `L`:
//!
//! ```text
//!   image x in [0, w]  ->  arc length s = x L / w along the rest curve
//!   image y in [0, h]  ->  signed offset v = W/2 - y W / h across it
//! ```
//!
//! so the image's horizontal centre line follows the curve and its height
//! spans a ribbon of world width `W`; the image's top row (`v = +W/2`) is on
//! the left of the curve's direction (world y up).
//!
//! ## Frames
//! Each grid column is bound to a frame: a point of the curve and an angle.
//! Rest frames turn smoothly along the rest curve: a vertex `i` where the
//! rest polyline turns by `tau_i` spreads that turn linearly over the arc
//! lengths `[s_i - lambda_i, s_i + lambda_i]`, with
//! `lambda_i = max(W |tau_i| / 2, shorter adjacent segment)`. So at the vertex
//! itself the frame is the bisector of its two segments (shared by both, so
//! a corner cannot tear the image); on a finely sampled smooth curve this is
//! the linear interpolation of the vertices' bisectors; and at a sharp corner
//! the frame turns slowly enough that the inner side of the ribbon does not
//! fold (it would fold where `(W/2) dphi/ds >= 1`, and here
//! `(W/2) dphi/ds <= 1/2`, overlapping corners aside).
//!
//! In a state, each frame turns by the rotation of the cross-section there
//! since the rest. At a vertex it is the vertex's own unknown `theta_i`,
//! which is exactly that rotation in this model: the frame is
//! `(p_i, phi_i + theta_i)`. Inside a segment `(i, j)` of deformed chord
//! `d = p_j - p_i` (angle `gamma`, rest angle `beta`, so the chord turned by
//! `alpha = gamma - beta`), it follows the beam's cubic (Hermite) deflection.
//! With the end rotations relative to the chord `tb1 = theta_i - alpha`,
//! `tb2 = theta_j - alpha` (wrapped to `(-pi, pi]`) and `u in [0, 1]` along
//! the segment:
//!
//! ```text
//!   centre(u) = p_i + u d + (tb1 u (1-u)^2 - tb2 u^2 (1-u)) perp(d)
//!   angle(u)  = phi(u) + alpha + tb1 (1-u)(1-3u) + tb2 u (3u-2)
//! ```
//!
//! where `perp(d)` is `d` turned a quarter turn counter-clockwise and
//! `phi(u)` the rest frame there. The last two terms of `angle` are the
//! slope of the deflection, so `angle(0) = phi_i + theta_i` and
//! `angle(1) = phi_j + theta_j`: position and frame are continuous across
//! vertices (no seams), and a straight strip bent into a circular arc is
//! followed exactly (`angle` is then linear in `u`). A grid vertex at offset
//! `v` sits at `centre(u) + v n(angle(u))`, `n(a) = (-sin a, cos a)`.
//!
//! Degenerate cases: a rest corner that turns back on itself (a cusp, turn
//! angle `pi`) has no bisector, and a ribbon wider than the diameter of a
//! tight rest bend (many turns of one sign within `W`) folds on the inner
//! side already at rest; both are drawn (later triangles over earlier ones)
//! but cannot look right.

mod bench;
#[cfg(feature = "app")]
mod image_io;
mod paisley;
mod raster;

pub use bench::{BenchCase, bench_case};
#[cfg(feature = "app")]
pub use image_io::{encode_png, load_texture};
pub use paisley::paisley;
pub use raster::{Canvas, Texture, View, render, sample_grid};

use crate::model::{Curve, ModelError, Point, State, Vector};

/// Why a ribbon could not be built or drawn.
#[derive(Debug, thiserror::Error)]
pub enum WarpError {
    #[error("the ribbon width must be a positive finite number of world units, got {0}")]
    Width(f64),
    #[error("the image is empty ({width}x{height} pixels)")]
    EmptyImage { width: u32, height: u32 },
    #[error("the image buffer holds {found} bytes, {width}x{height} RGBA pixels need {expected}")]
    BufferSize { width: u32, height: u32, expected: usize, found: usize },
    #[error("the mesh needs at least 1 column and 1 row, got {columns} columns and {rows} rows")]
    Resolution { columns: usize, rows: usize },
    #[error("the view must be a non-empty world rectangle on at least one pixel, got {0}")]
    View(String),
    #[error("the picture would be {width}x{height} pixels, far too large: pass a smaller scale")]
    TooLarge { width: f64, height: f64 },
    #[error("{path}: {message}")]
    Image { path: String, message: String },
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// An axis-aligned rectangle of the world (y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub min: Point,
    pub max: Point,
}

impl Rect {
    pub fn new(min: Point, max: Point) -> Self {
        Rect { min, max }
    }

    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }

    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }

    /// The smallest rectangle holding all the points (`None` when empty).
    pub fn bounding(points: &[Point]) -> Option<Rect> {
        let first = *points.first()?;
        let (mut lo, mut hi) = (first, first);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        Some(Rect { min: lo, max: hi })
    }
}

/// How finely the ribbon is meshed: about `columns` columns along the
/// curve, evenly spaced by arc length (long segments are subdivided, short
/// ones may share a cell), plus one at every rest corner (a vertex turning by
/// [`CORNER`] or more) and at the ends; and `rows` cells across it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resolution {
    pub columns: usize,
    pub rows: usize,
}

impl Resolution {
    /// The default for an image: a column every four image pixels (at
    /// least 16), a row every 8 pixels (2 to 64 rows). A grid column is
    /// straight in the deformed mesh as in the exact mapping, so rows only
    /// limit the error of splitting each cell into two triangles: about
    /// `cell height x turn of the frame across the cell / 4`, a twentieth of
    /// a pixel on a ribbon bent to a radius of 160 image pixels.
    pub fn for_image(width: u32, height: u32) -> Self {
        Resolution { columns: (width as usize / 4).max(16), rows: (height as usize).div_ceil(8).clamp(2, 64) }
    }
}

/// One column of the grid: a point of the rest curve.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Column {
    /// The segment it lies on, and where (`u` in [0, 1]).
    segment: usize,
    u: f64,
    /// Set when the column sits on a vertex: it then takes that vertex's
    /// frame directly, so that both segments share it to the last bit.
    vertex: Option<usize>,
    /// Arc length of the column along the rest curve.
    s: f64,
    /// Rest frame angle.
    rest_angle: f64,
    /// Image x of the column, in pixels.
    tex_x: f64,
}

/// An image bound to a rest curve: the grid's columns, rows and texture
/// coordinates, and the rest frames. Build once per curve; call
/// [`Ribbon::deformed_mesh`] for each state.
#[derive(Clone, Debug, PartialEq)]
pub struct Ribbon {
    vertex_count: usize,
    rest: State,
    closed: bool,
    width: f64,
    image_size: (u32, u32),
    /// Rest chord angle of each segment.
    rest_chord: Vec<f64>,
    /// Rest frame angle of each vertex.
    rest_frame: Vec<f64>,
    columns: Vec<Column>,
    /// Offset across the ribbon of each row of grid vertices, top first.
    offsets: Vec<f64>,
    /// Image y of each row, in pixels.
    tex_y: Vec<f64>,
}

/// A rest vertex turning by at least this much (radians) always gets a
/// column of the grid.
pub const CORNER: f64 = 0.05;

/// Spreads each vertex's rest turn over its window (see the module's
/// documentation) into the rest angles of `probes` (sorted by arc length,
/// each starting at its segment's chord angle). A probe past vertex i
/// (behind it) has the whole turn in its chord angle and gives back what the
/// ramp has not reached yet; a probe before it (ahead) takes what the ramp
/// already has. A closed curve's windows wrap around.
fn spread_turns(probes: &mut [Column], turn: &[f64], adjacent: &[f64], s_vertex: &[f64], width: f64, total: f64, closed: bool) {
    let ramp = |d: f64, lambda: f64| ((1.0 + d / lambda) / 2.0).clamp(0.0, 1.0);
    for i in (0..turn.len()).filter(|&i| turn[i] != 0.0) {
        let mut lambda = (width * turn[i].abs() / 2.0).max(adjacent[i]);
        if closed {
            lambda = lambda.min(0.49 * total);
        }
        let copies: &[(f64, i8)] = if closed { &[(-total, -1), (0.0, 0), (total, 1)] } else { &[(0.0, 0)] };
        for &(shift, side) in copies {
            let centre = s_vertex[i] + shift;
            let first = probes.partition_point(|c| c.s <= centre - lambda);
            for col in probes[first..].iter_mut().take_while(|c| c.s < centre + lambda) {
                let d = col.s - centre;
                let behind = match side {
                    -1 => true,
                    1 => false,
                    _ => i <= col.segment,
                };
                if behind {
                    col.rest_angle -= turn[i] * (1.0 - ramp(d, lambda));
                } else {
                    col.rest_angle += turn[i] * ramp(d, lambda);
                }
            }
        }
    }
}

/// An angle wrapped to `(-pi, pi]`.
fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

impl Ribbon {
    /// Lays an image of `image_w x image_h` pixels along `curve`, across a
    /// ribbon `width` world units wide, meshed at [`Resolution::for_image`].
    pub fn new(curve: &Curve, width: f64, image_w: u32, image_h: u32) -> Result<Ribbon, WarpError> {
        Self::with_resolution(curve, width, image_w, image_h, Resolution::for_image(image_w, image_h))
    }

    pub fn with_resolution(
        curve: &Curve,
        width: f64,
        image_w: u32,
        image_h: u32,
        resolution: Resolution,
    ) -> Result<Ribbon, WarpError> {
        if !width.is_finite() || width <= 0.0 {
            return Err(WarpError::Width(width));
        }
        if image_w == 0 || image_h == 0 {
            return Err(WarpError::EmptyImage { width: image_w, height: image_h });
        }
        if resolution.columns == 0 || resolution.rows == 0 {
            return Err(WarpError::Resolution { columns: resolution.columns, rows: resolution.rows });
        }
        let points = curve.points();
        let n = points.len();
        let closed = curve.is_closed();
        let segments: Vec<(usize, usize)> = curve.segments().collect();
        let lengths: Vec<f64> = segments.iter().map(|&(i, j)| (points[j] - points[i]).norm()).collect();
        let rest_chord: Vec<f64> = segments
            .iter()
            .map(|&(i, j)| {
                let d = points[j] - points[i];
                d.y.atan2(d.x)
            })
            .collect();
        // Turn angle at each vertex (zero at open ends).
        let ns = segments.len();
        let mut turn = vec![0.0; n];
        let mut adjacent = vec![f64::INFINITY; n];
        for i in 0..n {
            let incoming = if closed { Some((i + n - 1) % n) } else { i.checked_sub(1) };
            let outgoing = if closed || i + 1 < n { Some(i) } else { None };
            if let (Some(a), Some(b)) = (incoming, outgoing) {
                turn[i] = wrap(rest_chord[b] - rest_chord[a]);
                adjacent[i] = lengths[a].min(lengths[b]);
            }
        }

        let total: f64 = lengths.iter().sum();
        let step = total / resolution.columns as f64;
        let to_tex = image_w as f64 / total;
        let mut columns = Vec::new();
        let mut s_vertex = vec![0.0; n];
        let mut s = 0.0;
        let mut last_column = f64::NEG_INFINITY;
        for (e, &(i, j)) in segments.iter().enumerate() {
            s_vertex[i] = s;
            let rest_angle = rest_chord[e];
            // A vertex keeps its column at a corner, or when the previous
            // column is a step away; elsewhere cells may span vertices.
            if e == 0 || turn[i].abs() >= CORNER || s - last_column >= step * (1.0 - 1e-9) {
                columns.push(Column { segment: e, u: 0.0, vertex: Some(i), s, rest_angle, tex_x: s * to_tex });
                last_column = s;
            }
            let parts = ((lengths[e] / step).ceil() as usize).max(1);
            for k in 1..parts {
                let u = k as f64 / parts as f64;
                let sc = s + u * lengths[e];
                columns.push(Column { segment: e, u, vertex: None, s: sc, rest_angle, tex_x: sc * to_tex });
                last_column = sc;
            }
            s += lengths[e];
            if e == ns - 1 {
                columns.push(Column { segment: e, u: 1.0, vertex: Some(j), s: total, rest_angle, tex_x: image_w as f64 });
            }
        }
        // Every vertex's own rest frame, computed like a column's.
        let mut vertex_probes: Vec<Column> = (0..n)
            .map(|i| {
                let e = i.min(ns - 1);
                let u = if i < ns { 0.0 } else { 1.0 };
                Column { segment: e, u, vertex: Some(i), s: s_vertex[i], rest_angle: rest_chord[e], tex_x: 0.0 }
            })
            .collect();
        if !closed {
            vertex_probes[n - 1].s = total;
        }
        for probes in [&mut columns, &mut vertex_probes] {
            spread_turns(probes, &turn, &adjacent, &s_vertex, width, total, closed);
        }
        if closed {
            // The repeated first column, to the last bit.
            let (first, last) = (columns[0], columns.len() - 1);
            columns[last].rest_angle = first.rest_angle;
        }
        let rest_frame = vertex_probes.iter().map(|c| c.rest_angle).collect();
        let rows = resolution.rows;
        let offsets = (0..=rows).map(|r| width / 2.0 - width * r as f64 / rows as f64).collect();
        let tex_y = (0..=rows).map(|r| image_h as f64 * r as f64 / rows as f64).collect();
        Ok(Ribbon {
            vertex_count: n,
            rest: State::rest(curve),
            closed,
            width,
            image_size: (image_w, image_h),
            rest_chord,
            rest_frame,
            columns,
            offsets,
            tex_y,
        })
    }

    /// Width of the ribbon, in world units.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Size of the image it carries, in pixels.
    pub fn image_size(&self) -> (u32, u32) {
        self.image_size
    }

    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Columns of grid vertices along the curve (a closed curve's first
    /// column is repeated at the end, with image x = image width).
    pub fn column_count(&self) -> usize {
        self.columns.len()
    }

    /// Rows of cells across the ribbon.
    pub fn row_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The rest frame angle at vertex `i` (radians, counter-clockwise from
    /// x): the bisector of its segments, plus the spread of nearby turns.
    pub fn rest_frame(&self, i: usize) -> f64 {
        self.rest_frame[i]
    }

    /// The grid in a state of the curve: every grid vertex carried by the
    /// deformed frames (see the module's documentation).
    pub fn deformed_mesh(&self, state: &State) -> Result<Mesh, WarpError> {
        state.check_fits_count(self.vertex_count)?;
        let n = self.vertex_count;
        let deformed: Vec<DeformedSegment> = (0..self.rest_chord.len())
            .map(|e| {
                let (i, j) = (e, (e + 1) % n);
                let p = state.point(i);
                let d = state.point(j) - p;
                let gamma = d.y.atan2(d.x);
                let alpha = gamma - self.rest_chord[e];
                DeformedSegment {
                    p,
                    d,
                    alpha,
                    tb1: wrap(state.theta(i) - alpha),
                    tb2: wrap(state.theta(j) - alpha),
                }
            })
            .collect();
        let per_column = self.offsets.len();
        let mut points = Vec::with_capacity(self.columns.len() * per_column);
        let mut uv = Vec::with_capacity(self.columns.len() * per_column);
        for col in &self.columns {
            let (centre, angle) = match col.vertex {
                Some(i) => (state.point(i), col.rest_angle + state.theta(i)),
                None => {
                    let g = &deformed[col.segment];
                    let u = col.u;
                    let w = 1.0 - u;
                    let bow = g.tb1 * u * w * w - g.tb2 * u * u * w;
                    let perp = Vector::new(-g.d.y, g.d.x);
                    let slope = g.tb1 * w * (1.0 - 3.0 * u) + g.tb2 * u * (3.0 * u - 2.0);
                    (g.p + g.d * u + perp * bow, col.rest_angle + g.alpha + slope)
                }
            };
            let (sin, cos) = angle.sin_cos();
            let normal = Vector::new(-sin, cos);
            for (v, ty) in self.offsets.iter().zip(&self.tex_y) {
                points.push(centre + normal * *v);
                uv.push([col.tex_x, *ty]);
            }
        }
        Ok(Mesh { columns: self.columns.len(), per_column, points, uv })
    }

    /// The grid in the rest shape.
    pub fn rest_mesh(&self) -> Mesh {
        self.deformed_mesh(&self.rest).expect("the rest state fits its own curve")
    }
}

struct DeformedSegment {
    p: Point,
    d: Vector,
    alpha: f64,
    tb1: f64,
    tb2: f64,
}

/// A grid mesh carrying an image: `columns` columns of `per_column` vertices,
/// stored column by column, each with its world position and its image
/// coordinates (pixels, x right, y down). Cell `(c, r)` joins vertices
/// `(c, r)`, `(c + 1, r)`, `(c + 1, r + 1)`, `(c, r + 1)` and is drawn as two
/// triangles split along `(c, r)`-`(c + 1, r + 1)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub columns: usize,
    pub per_column: usize,
    pub points: Vec<Point>,
    pub uv: Vec<[f64; 2]>,
}

impl Mesh {
    /// Index of grid vertex `row` of column `col`.
    pub fn index(&self, col: usize, row: usize) -> usize {
        col * self.per_column + row
    }

    pub fn point(&self, col: usize, row: usize) -> Point {
        self.points[self.index(col, row)]
    }

    /// The triangles, as vertex indices, in drawing order.
    pub fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let rows = self.per_column.saturating_sub(1);
        (0..self.columns.saturating_sub(1)).flat_map(move |c| {
            (0..rows).flat_map(move |r| {
                let a = self.index(c, r);
                let b = self.index(c + 1, r);
                let cc = self.index(c + 1, r + 1);
                let d = self.index(c, r + 1);
                [[a, b, cc], [a, cc, d]]
            })
        })
    }

    /// The smallest world rectangle holding the mesh.
    pub fn bounds(&self) -> Option<Rect> {
        Rect::bounding(&self.points)
    }
}
