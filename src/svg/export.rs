//! Curve -> SVG: the deformed curve as its polyline and as a smooth path,
//! the pins, and optionally the rest shape.
//!
//! ## The smooth path (the paper's section 5)
//! A uniform subdivision curve is attached to the coarse rest curve and the
//! deformed coarse curve is subdivided by the same scheme, so the smooth
//! curve keeps a one-to-one correspondence with the rest one. The scheme is
//! the interpolating four-point scheme of Dyn, Levin and Gregory (1987) with
//! tension `w = 1/16`: each level keeps every point and inserts between
//! `p1` and `p2` the point `(-p0 + 9 p1 + 9 p2 - p3) / 16`. Its limit is C1
//! and passes through every vertex of the solved curve, so pins and dragged
//! vertices lie exactly on the drawn curve (an approximating B-spline would
//! pull the curve off them).
//!
//! Corners stay sharp: a vertex where the rest polyline turns by more than
//! the corner angle (default [`DEFAULT_CORNER_ANGLE`]) splits the curve into
//! pieces that are subdivided separately, as open chains whose end points are
//! extended by reflection (`p(-1) = 2 p0 - p1`), so their ends stay put.
//!
//! ## Coordinates
//! Scene coordinates are y up, SVG's y down: every point is written as
//! `(x, -y)`. The `viewBox` is fitted to everything drawn with a 5 % margin;
//! the larger side is 800 px wide; stroke widths are fractions of the
//! drawing's size, so they look the same at any scale. Numbers are rounded
//! to 1e-6 of the drawing's size, so the same input gives the same bytes.

use std::fmt::Write;

use crate::model::{Curve, Dof, Point, Problem, State};

/// A rest turning angle above 30 degrees makes a vertex a corner by default.
pub const DEFAULT_CORNER_ANGLE: f64 = 30.0 * std::f64::consts::PI / 180.0;

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// The deformed polyline (thin, with a dot on each vertex up to 300).
    pub polyline: bool,
    /// The deformed curve smoothed by subdivision.
    pub smooth: bool,
    /// The rest shape, dashed grey.
    pub rest: bool,
    /// Markers on constrained vertices.
    pub pins: bool,
    /// Subdivision levels of the smooth path (each doubles the segments).
    pub levels: u32,
    /// Rest turning angle (radians) above which a vertex is a sharp corner.
    pub corner_angle: f64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            polyline: true,
            smooth: true,
            rest: false,
            pins: true,
            levels: 3,
            corner_angle: DEFAULT_CORNER_ANGLE,
        }
    }
}

/// Turning angle of the rest polyline at each vertex (0 at the ends of an
/// open curve), in radians, in [0, pi].
pub fn rest_turning(curve: &Curve) -> Vec<f64> {
    let p = curve.points();
    let n = p.len();
    (0..n)
        .map(|i| {
            if !curve.is_closed() && (i == 0 || i == n - 1) {
                return 0.0;
            }
            let a = p[i] - p[(i + n - 1) % n];
            let b = p[(i + 1) % n] - p[i];
            (a.x * b.y - a.y * b.x).atan2(a.dot(&b)).abs()
        })
        .collect()
}

/// The vertices kept sharp: those whose rest turning angle exceeds `angle`.
pub fn corners(curve: &Curve, angle: f64) -> Vec<bool> {
    rest_turning(curve).into_iter().map(|t| t > angle).collect()
}

/// One level of the four-point scheme on an open chain (ends extended by
/// reflection).
fn four_point_open(p: &[Point]) -> Vec<Point> {
    let n = p.len();
    if n < 2 {
        return p.to_vec();
    }
    let get = |i: isize| -> Point {
        if i < 0 {
            Point::from(2.0 * p[0].coords - p[1].coords)
        } else if i as usize >= n {
            Point::from(2.0 * p[n - 1].coords - p[n - 2].coords)
        } else {
            p[i as usize]
        }
    };
    let mut out = Vec::with_capacity(2 * n - 1);
    for i in 0..n - 1 {
        let i = i as isize;
        out.push(get(i));
        out.push(insert(get(i - 1), get(i), get(i + 1), get(i + 2)));
    }
    out.push(p[n - 1]);
    out
}

fn four_point_closed(p: &[Point]) -> Vec<Point> {
    let n = p.len();
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        out.push(p[i]);
        out.push(insert(
            p[(i + n - 1) % n],
            p[i],
            p[(i + 1) % n],
            p[(i + 2) % n],
        ));
    }
    out
}

fn insert(p0: Point, p1: Point, p2: Point, p3: Point) -> Point {
    Point::from((-p0.coords + 9.0 * p1.coords + 9.0 * p2.coords - p3.coords) / 16.0)
}

/// Subdivides a polyline `levels` times by the four-point scheme, keeping
/// the vertices flagged in `corners` sharp. Returns the points of the
/// smooth polyline (for a closed curve, without repeating the first), which
/// contain every input point: input vertex `i` is output point
/// `i * 2^levels`.
pub fn smooth(points: &[Point], closed: bool, corners: &[bool], levels: u32) -> Vec<Point> {
    let n = points.len();
    if n < 3 || levels == 0 {
        return points.to_vec();
    }
    let is_corner = |i: usize| corners.get(i).copied().unwrap_or(false);
    let sub_open = |chain: &[Point]| (0..levels).fold(chain.to_vec(), |c, _| four_point_open(&c));
    if closed {
        let Some(first) = (0..n).find(|&i| is_corner(i)) else {
            return (0..levels).fold(points.to_vec(), |c, _| four_point_closed(&c));
        };
        // Pieces from corner to corner, rotated to start at the first corner,
        // then rotated back so that output point 0 is input vertex 0.
        let mut out = Vec::new();
        let mut start = first;
        loop {
            let mut end = (start + 1) % n;
            while !is_corner(end) {
                end = (end + 1) % n;
            }
            let mut chain = vec![points[start]];
            let mut i = start;
            loop {
                i = (i + 1) % n;
                chain.push(points[i]);
                if i == end {
                    break;
                }
            }
            let s = sub_open(&chain);
            out.extend_from_slice(&s[..s.len() - 1]);
            start = end;
            if start == first {
                break;
            }
        }
        let shift = first << levels;
        let len = out.len();
        (0..len)
            .map(|k| out[(k + len - shift % len) % len])
            .collect()
    } else {
        let mut out = Vec::new();
        let mut start = 0;
        for i in 1..n {
            if i == n - 1 || is_corner(i) {
                let s = sub_open(&points[start..=i]);
                let take = if i == n - 1 { s.len() } else { s.len() - 1 };
                out.extend_from_slice(&s[..take]);
                start = i;
            }
        }
        out
    }
}

struct Fmt {
    decimals: usize,
}

impl Fmt {
    fn num(&self, v: f64) -> String {
        let mut s = format!("{:.*}", self.decimals, v);
        if s.contains('.') {
            while s.ends_with('0') {
                s.pop();
            }
            if s.ends_with('.') {
                s.pop();
            }
        }
        if s == "-0" { "0".into() } else { s }
    }

    /// A point in SVG coordinates (y flipped).
    fn pt(&self, p: Point) -> String {
        format!("{} {}", self.num(p.x), self.num(-p.y))
    }

    fn path(&self, pts: &[Point], closed: bool) -> String {
        let mut d = String::new();
        for (i, p) in pts.iter().enumerate() {
            d.push_str(if i == 0 { "M" } else { " L" });
            d.push_str(&self.pt(*p));
        }
        if closed {
            d.push_str(" Z");
        }
        d
    }
}

/// Writes the curve of `problem` in `state` as an SVG document (see the
/// module doc). The result is deterministic: the same inputs give the same
/// bytes.
pub fn export(problem: &Problem, state: &State, options: &ExportOptions) -> String {
    let curve = &problem.curve;
    let closed = curve.is_closed();
    let points = state.points();
    let sharp = corners(curve, options.corner_angle);
    let smooth_pts = if options.smooth {
        smooth(&points, closed, &sharp, options.levels)
    } else {
        Vec::new()
    };
    let rest_pts: Vec<Point> = if options.rest {
        smooth(curve.points(), closed, &sharp, options.levels)
    } else {
        Vec::new()
    };

    // Bounds of everything drawn.
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points.iter().chain(&smooth_pts).chain(&rest_pts) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let size = (hi - lo).amax().max(1e-9);
    let margin = 0.05 * size + 0.0;
    let (x0, x1) = (lo.x - margin, hi.x + margin);
    let (y0, y1) = (-hi.y - margin, -lo.y + margin);
    let (w, h) = (x1 - x0, y1 - y0);
    let decimals = ((6.0 - size.log10().floor()).max(0.0) as usize).min(15);
    let f = Fmt { decimals };
    let px = 800.0 / w.max(h);
    let stroke = 0.004 * size;

    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" \
         width=\"{}\" height=\"{}\" viewBox=\"{} {} {} {}\">",
        Fmt { decimals: 1 }.num(w * px),
        Fmt { decimals: 1 }.num(h * px),
        f.num(x0),
        f.num(y0),
        f.num(w),
        f.num(h)
    );
    let _ = writeln!(
        s,
        "  <title>flexcurve: {} {} curve, {} vertices, {} model</title>",
        if closed { "closed" } else { "open" },
        if sharp.iter().any(|&c| c) {
            "cornered"
        } else {
            "smooth"
        },
        curve.vertex_count(),
        problem.model.name()
    );
    let _ = writeln!(
        s,
        "  <rect id=\"background\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
        f.num(x0),
        f.num(y0),
        f.num(w),
        f.num(h)
    );
    let layer = |s: &mut String, id: &str| {
        let _ = writeln!(
            s,
            "  <g id=\"{id}\" inkscape:groupmode=\"layer\" inkscape:label=\"{id}\">"
        );
    };
    if options.rest {
        layer(&mut s, "rest");
        let _ = writeln!(
            s,
            "    <path id=\"{}\" d=\"{}\" fill=\"none\" stroke=\"#9a9a9a\" stroke-width=\"{}\" \
             stroke-dasharray=\"{} {}\" stroke-linejoin=\"round\"/>",
            super::REST_ID,
            f.path(&rest_pts, closed),
            f.num(0.6 * stroke),
            f.num(3.0 * stroke),
            f.num(2.0 * stroke)
        );
        s.push_str("  </g>\n");
    }
    if options.smooth {
        layer(&mut s, "smooth");
        let _ = writeln!(
            s,
            "    <path id=\"smooth-curve\" d=\"{}\" fill=\"none\" stroke=\"#1a1a1a\" stroke-width=\"{}\" \
             stroke-linejoin=\"miter\" stroke-miterlimit=\"10\" stroke-linecap=\"round\"/>",
            f.path(&smooth_pts, closed),
            f.num(stroke)
        );
        s.push_str("  </g>\n");
    }
    if options.polyline {
        layer(&mut s, "polyline");
        let width = if options.smooth { 0.4 * stroke } else { stroke };
        let _ = writeln!(
            s,
            "    <path id=\"polyline-curve\" d=\"{}\" fill=\"none\" stroke=\"#2b6cb0\" stroke-width=\"{}\" \
             stroke-linejoin=\"round\"/>",
            f.path(&points, closed),
            f.num(width)
        );
        if points.len() <= 300 {
            let mut d = String::new();
            for (i, p) in points.iter().enumerate() {
                if i > 0 {
                    d.push(' ');
                }
                let _ = write!(d, "M{} h0", f.pt(*p));
            }
            let _ = writeln!(
                s,
                "    <path id=\"vertices\" d=\"{d}\" fill=\"none\" stroke=\"#2b6cb0\" stroke-width=\"{}\" stroke-linecap=\"round\"/>",
                f.num(2.5 * width.max(0.5 * stroke))
            );
        }
        s.push_str("  </g>\n");
    }
    if options.pins && !problem.constraints.is_empty() {
        layer(&mut s, "pins");
        let r = 2.0 * stroke;
        let mut vertices: Vec<usize> = problem.constraints.iter().map(|c| c.vertex).collect();
        vertices.dedup();
        for v in vertices {
            let c = &problem.constraints;
            let (x, y, t) = (
                c.is_set(v, Dof::X),
                c.is_set(v, Dof::Y),
                c.is_set(v, Dof::Theta),
            );
            let p = state.point(v);
            let mut kinds = Vec::new();
            let _ = write!(
                s,
                "    <g id=\"pin-{v}\" stroke=\"#c53030\" stroke-width=\"{}\">",
                f.num(0.5 * stroke)
            );
            if x && y {
                kinds.push("position");
                let _ = write!(
                    s,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"#c53030\"/>",
                    f.num(p.x),
                    f.num(-p.y),
                    f.num(r)
                );
            } else if x || y {
                // A sliding pin: a hollow circle on a rail along the free axis.
                kinds.push(if x { "x" } else { "y" });
                let (dx, dy) = if x { (0.0, 2.5 * r) } else { (2.5 * r, 0.0) };
                let _ = write!(
                    s,
                    "<path d=\"M{} L{}\"/><circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"white\"/>",
                    f.pt(Point::new(p.x - dx, p.y - dy)),
                    f.pt(Point::new(p.x + dx, p.y + dy)),
                    f.num(p.x),
                    f.num(-p.y),
                    f.num(r)
                );
            }
            if t {
                kinds.push("theta");
                let q = 1.8 * r;
                let _ = write!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>",
                    f.num(p.x - q),
                    f.num(-p.y - q),
                    f.num(2.0 * q),
                    f.num(2.0 * q)
                );
            }
            let _ = writeln!(s, "<title>vertex {v}: {}</title></g>", kinds.join(", "));
        }
        s.push_str("  </g>\n");
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_point_reproduces_cubics_and_keeps_vertices() {
        // The scheme reproduces cubic polynomials: samples of y = x^3 on a
        // uniform grid get inserted points exactly on the cubic (interior).
        let p: Vec<Point> = (0..8)
            .map(|i| Point::new(i as f64, (i as f64).powi(3)))
            .collect();
        let s = four_point_open(&p);
        assert_eq!(s.len(), 15);
        for k in 2..12 {
            let x = s[k].x;
            assert!((s[k].y - x.powi(3)).abs() < 1e-9, "{k}: {:?}", s[k]);
        }
        for (i, q) in p.iter().enumerate() {
            assert_eq!(s[2 * i], *q);
        }
    }

    #[test]
    fn corners_stay_sharp_and_closed_curves_keep_their_start() {
        // A square: every vertex a corner, so smoothing changes nothing but
        // adds points on the straight sides.
        let sq = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        let s = smooth(&sq, true, &[true; 4], 2);
        assert_eq!(s.len(), 16);
        for (i, q) in sq.iter().enumerate() {
            assert_eq!(s[4 * i], *q);
        }
        assert!((s[1] - Point::new(0.25, 0.0)).norm() < 1e-15);
        // A corner only at vertex 2 of a closed curve: output point 0 is input 0.
        let hexish: Vec<Point> = (0..6)
            .map(|i| Point::new((i as f64).cos(), (i as f64).sin()))
            .collect();
        let mut c = [false; 6];
        c[2] = true;
        let s = smooth(&hexish, true, &c, 1);
        assert_eq!(s.len(), 12);
        for (i, q) in hexish.iter().enumerate() {
            assert!((s[2 * i] - q).norm() < 1e-15, "{i}");
        }
    }
}
