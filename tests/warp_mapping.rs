//! Image warping (issue 6), each case against an independent reference:
//! the image itself (rest state), the image rotated by a closed-form inverse
//! map (rigid motions), the exact geometry of a circular ribbon (a strip
//! bent into an arc), and box averages of the image (terminal sampler).

use std::f64::consts::PI;

use flexcurve::model::{Curve, Dof, Point, Problem, State, Vector};
use flexcurve::solver::{Solver, Step};
use flexcurve::warp::{Canvas, Mesh, Rect, Resolution, Ribbon, Texture, View, paisley, render, sample_grid};

/// An opaque RGBA8 image from a colour function of the pixel centre.
fn image(w: u32, h: u32, f: impl Fn(f64, f64) -> [f64; 3]) -> Canvas {
    let mut pixels = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let c = f(i as f64 + 0.5, j as f64 + 0.5);
            pixels.extend(c.map(|v| v.round().clamp(0.0, 255.0) as u8));
            pixels.push(255);
        }
    }
    Canvas { width: w, height: h, pixels }
}

/// A smooth image (largest gradient about 13 grey levels per pixel).
fn smooth(w: u32, h: u32) -> Canvas {
    image(w, h, |x, y| {
        [
            128.0 + 100.0 * (2.0 * PI * x / 48.0).sin(),
            128.0 + 100.0 * (2.0 * PI * y / 48.0).cos(),
            128.0 + 60.0 * (2.0 * PI * (x + y) / 64.0).sin(),
        ]
    })
}

/// Bilinear sample of an opaque image at `(x, y)` pixels, clamped to the
/// edge: written here independently of the library's sampler.
fn bilinear(img: &Canvas, x: f64, y: f64) -> [f64; 3] {
    let fx = (x - 0.5).clamp(0.0, (img.width - 1) as f64);
    let fy = (y - 0.5).clamp(0.0, (img.height - 1) as f64);
    let (i0, j0) = (fx.floor() as u32, fy.floor() as u32);
    let (i1, j1) = ((i0 + 1).min(img.width - 1), (j0 + 1).min(img.height - 1));
    let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
    let at = |i, j, k| img.pixel(i, j)[k] as f64;
    [0, 1, 2].map(|k| {
        (1.0 - ty) * ((1.0 - tx) * at(i0, j0, k) + tx * at(i1, j0, k)) + ty * ((1.0 - tx) * at(i0, j1, k) + tx * at(i1, j1, k))
    })
}

fn max_diff(a: [u8; 4], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] as f64 - b[k]).abs()).fold(0.0, f64::max)
}

/// A straight open polyline from `start` along `dir`, of length `len`, with
/// uneven vertex spacing (so the arc-length mapping is exercised).
fn straight(start: Point, dir: Vector, len: f64, vertices: usize) -> Curve {
    let ts: Vec<f64> = (0..vertices)
        .map(|i| {
            let t = i as f64 / (vertices - 1) as f64;
            t + 0.3 * (PI * t).sin() * t * (1.0 - t)
        })
        .collect();
    Curve::new(ts.iter().map(|t| start + dir * (t * len)).collect(), false).unwrap()
}

fn texture(c: &Canvas) -> Texture {
    Texture::from_canvas(c)
}

/// Rest state, drawn at the image's own scale (one world unit per pixel),
/// reproduces the image: every pixel within one grey level, the ribbon
/// fully opaque, the margin fully transparent.
#[test]
fn rest_state_reproduces_the_image() {
    let (w, h) = (192, 48);
    let src = paisley(w, h);
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), w as f64, 23);
    let ribbon = Ribbon::new(&curve, h as f64, w, h).unwrap();
    let margin = 8.0;
    let world = Rect::new(Point::new(-margin, -(h as f64) / 2.0 - margin), Point::new(w as f64 + margin, h as f64 / 2.0 + margin));
    let view = View::new(world, w + 16, h + 16).unwrap();
    let out = render(&texture(&src), &ribbon.rest_mesh(), &view);
    let mut worst = 0;
    for j in 0..out.height {
        for i in 0..out.width {
            let p = out.pixel(i, j);
            let inside = (8..8 + w).contains(&i) && (8..8 + h).contains(&j);
            if inside {
                let s = src.pixel(i - 8, j - 8);
                assert_eq!(p[3], 255, "pixel ({i}, {j}) of the ribbon is not opaque");
                for k in 0..3 {
                    worst = worst.max((p[k] as i32 - s[k] as i32).abs());
                }
            } else {
                assert_eq!(p[3], 0, "pixel ({i}, {j}) outside the ribbon is not transparent");
            }
        }
    }
    assert!(worst <= 1, "rest state differs from the image by {worst} grey levels");
}

/// A vertical rest curve going up: image x runs up the canvas and the image's
/// top is on the curve's left (world -x), so the output is the image turned
/// a quarter turn counter-clockwise, pixel for pixel.
#[test]
fn rest_state_of_an_upward_curve_is_the_image_turned_left() {
    let (w, h) = (96, 32);
    let src = paisley(w, h);
    let curve = straight(Point::new(0.0, 0.0), Vector::new(0.0, 1.0), w as f64, 9);
    let ribbon = Ribbon::new(&curve, h as f64, w, h).unwrap();
    let half = h as f64 / 2.0;
    let view = View::new(Rect::new(Point::new(-half, 0.0), Point::new(half, w as f64)), h, w).unwrap();
    let out = render(&texture(&src), &ribbon.rest_mesh(), &view);
    for j in 0..out.height {
        for i in 0..out.width {
            // Canvas column i = image row i (top row on the left); canvas
            // row j = image column w - 1 - j (image x runs up).
            let s = src.pixel(w - 1 - j, i);
            let p = out.pixel(i, j);
            for k in 0..4 {
                assert!((p[k] as i32 - s[k] as i32).abs() <= 1, "pixel ({i}, {j}): {p:?} vs {s:?}");
            }
        }
    }
}

/// A rigid motion of the state (rotation by `angle` about the origin, then a
/// translation, every theta = angle) rotates the image: compared with the
/// image sampled through the inverse rigid motion, pixel by pixel, within
/// one grey level wherever the pixel is at least 1.5 pixels inside the
/// ribbon; transparent at least one pixel outside it.
#[test]
fn rigid_motion_rotates_the_image() {
    let (w, h) = (160, 40);
    let src = paisley(w, h);
    let tex = texture(&src);
    let len = w as f64;
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), len, 17);
    let ribbon = Ribbon::new(&curve, h as f64, w, h).unwrap();
    for (angle, shift) in [(0.3, Vector::new(5.0, -3.0)), (1.0, Vector::new(-20.0, 7.5)), (2.5, Vector::new(0.25, 0.0)), (-2.0, Vector::new(3.0, 9.0))] {
        let (sin, cos) = f64::sin_cos(angle);
        let rot = |v: Vector| Vector::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
        let points: Vec<Point> = curve.points().iter().map(|p| Point::from(rot(p.coords)) + shift).collect();
        let state = State::from_parts(&points, &vec![angle; points.len()]).unwrap();
        let mesh = ribbon.deformed_mesh(&state).unwrap();
        let view = View::around(mesh.bounds().unwrap(), 1.0, 4).unwrap();
        let out = render(&tex, &mesh, &view);
        let mut checked = 0;
        for j in 0..out.height {
            for i in 0..out.width {
                let p = view.to_world(i as f64 + 0.5, j as f64 + 0.5);
                // Inverse rigid motion: local arc length s and offset v.
                let d = p - shift;
                let (s, v) = (cos * d.x + sin * d.y, -sin * d.x + cos * d.y);
                let inside = (s - len / 2.0).abs().max(0.0) - len / 2.0;
                let inside = inside.max(v.abs() - h as f64 / 2.0);
                let px = out.pixel(i, j);
                if inside <= -1.5 {
                    let want = bilinear(&src, s, h as f64 / 2.0 - v);
                    let diff = max_diff(px, want);
                    assert!(diff <= 1.0, "angle {angle}: pixel ({i}, {j}) is {px:?}, the rotated image {want:?}");
                    assert_eq!(px[3], 255);
                    checked += 1;
                } else if inside >= 1.0 {
                    assert_eq!(px[3], 0, "angle {angle}: pixel ({i}, {j}) outside the ribbon is drawn");
                }
            }
        }
        assert!(checked > (w as usize - 3) * (h as usize - 3) * 9 / 10, "only {checked} pixels compared");
    }
}

/// The mesh itself follows a rigid motion exactly, for a curved rest shape
/// with sharp corners, open and closed.
#[test]
fn rigid_motion_moves_the_mesh_rigidly() {
    let pts: Vec<Point> = (0..30)
        .map(|i| {
            let t = i as f64 / 29.0;
            Point::new(100.0 * t, 20.0 * (3.0 * t).sin() + if i % 7 == 3 { 6.0 } else { 0.0 })
        })
        .collect();
    for closed in [false, true] {
        let curve = Curve::new(pts.clone(), closed).unwrap();
        let ribbon = Ribbon::new(&curve, 8.0, 300, 24).unwrap();
        let rest = ribbon.rest_mesh();
        let (angle, shift) = (2.2, Vector::new(-7.0, 31.0));
        let (sin, cos) = f64::sin_cos(angle);
        let rot = |v: Vector| Vector::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
        let moved: Vec<Point> = curve.points().iter().map(|p| Point::from(rot(p.coords)) + shift).collect();
        // Rotations past a full turn are the same rigid motion.
        let theta = vec![angle + 2.0 * PI; moved.len()];
        let mesh = ribbon.deformed_mesh(&State::from_parts(&moved, &theta).unwrap()).unwrap();
        for (a, b) in rest.points.iter().zip(&mesh.points) {
            let want = Point::from(rot(a.coords)) + shift;
            assert!((want - b).norm() < 1e-9, "closed {closed}: {b} should be {want}");
        }
        assert_eq!(rest.uv, mesh.uv);
    }
}

/// The state of a circular arc of radius `r` through the rest vertices of a
/// straight curve along +x from the origin (arc length kept), turning left.
fn arc_state(curve: &Curve, r: f64) -> State {
    let pts: Vec<Point> = curve.points().iter().map(|p| Point::new(r * (p.x / r).sin(), r * (1.0 - (p.x / r).cos()))).collect();
    let theta: Vec<f64> = curve.points().iter().map(|p| p.x / r).collect();
    State::from_parts(&pts, &theta).unwrap()
}

/// A straight strip bent into an exact circular arc (three quarters of a
/// circle) keeps its width: along radial rays the drawn ribbon spans
/// `[R - W/2, R + W/2]`, its top (left) side inside; and each pixel carries
/// the image point given by the arc's closed form (arc length -> image x,
/// radius -> image y).
#[test]
fn bent_strip_keeps_its_width() {
    let (w, h) = (240, 40);
    let src = smooth(w, h);
    let tex = texture(&src);
    let len = w as f64;
    let width = 40.0;
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), len, 61);
    // Cells 2 x 5 image pixels: the mesh is then within 0.05 image pixels of
    // the exact map (cell height x turn across a cell / 4 = 5 x 0.04 / 4).
    let ribbon = Ribbon::with_resolution(&curve, width, w, h, Resolution { columns: 120, rows: 8 }).unwrap();
    let r = len / (1.5 * PI);
    let mesh = ribbon.deformed_mesh(&arc_state(&curve, r)).unwrap();
    let scale = 2.0;
    let view = View::around(mesh.bounds().unwrap(), scale, 4).unwrap();
    let out = render(&tex, &mesh, &view);
    let centre = Point::new(0.0, r);
    let alpha_at = |p: Point| -> f64 {
        let (x, y) = view.to_canvas(p);
        if x < 0.0 || y < 0.0 || x >= out.width as f64 || y >= out.height as f64 {
            return 0.0;
        }
        out.pixel(x as u32, y as u32)[3] as f64 / 255.0
    };
    // Width along rays: integrate the coverage from the centre outwards.
    for k in 1..12 {
        let phi = 1.5 * PI * k as f64 / 12.0;
        let dir = Vector::new(phi.sin(), -phi.cos());
        let step = 0.05 / scale;
        let (mut covered, mut first) = (0.0, None);
        let mut t = 1.0;
        while t < r + width {
            let a = alpha_at(centre + dir * t);
            covered += a * step;
            if a >= 0.5 && first.is_none() {
                first = Some(t);
            }
            t += step;
        }
        let tol = 0.75 / scale;
        assert!((covered - width).abs() < tol, "ray {k}: the ribbon is {covered} wide, not {width}");
        let inner = first.unwrap();
        assert!((inner - (r - width / 2.0)).abs() < tol, "ray {k}: inner edge at radius {inner}, not {}", r - width / 2.0);
    }
    // Texture: pixels at least one image pixel inside the ribbon and away
    // from its ends carry the closed-form image point. The error bound: the
    // image's gradient (<= 13 grey/px) times the piecewise-linear mesh's
    // distance to the exact arc map (0.05 px, and the Hermite centre line's
    // distance to the arc, below 0.01 px), both scaled by up to
    // R / (R - W/2) = 1.65 on the inner side, where the image is compressed;
    // plus rounding: 3 grey levels.
    let mut checked = 0;
    for j in 0..out.height {
        for i in 0..out.width {
            let p = view.to_world(i as f64 + 0.5, j as f64 + 0.5) - centre;
            let mut phi = p.x.atan2(-p.y);
            if phi < -PI / 4.0 {
                phi += 2.0 * PI;
            }
            let (s, offset) = (r * phi, r - p.norm());
            if s < 2.0 || s > len - 2.0 || offset.abs() > width / 2.0 - 1.0 {
                continue;
            }
            let want = bilinear(&src, s * w as f64 / len, (width / 2.0 - offset) * h as f64 / width);
            let px = out.pixel(i, j);
            assert!(max_diff(px, want) <= 3.0, "pixel ({i}, {j}) at s {s}, offset {offset}: {px:?} vs {want:?}");
            checked += 1;
        }
    }
    assert!(checked > 30_000, "only {checked} pixels compared");
}

/// Between vertices the ribbon follows the beam's cubic deflection, not the
/// chords: a coarse straight curve (8 segments of 30 units) bent into an
/// exact arc of radius 51 gives a mesh whose vertices stay within 0.05 units
/// of the arc's offsets at every angle (the chords alone would be 2.1 units
/// inside the arc at mid-segment).
#[test]
fn coarse_curve_bends_smoothly_between_vertices() {
    let (w, h) = (240, 40);
    let len = w as f64;
    let width = 20.0;
    let pts: Vec<Point> = (0..9).map(|i| Point::new(30.0 * i as f64, 0.0)).collect();
    let curve = Curve::new(pts, false).unwrap();
    let ribbon = Ribbon::new(&curve, width, w, h).unwrap();
    let r = len / (1.5 * PI);
    let mesh = ribbon.deformed_mesh(&arc_state(&curve, r)).unwrap();
    let centre = Point::new(0.0, r);
    // Every grid vertex: its distance from the arc's centre against the
    // offset it carries (top row inside, at R - W/2).
    for c in 0..mesh.columns {
        for k in 0..mesh.per_column {
            let v = width / 2.0 - width * mesh.uv[mesh.index(c, k)][1] / h as f64;
            let radius = (mesh.point(c, k) - centre).norm();
            assert!((radius - (r - v)).abs() < 0.05, "column {c}, row {k}: radius {radius}, not {}", r - v);
        }
    }
}

/// Where the ribbon overlaps itself (a strip longer than the circle it is
/// wound on), the part drawn later (further along the curve) covers the
/// earlier one.
#[test]
fn overlapping_ribbon_shows_the_later_part() {
    let (w, h) = (200, 10);
    let src = smooth(w, h);
    let len = w as f64;
    let width = 10.0;
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), len, 101);
    let ribbon = Ribbon::with_resolution(&curve, width, w, h, Resolution { columns: 200, rows: 4 }).unwrap();
    let r = 150.0 / (2.0 * PI);
    let mesh = ribbon.deformed_mesh(&arc_state(&curve, r)).unwrap();
    let view = View::around(mesh.bounds().unwrap(), 4.0, 4).unwrap();
    let out = render(&texture(&src), &mesh, &view);
    let centre = Point::new(0.0, r);
    let mut checked = 0;
    for j in 0..out.height {
        for i in 0..out.width {
            let p = view.to_world(i as f64 + 0.5, j as f64 + 0.5) - centre;
            let phi = p.x.atan2(-p.y).rem_euclid(2.0 * PI);
            let (s, offset) = (r * phi, r - p.norm());
            // Inside both passes, away from the ends and the edges.
            if !(2.0..48.0).contains(&s) || offset.abs() > width / 2.0 - 0.5 {
                continue;
            }
            let later = bilinear(&src, (s + 150.0) * w as f64 / len, (width / 2.0 - offset) * h as f64 / width);
            let px = out.pixel(i, j);
            assert!(max_diff(px, later) <= 3.0, "pixel ({i}, {j}) at s {s}: {px:?}, the later pass shows {later:?}");
            checked += 1;
        }
    }
    assert!(checked > 5_000, "only {checked} pixels compared");
}

/// Signed area of each mesh triangle.
fn areas(mesh: &Mesh) -> Vec<f64> {
    mesh.triangles()
        .map(|[a, b, c]| {
            let (u, v) = (mesh.points[b] - mesh.points[a], mesh.points[c] - mesh.points[a]);
            u.x * v.y - u.y * v.x
        })
        .collect()
}

/// An L-shaped curve with two sharp corners, solved with one end clamped and
/// the other dragged: the ribbon does not tear or fold. Every triangle keeps
/// its orientation, and at each corner the shared vertex column is drawn
/// with the image's column there, across the whole width.
#[test]
fn corners_do_not_tear() {
    let (w, h) = (200, 20);
    let src = smooth(w, h);
    let tex = texture(&src);
    let mut pts = Vec::new();
    for i in 0..=20 {
        pts.push(Point::new(4.0 * i as f64, 0.0)); // along x to the first corner
    }
    for i in 1..=15 {
        pts.push(Point::new(80.0, 4.0 * i as f64)); // up to the second corner
    }
    for i in 1..=15 {
        pts.push(Point::new(80.0 + 4.0 * i as f64 / 2f64.sqrt(), 60.0 + 4.0 * i as f64 / 2f64.sqrt()));
    }
    let corners = [20, 35];
    let curve = Curve::new(pts, false).unwrap();
    let width = 10.0;
    let ribbon = Ribbon::new(&curve, width, w, h).unwrap();
    let mut problem = Problem::new(curve.clone());
    for d in [Dof::X, Dof::Y, Dof::Theta] {
        problem.constraints.set(0, d, 0.0);
    }
    let last = curve.vertex_count() - 1;
    let end = curve.points()[last];
    problem.constraints.set(last, Dof::X, end.x + 30.0);
    problem.constraints.set(last, Dof::Y, end.y - 50.0);
    let rest_state = State::rest(&curve);
    let mut solver = Solver::for_problem(&problem).unwrap();
    let eq = solver
        .solve(Step { from: &rest_state, from_loads: &[], constraints: &problem.constraints, loads: &[] })
        .unwrap();
    let rest_areas = areas(&ribbon.rest_mesh());
    assert!(rest_areas.iter().all(|a| *a < 0.0), "the rest mesh is consistently oriented");
    for state in [&rest_state, &eq.state] {
        let mesh = ribbon.deformed_mesh(state).unwrap();
        for (k, (a, a0)) in areas(&mesh).iter().zip(&rest_areas).enumerate() {
            assert!(a / a0 > 0.2, "triangle {k} flattened or flipped: area {a}, rest {a0}");
        }
        let view = View::around(mesh.bounds().unwrap(), 8.0, 4).unwrap();
        let out = render(&tex, &mesh, &view);
        let s_at = |i: usize| curve.points()[..=i].windows(2).map(|p| (p[1] - p[0]).norm()).sum::<f64>();
        for &c in &corners {
            let angle = ribbon.rest_frame(c) + state.theta(c);
            let n = Vector::new(-angle.sin(), angle.cos());
            for k in -9..=9 {
                let v = width / 2.0 * 0.9 * k as f64 / 9.0;
                let (x, y) = view.to_canvas(state.point(c) + n * v);
                let px = out.pixel(x as u32, y as u32);
                assert_eq!(px[3], 255, "corner {c}: hole at offset {v}");
                // The pixel shows the image within one image pixel of the
                // corner's column (the inner side of a corner is compressed,
                // so a nearby pixel centre may be a fraction of an image
                // pixel away from the point in the image).
                let (x_img, y_img) = (s_at(c) * w as f64 / curve.length(), (width / 2.0 - v) * h as f64 / width);
                let near = (-4..=4)
                    .flat_map(|i| (-4..=4).map(move |j| (i as f64 / 4.0, j as f64 / 4.0)))
                    .map(|(dx, dy)| max_diff(px, bilinear(&src, x_img + dx, y_img + dy)))
                    .fold(f64::INFINITY, f64::min);
                assert!(near <= 2.0, "corner {c}, offset {v}: {px:?} is {near} grey levels from the image near ({x_img}, {y_img})");
            }
        }
    }
}

/// A closed curve's last column is its first, to the last bit, with image x
/// running from 0 to the image's width.
#[test]
fn closed_curve_closes_the_ribbon() {
    let pts = vec![Point::new(0.0, 0.0), Point::new(30.0, 0.0), Point::new(30.0, 20.0), Point::new(0.0, 20.0)];
    let curve = Curve::new(pts, true).unwrap();
    let ribbon = Ribbon::with_resolution(&curve, 4.0, 100, 10, Resolution { columns: 50, rows: 3 }).unwrap();
    let mesh = ribbon.rest_mesh();
    let last = mesh.columns - 1;
    for r in 0..mesh.per_column {
        assert_eq!(mesh.point(0, r), mesh.point(last, r));
        assert_eq!(mesh.uv[mesh.index(0, r)][0], 0.0);
        assert_eq!(mesh.uv[mesh.index(last, r)][0], 100.0);
    }
    // 100 units of length at a column every 2 units, plus the repeated one.
    assert_eq!(mesh.columns, 51);
}

/// The terminal sampler: cells of 4 x 4 image pixels on the rest strip are
/// the 4 x 4 box averages of the image; cells off the ribbon are empty.
#[test]
fn sample_grid_averages_the_image() {
    let (w, h) = (128, 32);
    let src = paisley(w, h);
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), w as f64, 11);
    let ribbon = Ribbon::new(&curve, h as f64, w, h).unwrap();
    // Two empty columns of cells on each side.
    let world = Rect::new(Point::new(-8.0, -16.0), Point::new(w as f64 + 8.0, 16.0));
    let (cols, rows) = (w as usize / 4 + 4, h as usize / 4);
    let cells = sample_grid(&texture(&src), &ribbon.rest_mesh(), cols, rows, world);
    assert_eq!(cells.len(), cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let cell = cells[r * cols + c];
            if c < 2 || c >= cols - 2 {
                assert_eq!(cell, None, "cell ({c}, {r}) is off the ribbon");
                continue;
            }
            let cell = cell.expect("cell on the ribbon");
            let mut mean = [0.0; 3];
            for j in 0..4 {
                for i in 0..4 {
                    let p = src.pixel(((c - 2) * 4 + i) as u32, (r * 4 + j) as u32);
                    for k in 0..3 {
                        mean[k] += p[k] as f64 / 16.0;
                    }
                }
            }
            assert!(max_diff(cell, mean) <= 1.5, "cell ({c}, {r}): {cell:?} vs box mean {mean:?}");
            assert_eq!(cell[3], 255);
        }
    }
}

/// Bad input is refused with a clear error, never a panic.
#[test]
fn bad_input_is_refused() {
    let curve = straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), 10.0, 3);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Ribbon::new(&curve, bad, 10, 10).unwrap_err();
        assert!(e.to_string().contains("ribbon width"), "{e}");
    }
    assert!(Ribbon::new(&curve, 1.0, 0, 10).unwrap_err().to_string().contains("empty"));
    let ribbon = Ribbon::new(&curve, 1.0, 10, 10).unwrap();
    let other = State::rest(&straight(Point::new(0.0, 0.0), Vector::new(1.0, 0.0), 10.0, 4));
    assert!(ribbon.deformed_mesh(&other).is_err());
    assert!(Texture::from_rgba8(2, 2, &[0; 15]).unwrap_err().to_string().contains("16"));
    assert!(View::new(Rect::new(Point::new(0.0, 0.0), Point::new(0.0, 1.0)), 10, 10).is_err());
}

