//! Drawing a textured [`Mesh`] into an RGBA canvas by inverse texture
//! mapping: each triangle's affine map from canvas pixels to image pixels is
//! evaluated at the centres of the pixels it covers, and the image is
//! sampled bilinearly there (from a box-filtered level of detail when the
//! triangle shrinks the image by two or more).
//!
//! Anti-aliasing is by coverage: every pixel holds 2 x 2 coverage samples
//! (at offsets 1/4 and 3/4). A triangle writes its colour, computed once at
//! the pixel's centre, into the samples it covers, and a pixel's colour is
//! the mean of its samples (premultiplied alpha). An interior pixel therefore
//! gets the exact bilinear sample at its centre, with no blur, and an edge
//! pixel a partial alpha. Samples follow a half-open rule (a sample exactly on
//! an edge shared by two triangles belongs to one of them), so there are no
//! cracks or double hits inside the mesh; where the mesh folds over itself,
//! later triangles cover earlier ones. Outside the mesh the canvas stays
//! transparent.
//!
//! Each triangle is scan-converted row by row inside its own span, so the
//! cost is proportional to the covered area plus the number of triangles.

use super::{Mesh, Rect, WarpError};
use crate::model::Point;

/// An image ready to be sampled: premultiplied-alpha levels of detail, each
/// half the size of the previous one, down to 1 x 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    levels: Vec<Level>,
}

#[derive(Clone, Debug, PartialEq)]
struct Level {
    w: usize,
    h: usize,
    /// Premultiplied RGBA, 0..=255.
    texels: Vec<[f32; 4]>,
    /// This level's pixels per base pixel, along x and y.
    sx: f64,
    sy: f64,
}

impl Level {
    /// Bilinear sample at base-image coordinates `(x, y)` (pixels, the
    /// centre of pixel `(i, j)` at `(i + 1/2, j + 1/2)`), clamped to the edge.
    fn bilinear(&self, x: f64, y: f64) -> [f32; 4] {
        let fx = (x * self.sx - 0.5).clamp(0.0, (self.w - 1) as f64);
        let fy = (y * self.sy - 0.5).clamp(0.0, (self.h - 1) as f64);
        let (x0, y0) = (fx as usize, fy as usize);
        let x1 = (x0 + 1).min(self.w - 1);
        let y1 = (y0 + 1).min(self.h - 1);
        let tx = (fx - x0 as f64) as f32;
        let ty = (fy - y0 as f64) as f32;
        let row0 = y0 * self.w;
        let row1 = y1 * self.w;
        let (a, b) = (self.texels[row0 + x0], self.texels[row0 + x1]);
        let (c, d) = (self.texels[row1 + x0], self.texels[row1 + x1]);
        let mut out = [0.0; 4];
        for k in 0..4 {
            let top = a[k] + (b[k] - a[k]) * tx;
            let bottom = c[k] + (d[k] - c[k]) * tx;
            out[k] = top + (bottom - top) * ty;
        }
        out
    }

    /// The next level: 2 x 2 box filter (edge texels repeated when odd).
    fn half(&self, base_w: usize, base_h: usize) -> Level {
        let w = self.w.div_ceil(2);
        let h = self.h.div_ceil(2);
        let mut texels = Vec::with_capacity(w * h);
        for j in 0..h {
            let (j0, j1) = (2 * j, (2 * j + 1).min(self.h - 1));
            for i in 0..w {
                let (i0, i1) = (2 * i, (2 * i + 1).min(self.w - 1));
                let mut sum = [0.0; 4];
                for t in [j0 * self.w + i0, j0 * self.w + i1, j1 * self.w + i0, j1 * self.w + i1] {
                    for k in 0..4 {
                        sum[k] += self.texels[t][k];
                    }
                }
                texels.push(sum.map(|v| v / 4.0));
            }
        }
        Level { w, h, texels, sx: w as f64 / base_w as f64, sy: h as f64 / base_h as f64 }
    }
}

impl Texture {
    /// A texture from straight (not premultiplied) RGBA8 pixels, row by row
    /// from the top.
    pub fn from_rgba8(width: u32, height: u32, rgba: &[u8]) -> Result<Texture, WarpError> {
        if width == 0 || height == 0 {
            return Err(WarpError::EmptyImage { width, height });
        }
        let (w, h) = (width as usize, height as usize);
        let expected = w * h * 4;
        if rgba.len() != expected {
            return Err(WarpError::BufferSize { width, height, expected, found: rgba.len() });
        }
        let texels = rgba
            .chunks_exact(4)
            .map(|p| {
                let a = p[3] as f32;
                let f = a / 255.0;
                [p[0] as f32 * f, p[1] as f32 * f, p[2] as f32 * f, a]
            })
            .collect();
        let mut levels = vec![Level { w, h, texels, sx: 1.0, sy: 1.0 }];
        while let Some(last) = levels.last().filter(|l| l.w > 1 || l.h > 1) {
            let next = last.half(w, h);
            levels.push(next);
        }
        Ok(Texture { levels })
    }

    /// A texture from a drawn canvas (for instance [`super::paisley`]).
    pub fn from_canvas(canvas: &Canvas) -> Texture {
        Self::from_rgba8(canvas.width, canvas.height, &canvas.pixels).expect("a canvas holds its own size")
    }

    pub fn width(&self) -> u32 {
        self.levels[0].w as u32
    }

    pub fn height(&self) -> u32 {
        self.levels[0].h as u32
    }

    /// Bilinear sample of the full-resolution image at `(x, y)` (pixels),
    /// premultiplied, as straight RGBA8.
    pub fn sample(&self, x: f64, y: f64) -> [u8; 4] {
        unpremultiply(self.levels[0].bilinear(x, y))
    }
}

fn unpremultiply(p: [f32; 4]) -> [u8; 4] {
    if p[3] <= 0.0 {
        return [0; 4];
    }
    let f = 255.0 / p[3];
    [to_u8(p[0] * f), to_u8(p[1] * f), to_u8(p[2] * f), to_u8(p[3])]
}

fn to_u8(v: f32) -> u8 {
    (v + 0.5).clamp(0.0, 255.0) as u8
}

/// The world rectangle a canvas shows: `world` is stretched onto
/// `width x height` pixels, its top-left corner (min x, max y) at the
/// canvas's top-left corner (pixel rows run down, world y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    world: Rect,
    width: u32,
    height: u32,
}

impl View {
    pub fn new(world: Rect, width: u32, height: u32) -> Result<View, WarpError> {
        let finite = [world.min.x, world.min.y, world.max.x, world.max.y].iter().all(|v| v.is_finite());
        if !finite || world.width() <= 0.0 || world.height() <= 0.0 || width == 0 || height == 0 {
            return Err(WarpError::View(format!(
                "[{}, {}] x [{}, {}] on {width}x{height} pixels",
                world.min.x, world.max.x, world.min.y, world.max.y
            )));
        }
        Ok(View { world, width, height })
    }

    /// A view of `bounds` at `scale` pixels per world unit, with `margin`
    /// pixels all around; the canvas size is rounded up to whole pixels and
    /// the bounds are centred in it.
    pub fn around(bounds: Rect, scale: f64, margin: u32) -> Result<View, WarpError> {
        if !scale.is_finite() || scale <= 0.0 {
            return Err(WarpError::View(format!("scale {scale} pixels per world unit")));
        }
        let need_w = bounds.width() * scale + 2.0 * margin as f64;
        let need_h = bounds.height() * scale + 2.0 * margin as f64;
        let width = need_w.ceil().max(1.0);
        let height = need_h.ceil().max(1.0);
        if width > u32::MAX as f64 || height > u32::MAX as f64 {
            return Err(WarpError::View(format!("{width}x{height} pixels")));
        }
        let half_w = width / scale / 2.0;
        let half_h = height / scale / 2.0;
        let cx = (bounds.min.x + bounds.max.x) / 2.0;
        let cy = (bounds.min.y + bounds.max.y) / 2.0;
        let world = Rect::new(Point::new(cx - half_w, cy - half_h), Point::new(cx + half_w, cy + half_h));
        View::new(world, width as u32, height as u32)
    }

    pub fn world(&self) -> Rect {
        self.world
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Canvas coordinates (pixels, x right, y down; pixel `(i, j)` spans
    /// `[i, i + 1) x [j, j + 1)`) of a world point.
    pub fn to_canvas(&self, p: Point) -> (f64, f64) {
        let x = (p.x - self.world.min.x) * (self.width as f64 / self.world.width());
        let y = (self.world.max.y - p.y) * (self.height as f64 / self.world.height());
        (x, y)
    }

    /// The world point at canvas coordinates `(x, y)`.
    pub fn to_world(&self, x: f64, y: f64) -> Point {
        Point::new(
            self.world.min.x + x * self.world.width() / self.width as f64,
            self.world.max.y - y * self.world.height() / self.height as f64,
        )
    }
}

/// A drawn image: straight (not premultiplied) RGBA8, row by row from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl Canvas {
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2], self.pixels[i + 3]]
    }
}

/// Coverage samples, 2 x 2 per pixel, premultiplied RGBA8.
struct Samples {
    w: usize,
    h: usize,
    data: Vec<[u8; 4]>,
}

/// Draws the mesh's triangles, in order, textured with `texture`.
pub fn render(texture: &Texture, mesh: &Mesh, view: &View) -> Canvas {
    let samples = rasterize(texture, mesh, view);
    let (w, h) = (view.width as usize, view.height as usize);
    let mut pixels = Vec::with_capacity(w * h * 4);
    for py in 0..h {
        let top = 2 * py * samples.w;
        let bottom = top + samples.w;
        for px in 0..w {
            let quad = [
                samples.data[top + 2 * px],
                samples.data[top + 2 * px + 1],
                samples.data[bottom + 2 * px],
                samples.data[bottom + 2 * px + 1],
            ];
            pixels.extend_from_slice(&resolve(&quad));
        }
    }
    Canvas { width: view.width, height: view.height, pixels }
}

/// Mean of premultiplied samples, as straight RGBA8.
fn resolve(samples: &[[u8; 4]]) -> [u8; 4] {
    let mut sum = [0u32; 4];
    for s in samples {
        for k in 0..4 {
            sum[k] += s[k] as u32;
        }
    }
    if sum[3] == 0 {
        return [0; 4];
    }
    let n = samples.len() as u32;
    let un = |c: u32| ((c * 255 + sum[3] / 2) / sum[3]).min(255) as u8;
    [un(sum[0]), un(sum[1]), un(sum[2]), ((sum[3] + n / 2) / n) as u8]
}

/// A low-resolution view of the warped image, for the terminal: `world` is
/// split into `cols x rows` cells (row 0 at the top, max y), and each cell
/// gets the mean colour of the mesh over it (straight RGBA8, its alpha the
/// covered fraction), or `None` when less than half of it is covered.
/// Returned row by row, `cols * rows` entries; empty when either count is 0
/// or `world` is empty.
pub fn sample_grid(texture: &Texture, mesh: &Mesh, cols: usize, rows: usize, world: Rect) -> Vec<Option<[u8; 4]>> {
    // Each cell is drawn as 2 x 2 pixels of 2 x 2 coverage samples.
    const K: usize = 2;
    let Ok(view) = View::new(world, (cols * K) as u32, (rows * K) as u32) else {
        return Vec::new();
    };
    let samples = rasterize(texture, mesh, &view);
    let side = 2 * K;
    let mut out = Vec::with_capacity(cols * rows);
    let mut cell = Vec::with_capacity(side * side);
    for r in 0..rows {
        for c in 0..cols {
            cell.clear();
            for dy in 0..side {
                let row = (r * side + dy) * samples.w + c * side;
                cell.extend_from_slice(&samples.data[row..row + side]);
            }
            let covered: u32 = cell.iter().map(|s| s[3] as u32).sum();
            let half = 255 * (side * side) as u32 / 2;
            out.push(if covered < half { None } else { Some(resolve(&cell)) });
        }
    }
    out
}

fn rasterize(texture: &Texture, mesh: &Mesh, view: &View) -> Samples {
    let w = 2 * view.width as usize;
    let h = 2 * view.height as usize;
    let mut samples = Samples { w, h, data: vec![[0; 4]; w * h] };
    // Canvas coordinates of every grid vertex, once.
    let canvas: Vec<(f64, f64)> = mesh.points.iter().map(|p| view.to_canvas(*p)).collect();
    for tri in mesh.triangles() {
        let p = tri.map(|i| canvas[i]);
        let uv = tri.map(|i| mesh.uv[i]);
        draw_triangle(&mut samples, texture, p, uv);
    }
    samples
}

/// x where the edge from `a` to `b` (`a.1 < b.1`) crosses the line `y`.
/// Both triangles sharing an edge see its ends in the same order, so they
/// compute the same crossing to the last bit.
#[inline]
fn edge_x(a: (f64, f64), b: (f64, f64), y: f64) -> f64 {
    a.0 + (y - a.1) * ((b.0 - a.0) / (b.1 - a.1))
}

fn draw_triangle(out: &mut Samples, texture: &Texture, p: [(f64, f64); 3], uv: [[f64; 2]; 3]) {
    // Affine map canvas -> image pixels.
    let (e1x, e1y) = (p[1].0 - p[0].0, p[1].1 - p[0].1);
    let (e2x, e2y) = (p[2].0 - p[0].0, p[2].1 - p[0].1);
    let det = e1x * e2y - e2x * e1y;
    if !det.is_finite() || det.abs() < 1e-12 {
        return;
    }
    let (du1, dv1) = (uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]);
    let (du2, dv2) = (uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]);
    let dudx = (du1 * e2y - du2 * e1y) / det;
    let dudy = (du2 * e1x - du1 * e2x) / det;
    let dvdx = (dv1 * e2y - dv2 * e1y) / det;
    let dvdy = (dv2 * e1x - dv1 * e2x) / det;
    // Level of detail: image pixels per canvas pixel along the worse axis.
    let rho = (dudx * dudx + dvdx * dvdx).max(dudy * dudy + dvdy * dvdy).sqrt();
    let level = if rho >= 2.0 { (rho.log2().floor() as usize).min(texture.levels.len() - 1) } else { 0 };
    let level = &texture.levels[level];
    let (u0, v0, x0, y0) = (uv[0][0], uv[0][1], p[0].0, p[0].1);
    let colour_at = |px: usize, py: usize| -> [u8; 4] {
        let (cx, cy) = (px as f64 + 0.5 - x0, py as f64 + 0.5 - y0);
        let c = level.bilinear(u0 + dudx * cx + dudy * cy, v0 + dvdx * cx + dvdy * cy);
        c.map(to_u8)
    };

    // Scan conversion in sample space (two samples per pixel each way; the
    // sample (i, j) has its centre at (i + 1/2, j + 1/2)).
    let mut v = p.map(|(x, y)| (2.0 * x, 2.0 * y));
    v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
    let [a, b, c] = v;
    let first_row = ((a.1 - 0.5).ceil().max(0.0) as usize).min(out.h);
    let end_row = ((c.1 - 0.5).ceil().max(0.0) as usize).min(out.h);
    if first_row >= end_row {
        return;
    }
    let span = |row: usize| -> (usize, usize) {
        let y = row as f64 + 0.5;
        let long = edge_x(a, c, y);
        let short = if y < b.1 { edge_x(a, b, y) } else { edge_x(b, c, y) };
        let (l, r) = if long < short { (long, short) } else { (short, long) };
        let lo = (l - 0.5).ceil().clamp(0.0, out.w as f64) as usize;
        let hi = (r - 0.5).ceil().clamp(0.0, out.w as f64) as usize;
        (lo, hi.max(lo))
    };
    let mut py = first_row / 2;
    while 2 * py < end_row {
        let rows = [2 * py, 2 * py + 1];
        let spans = rows.map(|row| if row >= first_row && row < end_row { span(row) } else { (0, 0) });
        let lo = spans.iter().filter(|s| s.0 < s.1).map(|s| s.0).min();
        let hi = spans.iter().filter(|s| s.0 < s.1).map(|s| s.1).max();
        if let (Some(lo), Some(hi)) = (lo, hi) {
            for px in lo / 2..hi.div_ceil(2) {
                let mut colour = None;
                for (k, row) in rows.iter().enumerate() {
                    let (s0, s1) = spans[k];
                    let base = row * out.w;
                    for sx in [2 * px, 2 * px + 1] {
                        if sx >= s0 && sx < s1 {
                            let c = *colour.get_or_insert_with(|| colour_at(px, py));
                            out.data[base + sx] = c;
                        }
                    }
                }
            }
        }
        py += 1;
    }
}
