//! Drawing a textured [`Mesh`] into an RGBA canvas by inverse texture
//! mapping: each triangle's affine map from canvas pixels to image pixels is
//! evaluated at the centres of the pixels it covers, and the image is
//! sampled bilinearly there (from a box-filtered level of detail when the
//! triangle shrinks the image by two or more).
//!
//! Anti-aliasing is by coverage: every pixel holds 2 x 2 coverage samples
//! (at offsets 1/4 and 3/4), and each sample records which triangle covers
//! it. A pixel's colour is then computed at its centre (once for all the
//! samples showing the same part of the image, see `resolve`) and weighed by
//! the share of its samples covered (premultiplied alpha). An interior pixel
//! therefore gets the exact bilinear sample at its centre, with no blur, and
//! an edge pixel a partial alpha. Samples follow a half-open rule (a sample exactly on
//! an edge shared by two triangles belongs to one of them), so there are no
//! cracks or double hits inside the mesh; where the mesh folds over itself,
//! later triangles cover earlier ones. Outside the mesh the canvas stays
//! transparent.
//!
//! Each triangle is scan-converted row by row inside its own span, so the
//! cost is proportional to the covered area plus the number of triangles,
//! and the image is sampled about once per covered pixel.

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
    /// Premultiplied RGBA8 (a quarter of the memory of floats, so that a
    /// 1024 x 256 image stays in cache).
    texels: Vec<[u8; 4]>,
    /// This level's pixels per base pixel, along x and y.
    sx: f64,
    sy: f64,
}

impl Level {
    /// Bilinear sample at base-image coordinates `(x, y)` (pixels, the
    /// centre of pixel `(i, j)` at `(i + 1/2, j + 1/2)`), clamped to the edge.
    #[inline]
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
        let f = |t: [u8; 4]| t.map(f32::from);
        let (a, b) = (f(self.texels[row0 + x0]), f(self.texels[row0 + x1]));
        let (c, d) = (f(self.texels[row1 + x0]), f(self.texels[row1 + x1]));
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
                let mut sum = [0u16; 4];
                for t in [j0 * self.w + i0, j0 * self.w + i1, j1 * self.w + i0, j1 * self.w + i1] {
                    for (acc, v) in sum.iter_mut().zip(self.texels[t]) {
                        *acc += v as u16;
                    }
                }
                texels.push(sum.map(|v| ((v + 2) / 4) as u8));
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
                let a = p[3] as u32;
                let pre = |c: u8| ((c as u32 * a + 127) / 255) as u8;
                [pre(p[0]), pre(p[1]), pre(p[2]), p[3]]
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

#[inline]
fn unpremultiply(p: [f32; 4]) -> [u8; 4] {
    if p[3] <= 0.0 {
        return [0; 4];
    }
    if p[3] >= 255.0 {
        return [to_u8(p[0]), to_u8(p[1]), to_u8(p[2]), 255];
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
            return Err(WarpError::TooLarge { width, height });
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

/// Coverage samples of a band of pixel rows, 2 x 2 per pixel: the index of
/// the triangle covering each (the last one drawn), or [`EMPTY`].
struct Band<'a> {
    /// Samples per row, and the band's first pixel row on the canvas.
    w: usize,
    py0: usize,
    data: &'a [u32],
    tris: &'a [Prepared],
}

const EMPTY: u32 = u32::MAX;

/// Pixel rows per band: the bands' samples stay in cache while they are
/// drawn and resolved. A multiple of `sample_grid`'s pixels per cell.
const BAND: usize = 16;

/// A triangle's affine map from canvas pixels to image pixels,
/// `u = u0 + dudx x + dudy y` (likewise `v`), and its level of detail.
#[derive(Clone, Copy, Debug)]
struct TexMap {
    u0: f64,
    dudx: f64,
    dudy: f64,
    v0: f64,
    dvdx: f64,
    dvdy: f64,
    level: usize,
}

impl TexMap {
    #[inline]
    fn at(&self, x: f64, y: f64) -> (f64, f64) {
        (self.u0 + self.dudx * x + self.dudy * y, self.v0 + self.dvdx * x + self.dvdy * y)
    }
}

/// A triangle ready to scan: its corners in sample space sorted by y (then
/// x), the sample rows it covers, and its texture map.
struct Prepared {
    v: [(f64, f64); 3],
    /// dx/dy of the edges a-c, a-b and b-c (corners sorted a, b, c).
    slope: [f64; 3],
    rows: std::ops::Range<usize>,
    map: TexMap,
}

/// Draws the mesh's triangles, in order, textured with `texture`.
pub fn render(texture: &Texture, mesh: &Mesh, view: &View) -> Canvas {
    let (w, h) = (view.width as usize, view.height as usize);
    let mut pixels = vec![0; w * h * 4];
    for_each_band(mesh, view, &mut pixels, 4 * w * BAND, |band, pixels| {
        let rows = band.data.len() / band.w / 2;
        for ly in 0..rows {
            let row = &mut pixels[4 * w * ly..4 * w * (ly + 1)];
            let top = &band.data[2 * ly * band.w..(2 * ly + 1) * band.w];
            let bottom = &band.data[(2 * ly + 1) * band.w..(2 * ly + 2) * band.w];
            let quads = top.chunks_exact(2).zip(bottom.chunks_exact(2));
            for (px, (out, (t, b))) in row.chunks_exact_mut(4).zip(quads).enumerate() {
                let ids = [t[0], t[1], b[0], b[1]];
                if ids != [EMPTY; 4] {
                    out.copy_from_slice(&unpremultiply(resolve(band, texture, ids, px, ly)));
                }
            }
        }
    });
    Canvas { width: view.width, height: view.height, pixels }
}

/// The colour of pixel `(px, band.py0 + ly)`, premultiplied, alpha in
/// 0..=255.
///
/// Its samples are grouped by the part of the image they show: samples of
/// triangles whose maps agree at the pixel's centre (neighbours in the mesh,
/// whose maps are continuous across their shared edges) show one colour,
/// taken once at the centre; samples of a part of the mesh folded over
/// another get their own. Each group weighs by its share of the samples.
#[inline]
fn resolve(band: &Band, texture: &Texture, ids: [u32; 4], px: usize, ly: usize) -> [f32; 4] {
    if ids == [EMPTY; 4] {
        return [0.0; 4];
    }
    let (x, y) = (px as f64 + 0.5, (band.py0 + ly) as f64 + 0.5);
    if ids[0] != EMPTY && ids == [ids[0]; 4] {
        // The common case: one triangle covers the whole pixel.
        let map = &band.tris[ids[0] as usize].map;
        let (u, v) = map.at(x, y);
        return texture.levels[map.level].bilinear(u, v);
    }
    // Groups: (uv at the centre, level, samples), at most four.
    let mut groups: [((f64, f64), usize, u32); 4] = [((0.0, 0.0), 0, 0); 4];
    let mut count = 0;
    let mut last = EMPTY;
    for &id in &ids {
        if id == EMPTY {
            continue;
        }
        if id == last {
            groups[count - 1].2 += 1;
            continue;
        }
        last = id;
        let map = &band.tris[id as usize].map;
        let uv = map.at(x, y);
        let tol = 2.0 * (1usize << map.level) as f64;
        match groups[..count].iter_mut().find(|g| (g.0.0 - uv.0).abs() < tol && (g.0.1 - uv.1).abs() < tol) {
            Some(g) => g.2 += 1,
            None => {
                groups[count] = (uv, map.level, 1);
                count += 1;
            }
        }
    }
    let mut out = [0.0f32; 4];
    for &(uv, level, n) in &groups[..count] {
        let c = texture.levels[level].bilinear(uv.0, uv.1);
        let weight = n as f32 / 4.0;
        for k in 0..4 {
            out[k] += c[k] * weight;
        }
    }
    out
}

/// A low-resolution view of the warped image, for the terminal: `world` is
/// split into `cols x rows` cells (row 0 at the top, max y), and each cell
/// gets the mean colour of the mesh over it (straight RGBA8, its alpha the
/// covered fraction), or `None` when less than half of it is covered.
/// Returned row by row, `cols * rows` entries; empty when either count is 0
/// or `world` is empty.
pub fn sample_grid(texture: &Texture, mesh: &Mesh, cols: usize, rows: usize, world: Rect) -> Vec<Option<[u8; 4]>> {
    // Each cell is drawn as K x K pixels (of 2 x 2 coverage samples each);
    // bands are a whole number of cells high.
    const K: usize = 2;
    let Ok(view) = View::new(world, (cols * K) as u32, (rows * K) as u32) else {
        return Vec::new();
    };
    let mut sums = vec![[0.0f32; 4]; cols * rows];
    for_each_band(mesh, &view, &mut sums, cols * BAND / K, |band, sums| {
        let band_rows = band.data.len() / band.w / 2;
        for ly in 0..band_rows {
            let r = ly / K;
            for px in 0..cols * K {
                let top = 2 * ly * band.w + 2 * px;
                let d = band.data;
                let ids = [d[top], d[top + 1], d[top + band.w], d[top + band.w + 1]];
                let p = resolve(band, texture, ids, px, ly);
                let cell = &mut sums[r * cols + px / K];
                for k in 0..4 {
                    cell[k] += p[k];
                }
            }
        }
    });
    let n = (K * K) as f32;
    sums.into_iter()
        .map(|sum| {
            let mean = sum.map(|v| v / n);
            if mean[3] < 127.5 { None } else { Some(unpremultiply(mean)) }
        })
        .collect()
}

/// Canvases of at least this many pixels are drawn on several threads.
const PARALLEL_PIXELS: usize = 1 << 16;
/// At most this many threads.
const MAX_THREADS: usize = 8;

/// Scan-converts the mesh band by band (in drawing order within a band) and
/// hands each band's samples to `f` with that band's share of `out`: the
/// band `b` gets `out[b * per_band..(b + 1) * per_band]`. Large canvases
/// are split among threads by whole bands; bands share nothing, so the
/// result does not depend on the number of threads.
fn for_each_band<T: Send>(mesh: &Mesh, view: &View, out: &mut [T], per_band: usize, f: impl Fn(&Band, &mut [T]) + Sync) {
    let w = 2 * view.width as usize;
    let h = 2 * view.height as usize;
    // Canvas coordinates of every grid vertex, once.
    let canvas: Vec<(f64, f64)> = mesh.points.iter().map(|p| view.to_canvas(*p)).collect();
    let tris: Vec<Prepared> = mesh
        .triangles()
        .filter_map(|tri| prepare(tri.map(|i| canvas[i]), tri.map(|i| mesh.uv[i]), w, h))
        .collect();
    // The triangles meeting each band, in drawing order.
    let band_rows = 2 * BAND;
    let bands = h.div_ceil(band_rows);
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (id, t) in tris.iter().enumerate() {
        for bucket in &mut buckets[t.rows.start / band_rows..t.rows.end.div_ceil(band_rows)] {
            bucket.push(id as u32);
        }
    }
    let mut shares: Vec<&mut [T]> = out.chunks_mut(per_band).collect();
    debug_assert_eq!(shares.len(), bands);
    let (tris, buckets, f) = (&tris, &buckets, &f);
    let draw = move |first: usize, shares: &mut [&mut [T]]| {
        let mut data = vec![EMPTY; w * band_rows];
        for (k, share) in shares.iter_mut().enumerate() {
            let b = first + k;
            let row0 = b * band_rows;
            let rows = band_rows.min(h - row0);
            let data = &mut data[..w * rows];
            data.fill(EMPTY);
            for &id in &buckets[b] {
                let t = &tris[id as usize];
                let from = t.rows.start.max(row0);
                let to = t.rows.end.min(row0 + rows);
                scan(t, from..to, row0, w, data, id);
            }
            f(&Band { w, py0: row0 / 2, data, tris }, share);
        }
    };
    let threads = if view.width as usize * view.height as usize >= PARALLEL_PIXELS {
        std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, MAX_THREADS).min(bands)
    } else {
        1
    };
    if threads <= 1 {
        draw(0, &mut shares);
        return;
    }
    let per_thread = bands.div_ceil(threads);
    std::thread::scope(|scope| {
        for (t, group) in shares.chunks_mut(per_thread).enumerate() {
            scope.spawn(move || draw(t * per_thread, group));
        }
    });
}

/// The level of detail for a map: image pixels per canvas pixel along the
/// worse axis, `rho`; level `floor(log2 rho)` once `rho >= 2`.
fn level_of(dudx: f64, dudy: f64, dvdx: f64, dvdy: f64) -> usize {
    let rho = (dudx * dudx + dvdx * dvdx).max(dudy * dudy + dvdy * dvdy).sqrt();
    if rho >= 2.0 { rho.log2().floor().min(30.0) as usize } else { 0 }
}

/// x where the edge from `a` (the end with the smaller y) of slope `dxdy`
/// crosses the line `y`. Both triangles sharing an edge see its ends in the
/// same order and compute the same slope, so they find the same crossing to
/// the last bit.
#[inline]
fn edge_x(a: (f64, f64), dxdy: f64, y: f64) -> f64 {
    a.0 + (y - a.1) * dxdy
}

/// The first sample index whose centre `i + 1/2` is at or right of `x`,
/// clamped to `[0, n]`.
#[inline]
fn first_sample(x: f64, n: usize) -> usize {
    let k = x - 0.5;
    if k <= 0.0 {
        0
    } else if k >= n as f64 {
        n
    } else {
        let t = k as usize; // floor, k > 0
        if (t as f64) < k { t + 1 } else { t }
    }
}

/// A triangle given by its canvas corners and image coordinates, ready to
/// scan on a `w x h` sample grid; `None` when it is degenerate or covers no
/// sample row of the canvas.
fn prepare(p: [(f64, f64); 3], uv: [[f64; 2]; 3], w: usize, h: usize) -> Option<Prepared> {
    let (e1x, e1y) = (p[1].0 - p[0].0, p[1].1 - p[0].1);
    let (e2x, e2y) = (p[2].0 - p[0].0, p[2].1 - p[0].1);
    let det = e1x * e2y - e2x * e1y;
    if !det.is_finite() || det.abs() < 1e-12 {
        return None;
    }
    // Sample space: two samples per pixel each way; the sample (i, j) has
    // its centre at (i + 1/2, j + 1/2).
    let mut v = p.map(|(x, y)| (2.0 * x, 2.0 * y));
    v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
    let rows = first_sample(v[0].1, h)..first_sample(v[2].1, h);
    let (lo_x, hi_x) = (v[0].0.min(v[1].0).min(v[2].0), v[0].0.max(v[1].0).max(v[2].0));
    if rows.is_empty() || hi_x < 0.0 || lo_x > w as f64 {
        return None;
    }
    // Affine map canvas -> image pixels.
    let (du1, dv1) = (uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]);
    let (du2, dv2) = (uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]);
    let dudx = (du1 * e2y - du2 * e1y) / det;
    let dudy = (du2 * e1x - du1 * e2x) / det;
    let dvdx = (dv1 * e2y - dv2 * e1y) / det;
    let dvdy = (dv2 * e1x - dv1 * e2x) / det;
    let (x0, y0) = p[0];
    let map = TexMap {
        u0: uv[0][0] - dudx * x0 - dudy * y0,
        dudx,
        dudy,
        v0: uv[0][1] - dvdx * x0 - dvdy * y0,
        dvdx,
        dvdy,
        level: level_of(dudx, dudy, dvdx, dvdy),
    };
    let slope_of = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) / (b.1 - a.1);
    let slope = [slope_of(v[0], v[2]), slope_of(v[0], v[1]), slope_of(v[1], v[2])];
    Some(Prepared { v, slope, rows, map })
}

/// Writes `id` into the samples of `rows` (canvas sample rows) that `t`
/// covers; `data` holds the rows from `row0` on, `w` samples each.
fn scan(t: &Prepared, rows: std::ops::Range<usize>, row0: usize, w: usize, data: &mut [u32], id: u32) {
    let [a, b, _] = t.v;
    let [ac, ab, bc] = t.slope;
    for row in rows {
        let y = row as f64 + 0.5;
        let long = edge_x(a, ac, y);
        let short = if y < b.1 { edge_x(a, ab, y) } else { edge_x(b, bc, y) };
        let (l, r) = if long < short { (long, short) } else { (short, long) };
        let (lo, hi) = (first_sample(l, w), first_sample(r, w));
        if lo < hi {
            let base = (row - row0) * w;
            data[base + lo..base + hi].fill(id);
        }
    }
}
