//! Curves given by a shape and a vertex count instead of explicit points.
//!
//! Every shape is sampled deterministically (same parameters, same points to
//! the last bit). Units are the scene's lengths; angles are in radians,
//! counter-clockwise positive, measured from the +x axis, y up.
//!
//! | shape     | closed | parameters (defaults)                                   |
//! |-----------|--------|---------------------------------------------------------|
//! | `line`    | no     | `from` ([0, 0]), `to`                                   |
//! | `arc`     | no     | `center` ([0, 0]), `radius`, `start` (0), `end`         |
//! | `circle`  | yes    | `center` ([0, 0]), `radius`, `start` (0)                |
//! | `sine`    | no     | `from` ([0, 0]), `length`, `amplitude`, `periods` (1), `phase` (0) |
//! | `polygon` | yes    | `center` ([0, 0]), `radius`, `sides`, `rotation` (0)    |
//! | `star`    | yes    | `center` ([0, 0]), `tips`, `outer`, `inner`, `rotation` (0) |
//! | `spiral`  | no     | `center` ([0, 0]), `inner` (0), `outer`, `turns`, `start` (0) |
//!
//! Sampling: `line`, `arc` and `circle` are evenly spaced by construction;
//! `sine` and `spiral` are resampled evenly by arc length (from a dense
//! polyline of at least 8 samples per vertex); `polygon` and `star` put a
//! vertex on every corner (so corners stay sharp) and split each side into the
//! same number of equal segments, which is why their `vertices` must be a
//! multiple of their corner count.

use serde::{Deserialize, Serialize};

use crate::model::{Point, Vector};

/// The most vertices a shape may ask for (protects against a typo such as
/// `"vertices": 1e12` exhausting memory).
pub const MAX_SHAPE_VERTICES: usize = 1_000_000;

/// The kinds of shape a curve can be generated from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Line,
    Arc,
    Circle,
    Sine,
    Polygon,
    Star,
    Spiral,
}

impl ShapeKind {
    pub const ALL: [ShapeKind; 7] = [
        ShapeKind::Line,
        ShapeKind::Arc,
        ShapeKind::Circle,
        ShapeKind::Sine,
        ShapeKind::Polygon,
        ShapeKind::Star,
        ShapeKind::Spiral,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Line => "line",
            ShapeKind::Arc => "arc",
            ShapeKind::Circle => "circle",
            ShapeKind::Sine => "sine",
            ShapeKind::Polygon => "polygon",
            ShapeKind::Star => "star",
            ShapeKind::Spiral => "spiral",
        }
    }

    /// Whether curves of this shape are closed.
    pub fn closed(self) -> bool {
        matches!(
            self,
            ShapeKind::Circle | ShapeKind::Polygon | ShapeKind::Star
        )
    }

    /// The parameters this shape takes besides `shape`, `vertices` and
    /// `closed`, required ones first.
    pub fn parameters(self) -> (&'static [&'static str], &'static [&'static str]) {
        match self {
            ShapeKind::Line => (&["to"], &["from"]),
            ShapeKind::Arc => (&["radius", "end"], &["center", "start"]),
            ShapeKind::Circle => (&["radius"], &["center", "start"]),
            ShapeKind::Sine => (&["length", "amplitude"], &["from", "periods", "phase"]),
            ShapeKind::Polygon => (&["radius", "sides"], &["center", "rotation"]),
            ShapeKind::Star => (&["tips", "outer", "inner"], &["center", "rotation"]),
            ShapeKind::Spiral => (&["outer", "turns"], &["center", "inner", "start"]),
        }
    }
}

/// The parameters of a shape as read from a scene (all optional; which are
/// required depends on the kind, see [`ShapeKind::parameters`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShapeParams {
    pub from: Option<[f64; 2]>,
    pub to: Option<[f64; 2]>,
    pub center: Option<[f64; 2]>,
    pub radius: Option<f64>,
    pub start: Option<f64>,
    pub end: Option<f64>,
    pub length: Option<f64>,
    pub amplitude: Option<f64>,
    pub periods: Option<f64>,
    pub phase: Option<f64>,
    pub sides: Option<usize>,
    pub tips: Option<usize>,
    pub outer: Option<f64>,
    pub inner: Option<f64>,
    pub rotation: Option<f64>,
    pub turns: Option<f64>,
}

impl ShapeParams {
    /// Names of the parameters that are set, in a fixed order.
    pub fn present(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        let mut add = |name, set: bool| {
            if set {
                v.push(name)
            }
        };
        add("from", self.from.is_some());
        add("to", self.to.is_some());
        add("center", self.center.is_some());
        add("radius", self.radius.is_some());
        add("start", self.start.is_some());
        add("end", self.end.is_some());
        add("length", self.length.is_some());
        add("amplitude", self.amplitude.is_some());
        add("periods", self.periods.is_some());
        add("phase", self.phase.is_some());
        add("sides", self.sides.is_some());
        add("tips", self.tips.is_some());
        add("outer", self.outer.is_some());
        add("inner", self.inner.is_some());
        add("rotation", self.rotation.is_some());
        add("turns", self.turns.is_some());
        v
    }
}

/// Why a shape could not be sampled: the offending field and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeError {
    pub field: &'static str,
    pub message: String,
}

fn err(field: &'static str, message: impl Into<String>) -> ShapeError {
    ShapeError {
        field,
        message: message.into(),
    }
}

fn positive(field: &'static str, v: Option<f64>) -> Result<f64, ShapeError> {
    let v = v.ok_or_else(|| err(field, format!("missing `{field}`")))?;
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(err(
            field,
            format!("`{field}` must be a positive number, found {v}"),
        ))
    }
}

fn finite(field: &'static str, v: Option<f64>, default: Option<f64>) -> Result<f64, ShapeError> {
    let v = v
        .or(default)
        .ok_or_else(|| err(field, format!("missing `{field}`")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(field, format!("`{field}` must be a finite number")))
    }
}

fn point(
    field: &'static str,
    v: Option<[f64; 2]>,
    default: Option<[f64; 2]>,
) -> Result<Point, ShapeError> {
    let p = v
        .or(default)
        .ok_or_else(|| err(field, format!("missing `{field}`: give it as [x, y]")))?;
    if p[0].is_finite() && p[1].is_finite() {
        Ok(Point::new(p[0], p[1]))
    } else {
        Err(err(field, format!("`{field}` must be finite")))
    }
}

/// Samples a shape into `vertices` points. Checks that the required
/// parameters are present and sane and that no foreign parameter is given.
pub fn sample(kind: ShapeKind, vertices: usize, p: &ShapeParams) -> Result<Vec<Point>, ShapeError> {
    let (required, optional) = kind.parameters();
    for name in p.present() {
        if !required.contains(&name) && !optional.contains(&name) {
            let mut takes: Vec<&str> = required.to_vec();
            takes.extend_from_slice(optional);
            return Err(err(
                name,
                format!(
                    "a {} takes no `{name}` (it takes {})",
                    kind.name(),
                    takes.join(", ")
                ),
            ));
        }
    }
    let min = if kind.closed() { 3 } else { 2 };
    if vertices < min {
        return Err(err(
            "vertices",
            format!(
                "a {} needs at least {min} vertices, found {vertices}",
                kind.name()
            ),
        ));
    }
    if vertices > MAX_SHAPE_VERTICES {
        return Err(err(
            "vertices",
            format!("at most {MAX_SHAPE_VERTICES} vertices, found {vertices}"),
        ));
    }
    let origin = Some([0.0, 0.0]);
    let n = vertices;
    let pts = match kind {
        ShapeKind::Line => {
            let a = point("from", p.from, origin)?;
            let b = point("to", p.to, None)?;
            if a == b {
                return Err(err(
                    "to",
                    "`to` equals `from`: a line needs two distinct ends",
                ));
            }
            (0..n)
                .map(|i| a + (b - a) * (i as f64 / (n - 1) as f64))
                .collect()
        }
        ShapeKind::Arc => {
            let c = point("center", p.center, origin)?;
            let r = positive("radius", p.radius)?;
            let a0 = finite("start", p.start, Some(0.0))?;
            let a1 = finite("end", p.end, None)?;
            if a1 == a0 {
                return Err(err("end", "`end` equals `start`: the arc sweeps no angle"));
            }
            (0..n)
                .map(|i| polar(c, r, a0 + (a1 - a0) * (i as f64 / (n - 1) as f64)))
                .collect()
        }
        ShapeKind::Circle => {
            let c = point("center", p.center, origin)?;
            let r = positive("radius", p.radius)?;
            let a0 = finite("start", p.start, Some(0.0))?;
            (0..n)
                .map(|i| polar(c, r, a0 + std::f64::consts::TAU * (i as f64 / n as f64)))
                .collect()
        }
        ShapeKind::Sine => {
            let o = point("from", p.from, origin)?;
            let len = positive("length", p.length)?;
            let amp = finite("amplitude", p.amplitude, None)?;
            let k = finite("periods", p.periods, Some(1.0))?;
            let phase = finite("phase", p.phase, Some(0.0))?;
            let f = |t: f64| {
                Point::new(
                    o.x + len * t,
                    o.y + amp * (std::f64::consts::TAU * k * t + phase).sin(),
                )
            };
            resample_param(f, n)
        }
        ShapeKind::Polygon => {
            let c = point("center", p.center, origin)?;
            let r = positive("radius", p.radius)?;
            let k = p.sides.ok_or_else(|| err("sides", "missing `sides`"))?;
            if k < 3 {
                return Err(err(
                    "sides",
                    format!("a polygon needs at least 3 sides, found {k}"),
                ));
            }
            if k > n {
                return Err(err(
                    "sides",
                    format!("{k} sides need at least {k} vertices, found {n}"),
                ));
            }
            let rot = finite("rotation", p.rotation, Some(0.0))?;
            let corners: Vec<Point> = (0..k)
                .map(|j| polar(c, r, rot + std::f64::consts::TAU * j as f64 / k as f64))
                .collect();
            subdivide_corners("sides", &corners, n)?
        }
        ShapeKind::Star => {
            let c = point("center", p.center, origin)?;
            let k = p.tips.ok_or_else(|| err("tips", "missing `tips`"))?;
            if k < 2 {
                return Err(err(
                    "tips",
                    format!("a star needs at least 2 tips, found {k}"),
                ));
            }
            if k > n / 2 {
                let need = k.saturating_mul(2);
                return Err(err(
                    "tips",
                    format!("{k} tips need at least {need} vertices, found {n}"),
                ));
            }
            let outer = positive("outer", p.outer)?;
            let inner = positive("inner", p.inner)?;
            let rot = finite("rotation", p.rotation, Some(0.0))?;
            let corners: Vec<Point> = (0..2 * k)
                .map(|j| {
                    let r = if j % 2 == 0 { outer } else { inner };
                    polar(c, r, rot + std::f64::consts::PI * j as f64 / k as f64)
                })
                .collect();
            subdivide_corners("tips", &corners, n)?
        }
        ShapeKind::Spiral => {
            let c = point("center", p.center, origin)?;
            let r0 = finite("inner", p.inner, Some(0.0))?;
            let r1 = finite("outer", p.outer, None)?;
            if r0 < 0.0 || r1 < 0.0 {
                return Err(err(
                    if r0 < 0.0 { "inner" } else { "outer" },
                    "spiral radii must not be negative",
                ));
            }
            if r0 == 0.0 && r1 == 0.0 {
                // (else every vertex is the centre: "segment 0 has zero length")
                return Err(err("outer", "`inner` and `outer` are both 0: a spiral needs a radius greater than zero"));
            }
            let turns = finite("turns", p.turns, None)?;
            if turns == 0.0 {
                return Err(err("turns", "`turns` must not be zero"));
            }
            let a0 = finite("start", p.start, Some(0.0))?;
            let f = |s: f64| {
                polar(
                    c,
                    r0 + (r1 - r0) * s,
                    a0 + std::f64::consts::TAU * turns * s,
                )
            };
            resample_param(f, n)
        }
    };
    // Finite parameters whose points (or the arc lengths they are spaced
    // by) overflow: the sizes are too large, whichever point shows it.
    if pts.iter().any(|q: &Point| !(q.x.is_finite() && q.y.is_finite())) {
        let sizes: Vec<&str> = required.iter().chain(optional).copied().filter(|n| p.present().contains(n) && *n != "vertices").collect();
        return Err(err(
            "shape",
            format!("the {}'s points overflow: its sizes ({}) are too large for floating point", kind.name(), sizes.join(", ")),
        ));
    }
    Ok(pts)
}

fn polar(c: Point, r: f64, angle: f64) -> Point {
    c + Vector::new(r * angle.cos(), r * angle.sin())
}

/// A closed polyline through `corners`, each side split into
/// `n / corners.len()` equal segments.
fn subdivide_corners(
    field: &'static str,
    corners: &[Point],
    n: usize,
) -> Result<Vec<Point>, ShapeError> {
    let k = corners.len();
    if !n.is_multiple_of(k) {
        let lo = (n / k).max(1) * k;
        return Err(err(
            "vertices",
            format!(
                "`vertices` ({n}) must be a multiple of the {k} corners set by `{field}` (for example {lo} or {}), \
                 so that every corner is a vertex and every side is split equally",
                lo + k
            ),
        ));
    }
    let m = n / k;
    let mut out = Vec::with_capacity(n);
    for j in 0..k {
        let (a, b) = (corners[j], corners[(j + 1) % k]);
        for i in 0..m {
            out.push(a + (b - a) * (i as f64 / m as f64));
        }
    }
    Ok(out)
}

/// Samples a parametric curve `f(t)`, `t` in [0, 1], at `n` parameters
/// evenly spaced by arc length (measured on a dense polyline), both ends
/// included. Every point lies exactly on the curve.
fn resample_param(f: impl Fn(f64) -> Point, n: usize) -> Vec<Point> {
    let m = (8 * n).clamp(1024, 4 * MAX_SHAPE_VERTICES);
    let dense: Vec<Point> = (0..=m).map(|i| f(i as f64 / m as f64)).collect();
    let mut cum = vec![0.0; m + 1];
    for i in 0..m {
        cum[i + 1] = cum[i] + (dense[i + 1] - dense[i]).norm();
    }
    let total = cum[m];
    let mut seg = 0;
    (0..n)
        .map(|i| {
            if i == n - 1 {
                return f(1.0);
            }
            let s = total * (i as f64 / (n - 1) as f64);
            while seg + 1 < m && cum[seg + 1] < s {
                seg += 1;
            }
            let (s0, s1) = (cum[seg], cum[seg + 1]);
            let frac = if s1 > s0 {
                ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            f((seg as f64 + frac) / m as f64)
        })
        .collect()
}

/// Resamples a polyline to `n` points evenly spaced by arc length. An open
/// polyline keeps both ends; a closed one starts at its first point and
/// spaces `n` points over its whole perimeter (the last joins the first).
/// A polyline of zero length gives `n` copies of its first point.
pub fn resample_polyline(points: &[Point], closed: bool, n: usize) -> Vec<Point> {
    if points.is_empty() || n == 0 {
        return Vec::new();
    }
    let mut pts: Vec<Point> = points.to_vec();
    if closed {
        pts.push(points[0]);
    }
    let mut cum = Vec::with_capacity(pts.len());
    cum.push(0.0);
    for w in pts.windows(2) {
        let last = *cum.last().unwrap_or(&0.0);
        cum.push(last + (w[1] - w[0]).norm());
    }
    let total = *cum.last().unwrap_or(&0.0);
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !total.is_finite() {
        return vec![points[0]; n];
    }
    let divisions = if closed { n } else { (n - 1).max(1) };
    let mut out = Vec::with_capacity(n);
    let mut seg = 0;
    for i in 0..n {
        if !closed && i == n - 1 && n > 1 {
            out.push(*pts.last().unwrap_or(&points[0]));
            break;
        }
        let s = total * (i as f64 / divisions as f64);
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let (s0, s1) = (cum[seg], cum[seg + 1]);
        let t = if s1 > s0 {
            ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(pts[seg] + (pts[seg + 1] - pts[seg]) * t);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::polyline_length;

    fn params() -> ShapeParams {
        ShapeParams::default()
    }

    #[test]
    fn circle_points_lie_on_the_circle_evenly() {
        let p = ShapeParams {
            center: Some([1.0, 2.0]),
            radius: Some(3.0),
            ..params()
        };
        let pts = sample(ShapeKind::Circle, 12, &p).unwrap();
        assert_eq!(pts.len(), 12);
        for (i, q) in pts.iter().enumerate() {
            assert!(((q - Point::new(1.0, 2.0)).norm() - 3.0).abs() < 1e-12);
            let next = pts[(i + 1) % 12];
            // chord of a 30 degree arc: 2 r sin(15 deg)
            assert!(((next - q).norm() - 6.0 * (15f64).to_radians().sin()).abs() < 1e-12);
        }
        // counter-clockwise from +x: the second vertex is above the first
        assert!(pts[1].y > pts[0].y);
    }

    #[test]
    fn sine_is_resampled_evenly_by_arc_length() {
        let p = ShapeParams {
            length: Some(10.0),
            amplitude: Some(2.0),
            periods: Some(2.0),
            ..params()
        };
        // Arc length of the true curve between consecutive samples, by
        // Simpson's rule on sqrt(1 + y'^2): equal up to the dense sampling.
        let slope = |x: f64| {
            2.0 * (std::f64::consts::TAU * 2.0 / 10.0)
                * (std::f64::consts::TAU * 2.0 * x / 10.0).cos()
        };
        let arc = |a: f64, b: f64| {
            let m = 200;
            let h = (b - a) / m as f64;
            let f = |x: f64| (1.0 + slope(x).powi(2)).sqrt();
            (0..=m)
                .map(|k| {
                    f(a + k as f64 * h)
                        * if k == 0 || k == m {
                            1.0
                        } else if k % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        }
                })
                .sum::<f64>()
                * h
                / 3.0
        };
        let pts = sample(ShapeKind::Sine, 50, &p).unwrap();
        let arcs: Vec<f64> = pts.windows(2).map(|w| arc(w[0].x, w[1].x)).collect();
        let mean = arcs.iter().sum::<f64>() / arcs.len() as f64;
        for a in &arcs {
            assert!((a - mean).abs() < 1e-3 * mean, "{a} vs {mean}");
        }
        let pts = sample(ShapeKind::Sine, 50, &p).unwrap();
        assert_eq!(pts[0], Point::new(0.0, 0.0));
        assert!((pts[49] - Point::new(10.0, 0.0)).norm() < 1e-12);
        for q in &pts {
            assert!((q.y - 2.0 * (std::f64::consts::TAU * 2.0 * q.x / 10.0).sin()).abs() < 1e-9);
        }
    }

    #[test]
    fn polygon_and_star_keep_their_corners() {
        let p = ShapeParams {
            radius: Some(1.0),
            sides: Some(4),
            ..params()
        };
        let pts = sample(ShapeKind::Polygon, 8, &p).unwrap();
        for j in 0..4 {
            let a = std::f64::consts::FRAC_PI_2 * j as f64;
            assert!((pts[2 * j] - Point::new(a.cos(), a.sin())).norm() < 1e-15);
        }
        // perimeter of a unit-circumradius square
        assert!((polyline_length(&pts, true) - 4.0 * 2f64.sqrt()).abs() < 1e-12);
        let e = sample(ShapeKind::Polygon, 10, &p).unwrap_err();
        assert_eq!(e.field, "vertices");
        assert!(e.message.contains("multiple"), "{}", e.message);

        let s = ShapeParams {
            tips: Some(5),
            outer: Some(2.0),
            inner: Some(1.0),
            ..params()
        };
        let pts = sample(ShapeKind::Star, 20, &s).unwrap();
        assert!((pts[0] - Point::new(2.0, 0.0)).norm() < 1e-15);
        let a = std::f64::consts::PI / 5.0;
        assert!((pts[2] - Point::new(a.cos(), a.sin())).norm() < 1e-15);
    }

    /// A spiral of no radius at all says so, by the field to fix (it used to
    /// be "segment 0 has zero length: remove the repeated point", of
    /// points the user never gave); one radius of 0 is a spiral from (or to)
    /// its centre.
    #[test]
    fn a_spiral_without_a_radius_names_its_radii() {
        let flat = ShapeParams { outer: Some(0.0), turns: Some(2.0), ..params() };
        let e = sample(ShapeKind::Spiral, 20, &flat).unwrap_err();
        assert_eq!(e.field, "outer");
        assert!(e.message.contains("both 0"), "{}", e.message);
        let from_centre = ShapeParams { outer: Some(1.0), turns: Some(2.0), ..params() };
        assert!(sample(ShapeKind::Spiral, 20, &from_centre).is_ok());
    }

    #[test]
    fn spiral_radius_grows_linearly_with_angle() {
        let p = ShapeParams {
            inner: Some(1.0),
            outer: Some(3.0),
            turns: Some(2.0),
            ..params()
        };
        let pts = sample(ShapeKind::Spiral, 200, &p).unwrap();
        assert!((pts[0] - Point::new(1.0, 0.0)).norm() < 1e-12);
        assert!((pts[199] - Point::new(3.0, 0.0)).norm() < 1e-9);
        let lens: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let mean = lens.iter().sum::<f64>() / lens.len() as f64;
        assert!(lens.iter().all(|l| (l - mean).abs() < 1e-2 * mean));
    }

    #[test]
    fn arc_and_line_ends_are_exact() {
        let p = ShapeParams {
            radius: Some(2.0),
            start: Some(0.0),
            end: Some(std::f64::consts::PI),
            ..params()
        };
        let pts = sample(ShapeKind::Arc, 5, &p).unwrap();
        assert_eq!(pts[0], Point::new(2.0, 0.0));
        assert!((pts[2] - Point::new(0.0, 2.0)).norm() < 1e-15);
        assert!((pts[4] - Point::new(-2.0, 0.0)).norm() < 1e-15);
        let l = ShapeParams {
            from: Some([1.0, 1.0]),
            to: Some([4.0, 5.0]),
            ..params()
        };
        let pts = sample(ShapeKind::Line, 6, &l).unwrap();
        assert_eq!(pts[5], Point::new(4.0, 5.0));
        assert!((pts[1] - Point::new(1.6, 1.8)).norm() < 1e-15);
    }

    #[test]
    fn foreign_and_missing_parameters_are_named() {
        let p = ShapeParams {
            radius: Some(1.0),
            from: Some([0.0, 0.0]),
            ..params()
        };
        let e = sample(ShapeKind::Circle, 10, &p).unwrap_err();
        assert_eq!(e.field, "from");
        assert!(e.message.contains("radius, center, start"), "{}", e.message);
        let e = sample(ShapeKind::Circle, 10, &params()).unwrap_err();
        assert_eq!(e.field, "radius");
        let e = sample(
            ShapeKind::Circle,
            2,
            &ShapeParams {
                radius: Some(1.0),
                ..params()
            },
        )
        .unwrap_err();
        assert_eq!(e.field, "vertices");
    }

    #[test]
    fn resample_closed_square_evenly() {
        let sq = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        let r = resample_polyline(&sq, true, 8);
        assert_eq!(r.len(), 8);
        assert!((r[1] - Point::new(0.5, 0.0)).norm() < 1e-15);
        assert!((r[3] - Point::new(1.0, 0.5)).norm() < 1e-15);
        assert!((r[7] - Point::new(0.0, 0.5)).norm() < 1e-15);
    }
}
