//! SVG path -> curve: the first `<path>` of a document (or the one with a
//! given `id`; the rest shape of flexcurve's own export is passed over),
//! its first subpath, resampled to a vertex count.
//!
//! - XML is read by roxmltree, path data by kurbo (`BezPath::from_svg`):
//!   lines, quadratic and cubic Beziers, and elliptical arcs (which kurbo
//!   turns into cubics to within 0.1 user units).
//! - Transforms: the `transform` attributes of the path and of its
//!   ancestors are applied (`matrix`, `translate`, `scale`, `rotate`,
//!   `skewX`, `skewY`), as SVG composes them. The root's `viewBox`,
//!   `width` and `height` are ignored: coordinates stay in user units.
//! - y: SVG's y points down, a scene's up, so every point is `(x, -y)`.
//! - Corners: a joint between two segments of the path whose tangents turn
//!   by more than `corner_angle` is a corner, and is always a vertex.
//! - Resampling: the pieces between corners share the vertices in proportion
//!   to their length (largest remainder, at least one segment each); inside a
//!   piece vertices are evenly spaced by arc length, placed exactly on the
//!   path (kurbo's `inv_arclen`), not on a flattened copy.
//! - A subpath ending in `Z` gives a closed curve; other subpaths of the
//!   path are ignored (the count is reported).

use kurbo::{
    Affine, BezPath, ParamCurve, ParamCurveArclen, PathEl, PathSeg, Point as KPoint, Vec2,
};

use super::SvgError;
use super::transform::parse_transform;
use crate::model::Point;

/// How to import a path.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportOptions {
    /// Vertices of the resulting curve.
    pub vertices: usize,
    /// The `id` of the path element to read; the first `<path>` when `None`.
    pub id: Option<String>,
    /// A joint turning by more than this (radians) is a corner.
    pub corner_angle: f64,
}

/// Joints turning by more than 10 degrees are corners by default.
pub const DEFAULT_CORNER_ANGLE: f64 = 10.0 * std::f64::consts::PI / 180.0;

impl ImportOptions {
    pub fn new(vertices: usize) -> Self {
        ImportOptions {
            vertices,
            id: None,
            corner_angle: DEFAULT_CORNER_ANGLE,
        }
    }
}

/// A curve read from SVG, in scene coordinates (y up).
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    pub points: Vec<Point>,
    pub closed: bool,
    /// The `id` of the path read, if it has one.
    pub id: Option<String>,
    /// How many subpaths the path has (only the first is read).
    pub subpaths: usize,
    /// Indices of the vertices that are corners of the path.
    pub corners: Vec<usize>,
}

/// Reads a path of an SVG document into a polyline (see the module doc).
pub fn import(svg: &str, options: &ImportOptions) -> Result<Imported, SvgError> {
    let doc = roxmltree::Document::parse(svg).map_err(|e| SvgError::Xml(e.to_string()))?;
    let node = match &options.id {
        Some(id) => {
            let n = doc
                .descendants()
                .find(|n| n.is_element() && n.attribute("id") == Some(id.as_str()))
                .ok_or_else(|| SvgError::NotFound(format!("no element has id=\"{id}\"")))?;
            if n.tag_name().name() != "path" {
                return Err(SvgError::NotFound(format!(
                    "the element with id=\"{id}\" is a <{}>, not a <path>",
                    n.tag_name().name()
                )));
            }
            n
        }
        // (the first path but the rest shape flexcurve's own export draws
        // first with `--rest`: its edited curve comes back, not the rest)
        None => {
            let mut paths = doc.descendants().filter(|n| n.is_element() && n.tag_name().name() == "path");
            let first = paths.next().ok_or_else(|| SvgError::NotFound("the document has no <path> element".into()))?;
            if first.attribute("id") == Some(crate::svg::REST_ID) { paths.next().unwrap_or(first) } else { first }
        }
    };
    let (line, column) = {
        let p = doc.text_pos_at(node.range().start);
        (p.row as usize, p.col as usize)
    };
    let at = |m: String| SvgError::Path {
        line,
        column,
        message: m,
    };
    let d = node
        .attribute("d")
        .ok_or_else(|| at("the <path> has no `d` attribute".into()))?;
    let path = BezPath::from_svg(&flush_tiny_numbers(d)).map_err(|e| at(format!("bad path data: {e}")))?;

    // Transforms from the path up to the root: SVG applies the innermost
    // first, so the total is outer * ... * inner.
    let mut affine = Affine::IDENTITY;
    for anc in node.ancestors().filter(|n| n.is_element()) {
        if let Some(t) = anc.attribute("transform") {
            let p = doc.text_pos_at(anc.range().start);
            let t = parse_transform(t).map_err(|m| SvgError::Path {
                line: p.row as usize,
                column: p.col as usize,
                message: format!("bad transform: {m}"),
            })?;
            affine = t * affine;
        }
    }
    let flip = Affine::new([1.0, 0.0, 0.0, -1.0, 0.0, 0.0]);
    let path = flip * affine * path;

    let subpaths = path
        .elements()
        .iter()
        .filter(|e| matches!(e, PathEl::MoveTo(_)))
        .count();
    let (segs, closed) = first_subpath(&path);
    let size = bounding_size(&segs);
    if !size.is_finite() {
        return Err(at(
            "the path has coordinates that are not finite numbers".into()
        ));
    }
    let tiny = 1e-12 * size.max(f64::MIN_POSITIVE);
    let accuracy = 1e-9 * size.max(f64::MIN_POSITIVE);
    let segs: Vec<PathSeg> = segs
        .into_iter()
        .filter(|s| s.arclen(accuracy) > tiny)
        .collect();
    if segs.is_empty() {
        return Err(at("the path's first subpath has zero length".into()));
    }
    if segs.iter().any(|s| !s.arclen(accuracy).is_finite()) {
        return Err(at(
            "the path is too large: its length overflows (coordinates near 1e308?)".into(),
        ));
    }
    let min = if closed { 3 } else { 2 };
    if options.vertices < min {
        return Err(SvgError::Vertices(format!(
            "{} curve needs at least {min} vertices, asked for {}",
            if closed { "a closed" } else { "an open" },
            options.vertices
        )));
    }
    let (points, corners) = resample(
        &segs,
        closed,
        options.vertices,
        options.corner_angle,
        accuracy,
    )?;
    Ok(Imported {
        points: points.into_iter().map(|p| Point::new(p.x, p.y)).collect(),
        closed,
        id: node.attribute("id").map(str::to_string),
        subpaths,
        corners,
    })
}

/// Path data with every number of magnitude below `1e-100` written as 0.
/// kurbo turns an arc into curves through the squares of its endpoints'
/// difference, which underflow to zero for endpoints that close (a debug
/// assertion there panics, and a release build divides by zero); no
/// geometry is that small.
fn flush_tiny_numbers(d: &str) -> std::borrow::Cow<'_, str> {
    let b = d.as_bytes();
    let digits = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut out = String::new();
    let (mut copied, mut i) = (0, 0);
    while i < b.len() {
        let start = i;
        let mut j = if b[i] == b'+' || b[i] == b'-' { i + 1 } else { i };
        let int_end = digits(j);
        let mut end = int_end;
        if end < b.len() && b[end] == b'.' {
            end = digits(end + 1);
        }
        // a mantissa needs a digit
        if end == j || (end == j + 1 && b[j] == b'.') {
            i += 1;
            continue;
        }
        j = end;
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let k = if j + 1 < b.len() && (b[j + 1] == b'+' || b[j + 1] == b'-') { j + 2 } else { j + 1 };
            if digits(k) > k {
                end = digits(k);
            }
        }
        let tiny = d[start..end].parse::<f64>().is_ok_and(|v| v != 0.0 && v.abs() < 1e-100);
        if tiny {
            out.push_str(&d[copied..start]);
            out.push_str(" 0 ");
            copied = end;
        }
        i = end;
    }
    if copied == 0 {
        return std::borrow::Cow::Borrowed(d);
    }
    out.push_str(&d[copied..]);
    std::borrow::Cow::Owned(out)
}

/// The segments of the first subpath and whether it is closed (its closing
/// line included when the subpath ends with `Z`).
fn first_subpath(path: &BezPath) -> (Vec<PathSeg>, bool) {
    let mut start = None;
    let mut last = KPoint::ORIGIN;
    let mut segs = Vec::new();
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                if start.is_some() {
                    break;
                }
                start = Some(p);
                last = p;
            }
            PathEl::LineTo(p) => {
                segs.push(PathSeg::Line(kurbo::Line::new(last, p)));
                last = p;
            }
            PathEl::QuadTo(a, p) => {
                segs.push(PathSeg::Quad(kurbo::QuadBez::new(last, a, p)));
                last = p;
            }
            PathEl::CurveTo(a, b, p) => {
                segs.push(PathSeg::Cubic(kurbo::CubicBez::new(last, a, b, p)));
                last = p;
            }
            PathEl::ClosePath => {
                let s = start.unwrap_or(last);
                segs.push(PathSeg::Line(kurbo::Line::new(last, s)));
                return (segs, true);
            }
        }
    }
    (segs, false)
}

fn bounding_size(segs: &[PathSeg]) -> f64 {
    let mut lo = KPoint::new(f64::INFINITY, f64::INFINITY);
    let mut hi = KPoint::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut any_bad = false;
    for s in segs {
        let pts: Vec<KPoint> = match *s {
            PathSeg::Line(l) => vec![l.p0, l.p1],
            PathSeg::Quad(q) => vec![q.p0, q.p1, q.p2],
            PathSeg::Cubic(c) => vec![c.p0, c.p1, c.p2, c.p3],
        };
        for p in pts {
            any_bad |= !(p.x.is_finite() && p.y.is_finite());
            lo = KPoint::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = KPoint::new(hi.x.max(p.x), hi.y.max(p.y));
        }
    }
    if any_bad {
        f64::INFINITY
    } else {
        (hi.x - lo.x).max(hi.y - lo.y)
    }
}

/// Unit tangent at the start (`end == false`) or end of a segment, from
/// its control polygon (a Bezier is tangent to its first and last non-zero
/// control legs).
fn tangent(seg: &PathSeg, end: bool) -> Vec2 {
    let pts: Vec<KPoint> = match *seg {
        PathSeg::Line(l) => vec![l.p0, l.p1],
        PathSeg::Quad(q) => vec![q.p0, q.p1, q.p2],
        PathSeg::Cubic(c) => vec![c.p0, c.p1, c.p2, c.p3],
    };
    let n = pts.len();
    let v = if end {
        (0..n - 1)
            .rev()
            .map(|i| pts[n - 1] - pts[i])
            .find(|v| v.hypot() > 0.0)
    } else {
        (1..n).map(|i| pts[i] - pts[0]).find(|v| v.hypot() > 0.0)
    };
    let v = v.unwrap_or(Vec2::new(1.0, 0.0));
    v / v.hypot()
}

fn turn(a: Vec2, b: Vec2) -> f64 {
    a.cross(b).atan2(a.dot(b)).abs()
}

/// Splits the path at its corners into pieces, shares the vertices among
/// them and spaces them evenly by arc length inside each piece.
fn resample(
    segs: &[PathSeg],
    closed: bool,
    vertices: usize,
    corner_angle: f64,
    accuracy: f64,
) -> Result<(Vec<KPoint>, Vec<usize>), SvgError> {
    let m = segs.len();
    // Joint j is between segment j - 1 and segment j.
    let is_corner = |j: usize| {
        turn(
            tangent(&segs[(j + m - 1) % m], true),
            tangent(&segs[j % m], false),
        ) > corner_angle
    };
    let mut cuts: Vec<usize> = (1..m).filter(|&j| is_corner(j)).collect();
    let rotate_start = closed && !cuts.is_empty() && !is_corner(0);
    // A closed path whose start is not a corner starts at its first corner.
    let order: Vec<usize> = if rotate_start {
        (0..m).map(|i| (i + cuts[0]) % m).collect()
    } else {
        (0..m).collect()
    };
    if rotate_start {
        let first = cuts[0];
        cuts = cuts
            .iter()
            .map(|&c| (c + m - first) % m)
            .filter(|&c| c != 0)
            .collect();
    }
    let mut pieces: Vec<Vec<PathSeg>> = Vec::new();
    let mut current = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        if cuts.contains(&k) {
            pieces.push(std::mem::take(&mut current));
        }
        current.push(segs[i]);
    }
    pieces.push(current);
    let lengths: Vec<Vec<f64>> = pieces
        .iter()
        .map(|p| p.iter().map(|s| s.arclen(accuracy)).collect())
        .collect();
    let totals: Vec<f64> = lengths.iter().map(|l| l.iter().sum()).collect();

    let segments = if closed { vertices } else { vertices - 1 };
    let k = pieces.len();
    if segments < k {
        let need = if closed { k } else { k + 1 };
        return Err(SvgError::Vertices(format!(
            "the path has {} sharp corners, each kept as a vertex: ask for at least {need} vertices, not {vertices}",
            if closed { k } else { k - 1 }
        )));
    }
    let shares = apportion(&totals, segments);

    let mut points = Vec::with_capacity(vertices);
    let mut corners = Vec::new();
    for (p, piece) in pieces.iter().enumerate() {
        if p > 0 || (closed && k > 1) || (closed && is_corner(0)) {
            corners.push(points.len());
        }
        let n = shares[p];
        for i in 0..n {
            let s = totals[p] * (i as f64 / n as f64);
            points.push(point_at(piece, &lengths[p], s, accuracy));
        }
    }
    if !closed {
        let last = pieces[k - 1]
            .last()
            .map(|s| s.end())
            .unwrap_or(KPoint::ORIGIN);
        points.push(last);
    }
    corners.dedup();
    Ok((points, corners))
}

/// The point at arc length `s` along a chain of segments.
fn point_at(piece: &[PathSeg], lengths: &[f64], mut s: f64, accuracy: f64) -> KPoint {
    for (seg, &len) in piece.iter().zip(lengths) {
        if s <= len || std::ptr::eq(seg, piece.last().unwrap_or(seg)) {
            let t = if s <= 0.0 {
                0.0
            } else {
                seg.inv_arclen(s.min(len), accuracy)
            };
            return seg.eval(t);
        }
        s -= len;
    }
    piece.first().map(|s| s.start()).unwrap_or(KPoint::ORIGIN)
}

/// Splits `total` segments among pieces in proportion to `lengths`, at
/// least one each, by largest remainder (ties to the earlier piece).
fn apportion(lengths: &[f64], total: usize) -> Vec<usize> {
    let k = lengths.len();
    let sum: f64 = lengths.iter().sum();
    let spare = total - k;
    let ideal: Vec<f64> = lengths.iter().map(|l| spare as f64 * l / sum).collect();
    let mut shares: Vec<usize> = ideal.iter().map(|x| 1 + x.floor() as usize).collect();
    let mut left = total - shares.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (ideal[a] - ideal[a].floor(), ideal[b] - ideal[b].floor());
        rb.partial_cmp(&ra)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        shares[i] += 1;
        left -= 1;
    }
    shares
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apportion_sums_and_is_proportional() {
        assert_eq!(apportion(&[1.0, 1.0, 2.0], 8), vec![2, 2, 4]);
        assert_eq!(apportion(&[1.0, 100.0], 3), vec![1, 2]);
        let s = apportion(&[3.0, 1.0, 1.0, 1.0], 10);
        assert_eq!(s.iter().sum::<usize>(), 10);
    }
}
