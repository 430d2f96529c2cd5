//! The headless model of an elastic curve: rest shape, material, constraints,
//! loads and the state of the unknowns. Everything here is validated on
//! construction and knows nothing of files or terminals.
//!
//! Units and conventions: lengths in the scene's own units, angles in radians,
//! counter-clockwise positive, y up. Every vertex carries three unknowns
//! `(x, y, theta)`; `theta` is the vertex's rotation since the rest shape
//! (zero at rest) and may grow past `2 pi` when a curve is twisted into loops.

mod error;

pub use error::ModelError;

use nalgebra::{Point2, Vector2};

/// A point of the plane, in world units (y up).
pub type Point = Point2<f64>;
/// A displacement or force of the plane.
pub type Vector = Vector2<f64>;

/// One of a vertex's three degrees of freedom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    X,
    Y,
    Theta,
}

impl Dof {
    pub const ALL: [Dof; 3] = [Dof::X, Dof::Y, Dof::Theta];

    /// Position of this dof within a vertex's block of three unknowns.
    pub fn offset(self) -> usize {
        match self {
            Dof::X => 0,
            Dof::Y => 1,
            Dof::Theta => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Theta => "theta",
        }
    }
}

/// The rest shape: a polyline, open or closed. Sharp corners need nothing
/// special, each segment keeps its own rest direction and the joint between
/// two segments is kept elastically (a rigid joint).
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    points: Vec<Point>,
    closed: bool,
}

impl Curve {
    /// Validates the polyline: finite coordinates, at least two vertices (three
    /// when closed), no zero-length segment.
    pub fn new(points: Vec<Point>, closed: bool) -> Result<Self, ModelError> {
        let min = if closed { 3 } else { 2 };
        if points.len() < min {
            return Err(ModelError::TooFewVertices { count: points.len(), closed, min });
        }
        for (i, p) in points.iter().enumerate() {
            if !p.x.is_finite() || !p.y.is_finite() {
                return Err(ModelError::NonFinite { what: format!("curve point {i}") });
            }
        }
        let curve = Curve { points, closed };
        // (the largest coordinate's magnitude, which cannot overflow as the
        // bounding box's size can)
        let reach = curve.points.iter().map(|p| p.x.abs().max(p.y.abs())).fold(0.0, f64::max);
        let scale = curve.bounding_size().min(2.0 * reach).max(f64::MIN_POSITIVE);
        let mut shortest = f64::INFINITY;
        for (e, (a, b)) in curve.segments().enumerate() {
            let len = (curve.points[b] - curve.points[a]).norm();
            if !len.is_finite() {
                return Err(ModelError::OverflowingSegment { segment: e, from: a, to: b });
            }
            if len <= 1e-12 * scale {
                return Err(ModelError::ZeroLengthSegment { segment: e, from: a, to: b, length: len, size: scale });
            }
            shortest = shortest.min(len);
        }
        for (i, p) in curve.points.iter().enumerate() {
            for (dof, value) in [p.x, p.y].into_iter().enumerate() {
                check_resolved(value, dof, shortest, || format!("curve point {i}'s {}", DOF_NAMES[dof]))?;
            }
        }
        Ok(curve)
    }

    pub fn points(&self) -> &[Point] {
        &self.points
    }

    pub fn is_closed(&self) -> bool {
        self.closed
    }

    pub fn vertex_count(&self) -> usize {
        self.points.len()
    }

    pub fn segment_count(&self) -> usize {
        if self.closed { self.points.len() } else { self.points.len() - 1 }
    }

    /// The segments as pairs of vertex indices, in order; a closed curve's
    /// last segment joins the last vertex to the first.
    pub fn segments(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let n = self.points.len();
        (0..self.segment_count()).map(move |e| (e, (e + 1) % n))
    }

    /// Sum of the rest segment lengths.
    pub fn length(&self) -> f64 {
        polyline_length(&self.points, self.closed)
    }

    /// Largest extent of the bounding box (a length scale for tolerances).
    pub fn bounding_size(&self) -> f64 {
        let (mut lo, mut hi) = (self.points[0], self.points[0]);
        for p in &self.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (hi - lo).amax()
    }
}

/// How finely positions and rotations must resolve: a coordinate rounds at
/// `eps` of its magnitude, and must round at most this fraction of the
/// curve's shortest segment (a rotation: of a radian). Past that a solve
/// cannot tell its residual from rounding, and would call any state
/// converged (a reviewer's state turned by 1e20 radians "converged" at a
/// residual of 21).
pub const RESOLUTION: f64 = 1e-6;

/// The largest coordinate magnitude that resolves a curve whose shortest
/// segment is `shortest` (see [`RESOLUTION`]): about 4.5e9 segments.
pub fn position_limit(shortest: f64) -> f64 {
    RESOLUTION / f64::EPSILON * shortest
}

/// The largest rotation magnitude that resolves (see [`RESOLUTION`]):
/// about 4.5e9 radians.
pub const ROTATION_LIMIT: f64 = RESOLUTION / f64::EPSILON;

const POSITION_WHY: &str = "(some 4.5e9 of its shortest segments) double precision cannot resolve the curve's segments";
const ROTATION_WHY: &str = "radians double precision cannot resolve the rotations";

/// The unknowns of a vertex, in their order, as errors name them.
const DOF_NAMES: [&str; 3] = ["x", "y", "rotation"];

/// Checks that `value`, of the unknown `dof` of a vertex (0 x, 1 y, 2
/// rotation), resolves a curve whose shortest segment is `shortest` (see
/// [`RESOLUTION`]); `what` names it.
fn check_resolved(value: f64, dof: usize, shortest: f64, what: impl FnOnce() -> String) -> Result<(), ModelError> {
    let (limit, why) = if dof == 2 { (ROTATION_LIMIT, ROTATION_WHY) } else { (position_limit(shortest), POSITION_WHY) };
    if value.abs() > limit { Err(ModelError::Unresolvable { what: what(), value, limit, why }) } else { Ok(()) }
}

/// Checks that every coordinate of `state` resolves a curve whose shortest
/// segment is `shortest` (see [`RESOLUTION`]).
pub fn check_state_resolution(state: &State, shortest: f64) -> Result<(), ModelError> {
    // (the largest magnitudes first, in one pass, four vertices' maxima side
    // by side: every solve checks its start; the dofs one by one only to
    // name one past)
    let (mut position, mut rotation) = ([0.0f64; 8], [0.0f64; 4]);
    let quads = state.as_slice().chunks_exact(12);
    for v in quads.remainder().chunks_exact(3) {
        position[0] = position[0].max(v[0].abs()).max(v[1].abs());
        rotation[0] = rotation[0].max(v[2].abs());
    }
    for q in quads {
        for k in 0..4 {
            position[2 * k] = position[2 * k].max(q[3 * k].abs());
            position[2 * k + 1] = position[2 * k + 1].max(q[3 * k + 1].abs());
            rotation[k] = rotation[k].max(q[3 * k + 2].abs());
        }
    }
    let largest = |m: &[f64]| m.iter().fold(0.0f64, |a, &b| a.max(b));
    if largest(&position) <= position_limit(shortest) && largest(&rotation) <= ROTATION_LIMIT {
        return Ok(());
    }
    for (i, &value) in state.as_slice().iter().enumerate() {
        check_resolved(value, i % 3, shortest, || format!("the state's {} of vertex {}", DOF_NAMES[i % 3], i / 3))?;
    }
    Ok(())
}

/// Checks that every value `constraints` prescribe resolves a curve whose
/// shortest segment is `shortest` (see [`RESOLUTION`]).
pub fn check_constraints_resolution(constraints: &Constraints, shortest: f64) -> Result<(), ModelError> {
    for c in constraints.iter() {
        let i = c.index();
        check_resolved(c.value, i % 3, shortest, || format!("the prescribed {} of vertex {}", DOF_NAMES[i % 3], i / 3))?;
    }
    Ok(())
}

/// Length of a polyline given by its points.
pub fn polyline_length(points: &[Point], closed: bool) -> f64 {
    let open: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    if closed && points.len() > 1 {
        open + (points[0] - points[points.len() - 1]).norm()
    } else {
        open
    }
}

/// Beam theory of the elements: with or without shear deformation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Theory {
    #[default]
    EulerBernoulli,
    /// Shear deformation through `Psi = 12 E I / (G A l0^2)` (the paper's eq. 5).
    Timoshenko,
}

impl Theory {
    pub fn name(self) -> &'static str {
        match self {
            Theory::EulerBernoulli => "euler-bernoulli",
            Theory::Timoshenko => "timoshenko",
        }
    }
}

/// Elastic constants: Young's modulus `e`, shear modulus `g`, cross-section
/// area `a` and second moment of area `i`. The paper's defaults are 1, 1, 3, 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub e: f64,
    pub g: f64,
    pub a: f64,
    pub i: f64,
    pub theory: Theory,
}

impl Default for Material {
    fn default() -> Self {
        Material { e: 1.0, g: 1.0, a: 3.0, i: 1.0, theory: Theory::EulerBernoulli }
    }
}

impl Material {
    pub fn validate(&self) -> Result<(), ModelError> {
        for (name, value) in [("E", self.e), ("G", self.g), ("A", self.a), ("I", self.i)] {
            if !value.is_finite() || value <= 0.0 {
                return Err(ModelError::NonPositiveMaterial { name, value });
            }
        }
        Ok(())
    }
}

/// Which mechanical model the solver uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModelKind {
    /// Co-rotational natural modes with the nonlinearity correction (eq. 16).
    #[default]
    Nonlinear,
    /// Co-rotational natural modes without the correction: bent segments keep
    /// their chord length, so a strongly bent curve elongates (figs. 6, 7).
    Corotational,
    /// Small displacements, no co-rotation: linear elasticity about the rest.
    Linear,
}

impl ModelKind {
    pub const ALL: [ModelKind; 3] = [ModelKind::Nonlinear, ModelKind::Corotational, ModelKind::Linear];

    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Nonlinear => "nonlinear",
            ModelKind::Corotational => "corotational",
            ModelKind::Linear => "linear",
        }
    }
}

/// One prescribed degree of freedom: `dof` of `vertex` held at `value`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    pub vertex: usize,
    pub dof: Dof,
    pub value: f64,
}

impl Constraint {
    /// Where the prescribed dof stands in a state's unknowns
    /// (`x, y, theta` per vertex).
    pub fn index(&self) -> usize {
        3 * self.vertex + self.dof.offset()
    }
}

/// A set of prescribed dofs, at most one value per dof, kept sorted by
/// `(vertex, dof)` so that iteration order (and so output) is deterministic.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Constraints {
    items: Vec<Constraint>,
}

impl Constraints {
    pub fn new() -> Self {
        Self::default()
    }

    fn position(&self, vertex: usize, dof: Dof) -> Result<usize, usize> {
        self.items.binary_search_by(|c| (c.vertex, c.dof).cmp(&(vertex, dof)))
    }

    /// Prescribes `dof` of `vertex`, replacing any earlier value.
    pub fn set(&mut self, vertex: usize, dof: Dof, value: f64) {
        match self.position(vertex, dof) {
            Ok(i) => self.items[i].value = value,
            Err(i) => self.items.insert(i, Constraint { vertex, dof, value }),
        }
    }

    /// Adds a prescription, refusing a second, different value for the same dof.
    pub fn insert(&mut self, vertex: usize, dof: Dof, value: f64) -> Result<(), ModelError> {
        if !value.is_finite() {
            return Err(ModelError::NonFinite { what: format!("constraint on {} of vertex {vertex}", dof.name()) });
        }
        match self.position(vertex, dof) {
            Ok(i) if self.items[i].value != value => Err(ModelError::Contradictory {
                vertex,
                dof: dof.name(),
                first: self.items[i].value,
                second: value,
            }),
            Ok(_) => Ok(()),
            Err(i) => {
                self.items.insert(i, Constraint { vertex, dof, value });
                Ok(())
            }
        }
    }

    pub fn remove(&mut self, vertex: usize, dof: Dof) -> Option<Constraint> {
        self.position(vertex, dof).ok().map(|i| self.items.remove(i))
    }

    pub fn get(&self, vertex: usize, dof: Dof) -> Option<f64> {
        self.position(vertex, dof).ok().map(|i| self.items[i].value)
    }

    pub fn is_set(&self, vertex: usize, dof: Dof) -> bool {
        self.position(vertex, dof).is_ok()
    }

    pub fn iter(&self) -> impl Iterator<Item = &Constraint> {
        self.items.iter()
    }

    /// Which of the `3 * count` unknowns of a curve of `count` vertices are
    /// prescribed (constraints must fit the count: see `validate`).
    pub fn fixed_mask(&self, count: usize) -> Vec<bool> {
        let mut fixed = vec![false; 3 * count];
        for c in &self.items {
            fixed[c.index()] = true;
        }
        fixed
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// The first two vertices joined by a segment (on a curve of `count`
    /// vertices, `closed` or not) whose positions are both prescribed at the
    /// same point: the segment would have to shrink to nothing, its turn and
    /// forces undefined.
    pub fn coincident_neighbours(&self, count: usize, closed: bool) -> Option<(usize, usize)> {
        let at = |v: usize| Some((self.get(v, Dof::X)?, self.get(v, Dof::Y)?));
        // (sorted by vertex: each held vertex against the next one)
        let held: Vec<usize> = self.items.iter().filter(|c| c.dof == Dof::X && c.vertex < count).map(|c| c.vertex).collect();
        held.iter().find_map(|&a| {
            let b = if a + 1 < count { a + 1 } else if closed && count > 2 { 0 } else { return None };
            (at(a).is_some() && at(a) == at(b)).then_some(if b == 0 { (b, a) } else { (a, b) })
        })
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Checks that every prescription names one of `count` vertices and
    /// holds a finite value.
    pub fn validate(&self, count: usize) -> Result<(), ModelError> {
        for c in &self.items {
            if c.vertex >= count {
                return Err(ModelError::VertexOutOfRange { vertex: c.vertex, count, what: "constraint" });
            }
            if !c.value.is_finite() {
                return Err(ModelError::NonFinite { what: format!("constraint on vertex {}", c.vertex) });
            }
        }
        Ok(())
    }

    /// Removes every prescription of `vertex`.
    pub fn clear_vertex(&mut self, vertex: usize) {
        self.items.retain(|c| c.vertex != vertex);
    }
}

/// A dead load on a vertex: a force and a moment (counter-clockwise positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    pub vertex: usize,
    pub force: Vector,
    pub moment: f64,
}

/// Everything the solver needs for one equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub curve: Curve,
    pub material: Material,
    pub model: ModelKind,
    pub constraints: Constraints,
    pub loads: Vec<Load>,
}

impl Problem {
    /// The indices of the loads that act on held dofs only (a force on a
    /// vertex whose position is prescribed, a moment where the rotation is):
    /// the supports take them, and they bend nothing.
    pub fn loads_on_held_dofs(&self) -> Vec<usize> {
        let held = |v: usize, dof: Dof, value: f64| value == 0.0 || self.constraints.is_set(v, dof);
        (0..self.loads.len())
            .filter(|&i| {
                let l = &self.loads[i];
                let any = l.force.x != 0.0 || l.force.y != 0.0 || l.moment != 0.0;
                any && held(l.vertex, Dof::X, l.force.x) && held(l.vertex, Dof::Y, l.force.y) && held(l.vertex, Dof::Theta, l.moment)
            })
            .collect()
    }

    pub fn new(curve: Curve) -> Self {
        Problem {
            curve,
            material: Material::default(),
            model: ModelKind::default(),
            constraints: Constraints::new(),
            loads: Vec::new(),
        }
    }

    /// Checks indices and finiteness of everything that is not checked on
    /// construction.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.material.validate()?;
        let count = self.curve.vertex_count();
        self.constraints.validate(count)?;
        load_vector(count, &self.loads).map(|_| ())
    }
}

/// The global load vector of `count` vertices, three entries per vertex;
/// refuses loads on missing vertices and non-finite loads.
pub fn load_vector(count: usize, loads: &[Load]) -> Result<Vec<f64>, ModelError> {
    let mut f = Vec::new();
    load_vector_into(count, loads, &mut f)?;
    Ok(f)
}

/// [`load_vector`] into `f` (resized and overwritten), reusing its storage.
pub fn load_vector_into(count: usize, loads: &[Load], f: &mut Vec<f64>) -> Result<(), ModelError> {
    f.clear();
    f.resize(3 * count, 0.0);
    for l in loads {
        if l.vertex >= count {
            return Err(ModelError::VertexOutOfRange { vertex: l.vertex, count, what: "load" });
        }
        if !(l.force.x.is_finite() && l.force.y.is_finite() && l.moment.is_finite()) {
            return Err(ModelError::NonFinite { what: format!("load on vertex {}", l.vertex) });
        }
        f[3 * l.vertex] += l.force.x;
        f[3 * l.vertex + 1] += l.force.y;
        f[3 * l.vertex + 2] += l.moment;
    }
    Ok(())
}

/// Values of all unknowns: `q[3 i .. 3 i + 3] = (x_i, y_i, theta_i)`.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    q: Vec<f64>,
}

impl State {
    /// The rest state of a curve: rest positions, zero rotations.
    pub fn rest(curve: &Curve) -> Self {
        let q = curve.points().iter().flat_map(|p| [p.x, p.y, 0.0]).collect();
        State { q }
    }

    /// A state from positions and rotations; checks sizes and finiteness.
    pub fn from_parts(points: &[Point], theta: &[f64]) -> Result<Self, ModelError> {
        if points.len() != theta.len() {
            return Err(ModelError::StateSize { expected: points.len(), found: theta.len() });
        }
        let q: Vec<f64> = points.iter().zip(theta).flat_map(|(p, t)| [p.x, p.y, *t]).collect();
        Self::from_vec(q)
    }

    pub fn from_vec(q: Vec<f64>) -> Result<Self, ModelError> {
        if q.len() % 3 != 0 {
            return Err(ModelError::StateSize { expected: q.len() / 3 * 3, found: q.len() });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite { what: format!("state of vertex {}", i / 3) });
        }
        Ok(State { q })
    }

    /// Checks that the state fits a curve.
    pub fn check_fits(&self, curve: &Curve) -> Result<(), ModelError> {
        if self.vertex_count() != curve.vertex_count() {
            return Err(ModelError::StateSize { expected: curve.vertex_count(), found: self.vertex_count() });
        }
        Ok(())
    }

    /// Checks that the state has `count` vertices.
    pub fn check_fits_count(&self, count: usize) -> Result<(), ModelError> {
        if self.vertex_count() != count {
            return Err(ModelError::StateSize { expected: count, found: self.vertex_count() });
        }
        Ok(())
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.q
    }

    pub fn vertex_count(&self) -> usize {
        self.q.len() / 3
    }

    pub fn point(&self, i: usize) -> Point {
        Point::new(self.q[3 * i], self.q[3 * i + 1])
    }

    pub fn theta(&self, i: usize) -> f64 {
        self.q[3 * i + 2]
    }

    pub fn dof(&self, vertex: usize, dof: Dof) -> f64 {
        self.q[3 * vertex + dof.offset()]
    }

    pub fn points(&self) -> Vec<Point> {
        (0..self.vertex_count()).map(|i| self.point(i)).collect()
    }

    pub fn thetas(&self) -> Vec<f64> {
        (0..self.vertex_count()).map(|i| self.theta(i)).collect()
    }

    /// Length of the deformed polyline.
    pub fn length(&self, closed: bool) -> f64 {
        polyline_length(&self.points(), closed)
    }
}
