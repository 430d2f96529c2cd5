//! Helpers shared by the solver tests: deterministic random numbers and
//! curve builders.
#![allow(dead_code)]

use flexcurve::model::{Constraints, Curve, Dof, Point, State};

/// A small deterministic generator (SplitMix64), so tests need no seed file.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A straight open curve of `n` vertices along +x, segments of length `h`.
pub fn straight(n: usize, h: f64) -> Curve {
    Curve::new((0..n).map(|i| Point::new(i as f64 * h, 0.0)).collect(), false).unwrap()
}

/// Clamps vertex `v` at its rest place (x, y and rotation held).
pub fn clamp(constraints: &mut Constraints, curve: &Curve, v: usize) {
    let p = curve.points()[v];
    constraints.set(v, Dof::X, p.x);
    constraints.set(v, Dof::Y, p.y);
    constraints.set(v, Dof::Theta, 0.0);
}

/// A straight column of `n` unit segments along +x, clamped at vertex 0,
/// its last vertex pinned at `ratio` of its length from the clamp (pushed
/// toward it for `ratio < 1`).
pub fn pinned_column(n: usize, ratio: f64) -> (Curve, Constraints) {
    let curve = straight(n, 1.0);
    let mut cons = Constraints::new();
    clamp(&mut cons, &curve, 0);
    cons.set(n - 1, Dof::X, ratio * (n - 1) as f64);
    cons.set(n - 1, Dof::Y, 0.0);
    (curve, cons)
}

/// How far the curve of `s` strays from the x axis: the largest |y|.
pub fn sway(s: &State) -> f64 {
    (0..s.vertex_count()).map(|v| s.point(v).y.abs()).fold(0.0, f64::max)
}

/// How far apart two states of one curve are: the largest distance between
/// a vertex's two places.
pub fn apart(a: &State, b: &State) -> f64 {
    (0..a.vertex_count()).map(|v| (a.point(v) - b.point(v)).norm()).fold(0.0, f64::max)
}

/// Signed turning angle of the polyline at each interior vertex (every
/// vertex when closed).
pub fn turning(pts: &[Point], closed: bool) -> Vec<f64> {
    let n = pts.len();
    let idx: Vec<usize> = if closed {
        (0..n).collect()
    } else {
        (1..n - 1).collect()
    };
    idx.into_iter()
        .map(|i| {
            let a = pts[i] - pts[(i + n - 1) % n];
            let b = pts[(i + 1) % n] - pts[i];
            (a.x * b.y - a.y * b.x).atan2(a.dot(&b))
        })
        .collect()
}

/// Pearson correlation of two equally long series.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}
