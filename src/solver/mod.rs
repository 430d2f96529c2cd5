//! The static equilibrium of an elastic curve: energy, internal forces and
//! tangent of co-rotational natural-mode beam elements ([`element`]),
//! assembled into a block-tridiagonal tangent ([`blocks`]), solved by
//! Newton-Raphson with line search, adaptive sub-stepping of prescribed
//! motions, escape from saddle points and arc-length continuation of loads.
//!
//! ## Constraints: Lagrange multipliers in chain coordinates
//! Every constraint prescribes one degree of freedom (`x`, `y` or `theta` of
//! a vertex); prescribed values are written into the state directly, so they
//! hold to the last bit after every solve. The Newton system is solved in
//! chain coordinates ([`chain`]: per vertex its rotation and the chord to the
//! next), where prescribed rotations are eliminated and prescribed positions
//! (sums of chords) are joined by Lagrange multipliers, as in the paper,
//! through a small dense system. Its inertia (Haynsworth) says whether the
//! tangent on the free dofs is positive definite, that is whether an
//! equilibrium is a minimum of the energy or a saddle. Where it is not, or
//! the chain solve does not apply (dozens of pinned positions), the plain
//! `L D L^T` of the tangent in absolute coordinates with the prescribed
//! dofs eliminated takes over: with modified pivots it gives a descent
//! direction, and a negative pivot a direction of negative curvature to
//! leave the saddle along.
//!
//! ## Unknowns: displacements
//! The solver's unknowns are displacements from the rest state, and each
//! element reads its chord as its rest chord plus a difference of
//! displacements: a chord is as exact 100,000 segments from the origin as at
//! it. The displacements a solve ends on are kept; a solve that starts from
//! the state it returned starts from them.
//!
//! ## Free rigid motions
//! When the constraints leave a rigid motion free (for example only the
//! dragged vertex is held), the tangent is singular. The solver finds the
//! free combinations of the three rigid modes and holds, for each, one more
//! unknown at its value in the previous state (the dragged vertex's rotation
//! first, then the vertex nearest the centroid). Because the energy is
//! invariant under rigid motions, the equilibria of the augmented problem are
//! exactly the equilibria of the original one: the extra holds only choose
//! the one closest to where the curve was. Loads that would do work along a
//! free rigid motion have no equilibrium, and are refused.

pub mod blocks;
pub mod chain;
pub mod element;
mod helper;

use std::fmt;

use crate::model::{Constraints, Curve, Load, Material, ModelError, ModelKind, Problem, State, load_vector_into};
use blocks::{BlockTridiag, Factor};
use element::{ElementRest, Evaluated, Lane};
use wide::f64x4;

/// Tuning of the solver; the defaults suit interactive editing.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverOptions {
    /// Newton iterations allowed per sub-step.
    pub max_iterations: usize,
    /// Relative residual: converged when every free residual entry is below
    /// `tolerance` times the magnitude of the forces meeting at that dof.
    pub tolerance: f64,
    /// Sub-steps allowed for one solve.
    pub max_substeps: usize,
    /// Largest prescribed rotation applied in one sub-step (radians).
    pub max_rotation_step: f64,
    /// Largest prescribed displacement in one sub-step, as a fraction of the
    /// curve's rest length.
    pub max_move_step: f64,
    /// Directions of negative curvature followed at most, per Newton solve
    /// (a sub-step): this many on the way, and as many again from points of
    /// zero residual (saddles). With 0 a saddle is accepted as an
    /// equilibrium.
    pub max_escapes: usize,
    /// Directions of negative curvature from which a saddle that a large
    /// sub-step of a prescribed motion comes to rest at halves the sub-step
    /// instead of being left, on curves of 500 vertices or more (see
    /// [`SPLIT_SADDLES_FROM`], the default); `usize::MAX`: never.
    pub split_saddles_from: usize,
    /// Whether a sub-step whose predicted state is a saddle, though its
    /// predictor's tangent was positive definite, is halved (the sub-step
    /// passed a bifurcation: see [`Solver::substep`]); off, Newton leaves the
    /// saddle from there. Never with `max_escapes` 0.
    pub split_past_bifurcations: bool,
    /// Whether a sub-step's predictor reuses the factor of the Newton
    /// iteration that led to its start (saving a factorisation per drag
    /// step) instead of factoring the tangent there.
    pub reuse_factor: bool,
    /// Whether a sub-step's tangent predictor is corrected by the previous
    /// sub-step's nonlinear correction (what Newton added to its predictor),
    /// scaled to this increment, when it continues the same prescribed
    /// motion from where that one ended (see [`Solver::substep`]).
    pub second_order_predictor: bool,
    /// Which masks a solve factors in absolute coordinates (the plain
    /// elimination) rather than along the chain (see [`chain::PlainLimits`]):
    /// by default only those with more constraint rows than the chain solve
    /// takes (two per prescribed position, two for a closed curve's
    /// closure: [`chain::MAX_ROWS`], or [`chain::MAX_LONG_ROWS`] where a
    /// stretch of more than [`chain::PLAIN_RUN`] vertices has no prescribed
    /// position). Fewer rows ([`chain::PLAIN_ROWS`]) are faster on long
    /// curves with many pins, without the chain solve's safeguards.
    pub plain_elimination: chain::PlainLimits,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iterations: 60,
            tolerance: 1e-9,
            max_substeps: 4000,
            max_rotation_step: 0.5,
            max_move_step: 0.1,
            max_escapes: 20,
            split_saddles_from: SPLIT_SADDLES_FROM,
            split_past_bifurcations: true,
            reuse_factor: true,
            second_order_predictor: true,
            plain_elimination: chain::PlainLimits::default(),
        }
    }
}

/// How a successful solve went.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    pub converged: bool,
    /// Newton iterations (factorisations) in all, sub-steps included.
    pub iterations: usize,
    /// Sub-steps the prescribed motion was split into.
    pub substeps: usize,
    /// Largest absolute residual (force or moment) on a free dof.
    pub residual: f64,
    /// Total potential energy at the equilibrium.
    pub energy: f64,
    /// Saddles left along a direction of negative curvature.
    pub escapes: usize,
    /// Whether arc-length continuation was needed to pass a limit point.
    pub arc_length: bool,
}

/// An equilibrium and how it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    pub state: State,
    pub report: Report,
}

/// Why a solve failed. The state the solve started from is untouched.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveError {
    /// The problem itself is invalid.
    Invalid(ModelError),
    /// Newton did not converge even on the smallest sub-step.
    NotConverged { iterations: usize, residual: f64 },
    /// The tangent is singular at a vertex and no shift could fix it.
    Singular { vertex: usize },
    /// Loads do work along a rigid motion left free by the constraints.
    Unbalanced { motion: &'static str },
    /// The cancel flag given to [`Solver::set_cancel`] was raised.
    Cancelled,
    /// The prescribed motion or the loads could be followed only part of
    /// the way (`reached`, from 0 to 1): past that no equilibrium was found
    /// (a load too large for anything to hold, say).
    Unreached { what: &'static str, reached: f64, iterations: usize },
    /// The solve came to rest only where a segment had shrunk to (nearly)
    /// nothing, `from` to `to` (see [`COLLAPSED_CHORD`]), with a residual
    /// that only the round-off floors of that degenerate element accepted:
    /// no equilibrium of the rod, whose frame there is undefined.
    Collapsed { from: usize, to: usize, iterations: usize },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::Invalid(e) => write!(f, "invalid problem: {e}"),
            SolveError::NotConverged { iterations, residual } if residual.is_finite() => {
                write!(f, "not converged after {iterations} iterations (residual {residual:.3e})")
            }
            SolveError::NotConverged { iterations, .. } => write!(f, "not converged after {iterations} iterations"),
            SolveError::Unreached { what, reached, iterations } => write!(
                f,
                "could not follow the {what} past {:.0}% ({iterations} iterations)",
                100.0 * reached
            ),
            SolveError::Singular { vertex } => write!(f, "singular tangent at vertex {vertex}"),
            SolveError::Collapsed { from, to, iterations } => write!(
                f,
                "the segment from vertex {from} to {to} collapsed to a point: no equilibrium found ({iterations} iterations; \
                 more vertices let a short curve bend that far)"
            ),
            SolveError::Cancelled => write!(f, "solve cancelled"),
            SolveError::Unbalanced { motion } => {
                let fix = if *motion == "rotation" { "hold a rotation, or a second vertex" } else { "hold a vertex, or its x or y that way" };
                write!(f, "the loads push the curve along a free rigid {motion}: {fix}")
            }
        }
    }
}

impl std::error::Error for SolveError {}

impl From<ModelError> for SolveError {
    fn from(e: ModelError) -> Self {
        SolveError::Invalid(e)
    }
}

/// One solve: from an equilibrium (with the loads it was in equilibrium
/// with) to the equilibrium of new constraints and loads.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    pub from: &'a State,
    pub from_loads: &'a [Load],
    pub constraints: &'a Constraints,
    pub loads: &'a [Load],
}

/// A solver for one curve, material and model. The element data and the
/// sparsity pattern are built once; every solve refills the values.
#[derive(Clone, Debug)]
pub struct Solver {
    model: ModelKind,
    n: usize,
    elements: Vec<ElementRest>,
    pairs: Vec<(usize, usize)>,
    /// The rest state (absolute positions and rotations).
    rest_q: Vec<f64>,
    /// Per element, its rest unknowns in its own origin:
    /// `(0, 0, theta_a, chord_x, chord_y, theta_b)`.
    rest_local: Vec<[f64; 6]>,
    rest_length: f64,
    /// `EI / (EA L^2)`, `L` the rest length: how slender the rod is (see
    /// [`smallest_substep`]).
    slender: f64,
    /// The shortest rest segment: what positions must resolve.
    shortest: f64,
    mean_segment: f64,
    force_scale: f64,
    pub options: SolverOptions,
    /// Raised from another thread to stop a solve between iterations.
    cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    k: BlockTridiag,
    factor: Factor,
    /// The tangent in chain coordinates ([`chain`]), and the solve that uses it.
    krel: chain::ChainTangent,
    chain: chain::ChainSolve,
    grad: Vec<f64>,
    gabs: Vec<f64>,
    /// Whether `k` holds the absolute tangent at `fresh_q`, no constraint
    /// applied yet (it is assembled only when the plain elimination needs it).
    k_fresh: bool,
    /// Whether `krel` holds the chain tangent at `fresh_q`.
    chain_fresh: bool,
    /// The configuration and strain energy of the latest assembly with a tangent.
    fresh_q: Vec<f64>,
    fresh_energy: f64,
    /// How far rounding can move the strain energy of the latest assembly
    /// from its exact value (see [`evaluation_floor`]): the line search's
    /// measure of an energy flat to round-off.
    energy_floor: f64,
    /// The state the latest solve returned, with the displacements it was
    /// rounded from: a solve that starts there starts from the exact ones.
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Vectors of the Newton iteration and the predictor, reused.
    buffers: Buffers,
    /// Vectors of `3 n` entries a solve used, for the next one (a fresh
    /// vector of a long curve's size costs the allocator fresh pages).
    pool: Vec<Vec<f64>>,
    /// Iterations the latest Newton solve ([`Solver::newton_within`]) took.
    newton_iterations: usize,
    /// Whether it ended on a residual within the cheap floor ([`Residual::cheap`]).
    newton_cheap: bool,
    /// Predictor steps left that are refined whatever the solve before
    /// them, and the next such stretch's length (see [`Solver::substep`]).
    refine_stretch: (u32, u32),
    /// The latest sub-step's nonlinear correction, for the next one's
    /// predictor ([`Solver::substep`]).
    correction: Option<Correction>,
    floors: FloorCache,
    /// The latest Newton iteration's residual, left in `buffers.r`.
    residual_memo: Option<ResidualMemo>,
    /// Whether a solve may take [`Solver::residual_memo`] instead of
    /// recomputing it (off only to test that it changes nothing).
    reuse_residual: bool,
    /// Where [`Solver::shifted_chain_step`] starts its search for a shift
    /// (reset to [`SHIFT_EXPONENT_START`] by every solve), and whether the
    /// latest Newton step was one of its.
    shift_exponent: (i32, bool),
    /// Whether a Newton solve that comes to rest at a saddle with
    /// [`SolverOptions::split_saddles_from`] or more directions of negative curvature
    /// gives up instead of leaving it ([`Solver::displacement_stage`] then
    /// halves its sub-step), and whether the latest one did.
    split_saddles: (bool, bool),
    /// Whether the Newton solve of a sub-step gives up (as at a saddle, see
    /// `split_saddles`) when its first iterate, the predictor's, finds the
    /// tangent indefinite though the predictor's own was not: the sub-step
    /// passed a bifurcation (see [`Solver::substep`]).
    split_past_bifurcation: bool,
    /// The thread that takes the second half of long curves' passes.
    helper: helper::Helper,
}

/// A residual without loads that [`Solver::newton_in`] wrote into
/// `buffers.r`, at the assembly counted `assembly`, for the mask `fixed`.
/// When a Newton solve has converged, the solve's report takes the residual
/// again at the same configuration, and so does the next drag step's
/// predictor: with the same mask and no loads, they are the same values.
/// Only [`Solver::substep`] and [`Solver::newton_within`] write
/// `buffers.r`, and every assembly counts, so a matching count after
/// [`Solver::assemble_cached`] means the memo is of this configuration.
#[derive(Clone, Debug)]
struct ResidualMemo {
    assembly: u64,
    fixed: Vec<bool>,
    max_abs: f64,
    potential: f64,
}

/// Newton iterations within which a sub-step's correction is kept for the
/// next one's predictor: more mean a path too nonlinear at this sub-step's
/// size to extrapolate (measured on the paper's figure 3 script, keeping
/// every correction: some of its solves took twice the iterations).
const SMOOTH_NEWTON: usize = 3;

/// What Newton added to sub-steps' tangent predictors, for the next
/// sub-step's. Along a smooth path `q(t)` the tangent predictor of a step
/// `h` misses by `q'' h^2 / 2`, a correction that changes little from one
/// sub-step to the next: the next predictor adds it, extrapolated, and
/// is then third-order. `corr` is the latest correction over the square
/// of its increment's size `h` (zero on the mask's dofs) and `prev` the
/// one before, with its `h`, if that sub-step led to this one's start in
/// the same motion. They apply from the equilibrium the latest sub-step
/// ended on (`end`, displacements), with the same mask and loads, to an
/// increment along `dc` (the latest prescribed increment, on the mask's
/// dofs, listed in `held`).
#[derive(Clone, Debug, Default)]
struct Correction {
    end: Vec<f64>,
    fixed: Vec<bool>,
    held: Vec<usize>,
    loads: Vec<f64>,
    dc: Vec<f64>,
    h: f64,
    corr: Vec<f64>,
    prev: Option<(Vec<f64>, f64)>,
}

/// Round-off floors at the latest assembly's configuration
/// ([`Solver::round_off_floor_cached`]).
#[derive(Clone, Debug)]
struct FloorCache {
    /// Counts assemblies.
    assembly: u64,
    /// Per element: for each row `r` of its core Hessian `H` (in `(theta1,
    /// dx, dy, theta2)`), `sum_c |H_rc| m_c` with `m` the magnitudes its
    /// dofs are read at (see [`floor_row`]), and the assembly it is of
    /// (`u64::MAX`: none); sized when the solver is made.
    rows: Vec<[f64; 4]>,
    stamp: Vec<u64>,
    /// How many vertices' floors the residuals ask for: the latest
    /// residual's count, or half the one before if that was larger. Past
    /// one vertex in [`FLOOR_ROWS_DEMAND`], the assembly writes every
    /// element's row with its evaluation (see [`Solver::assemble`]).
    demand: usize,
}

/// Working vectors of [`Solver::newton_within`] and [`Solver::substep`]
/// (each one written whole before it is read, so never cleared).
#[derive(Clone, Debug, Default)]
struct Buffers {
    r: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    work: Vec<f64>,
}

impl Buffers {
    /// The buffers, sized for `n3` unknowns.
    fn sized(mut self, n3: usize) -> Self {
        for v in [&mut self.r, &mut self.step, &mut self.trial, &mut self.work] {
            v.resize(n3, 0.0);
        }
        self
    }
}

/// Energy, residual and its scale at one configuration.
struct Residual {
    potential: f64,
    max_abs: f64,
    converged: bool,
    /// Within a looser tolerance (1e-7, and a wider round-off floor): good
    /// enough to stop when no step can make progress any more.
    near: bool,
    /// Within the tolerance or the cheap part of its floor everywhere (no
    /// dof needed its full round-off floor).
    cheap: bool,
    /// Whether every load was `+0.0`.
    unloaded: bool,
}

impl Solver {
    pub fn new(curve: &Curve, material: &Material, model: ModelKind) -> Result<Self, ModelError> {
        material.validate()?;
        let pts = curve.points();
        let pairs: Vec<(usize, usize)> = curve.segments().collect();
        let elements: Vec<ElementRest> =
            pairs.iter().map(|&(a, b)| ElementRest::new(pts[a].coords, pts[b].coords, material)).collect();
        let n = curve.vertex_count();
        let rest_length: f64 = elements.iter().map(|e| e.l0).sum();
        let force_scale = elements.iter().map(|e| (e.ka * e.l0).max(e.ks).max(e.kb)).fold(0.0, f64::max);
        let rest_q = State::rest(curve).as_slice().to_vec();
        let rest_local = pairs
            .iter()
            .map(|&(a, b)| {
                let (pa, pb) = (pts[a].coords, pts[b].coords);
                [0.0, 0.0, rest_q[3 * a + 2], pb.x - pa.x, pb.y - pa.y, rest_q[3 * b + 2]]
            })
            .collect();
        let floors = FloorCache { assembly: 0, rows: vec![[0.0; 4]; elements.len()], stamp: vec![u64::MAX; elements.len()], demand: 0 };
        Ok(Solver {
            model,
            n,
            mean_segment: rest_length / elements.len() as f64,
            shortest: elements.iter().map(|e| e.l0).fold(f64::INFINITY, f64::min),
            rest_length,
            slender: material.i / (material.a * rest_length * rest_length),
            force_scale,
            elements,
            pairs,
            rest_q,
            rest_local,
            options: SolverOptions::default(),
            cancel: None,
            k: BlockTridiag::zeros(n, curve.is_closed()),
            krel: chain::ChainTangent::zeros(n, curve.is_closed()),
            chain: chain::ChainSolve::default(),
            factor: Factor::default(),
            grad: vec![0.0; 3 * n],
            gabs: vec![0.0; 3 * n],
            k_fresh: false,
            chain_fresh: false,
            fresh_q: Vec::new(),
            fresh_energy: 0.0,
            energy_floor: 0.0,
            last: None,
            buffers: Buffers::default(),
            pool: Vec::new(),
            newton_iterations: 0,
            newton_cheap: false,
            refine_stretch: (0, 4),
            correction: None,
            residual_memo: None,
            reuse_residual: true,
            shift_exponent: (SHIFT_EXPONENT_START, false),
            split_saddles: (false, false),
            split_past_bifurcation: false,
            helper: helper::Helper::default(),
            floors,
        })
    }

    /// A solver for a problem's curve, material and model.
    pub fn for_problem(problem: &Problem) -> Result<Self, ModelError> {
        Self::new(&problem.curve, &problem.material, problem.model)
    }

    /// A flag that another thread may raise to stop a solve: it is read
    /// before every Newton iteration, and a raised flag ends the solve with
    /// [`SolveError::Cancelled`] (nothing changed, as for every failure).
    pub fn set_cancel(&mut self, flag: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>) {
        self.cancel = flag;
    }

    fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }

    pub fn model(&self) -> ModelKind {
        self.model
    }

    pub fn vertex_count(&self) -> usize {
        self.n
    }

    /// Displacements from the rest state of absolute unknowns `q`.
    fn displacements(&self, q: &[f64]) -> Vec<f64> {
        let mut u = Vec::new();
        self.displacements_into(q, &mut u);
        u
    }

    /// [`Solver::displacements`] into `u` (overwritten), reusing its storage.
    fn displacements_into(&self, q: &[f64], u: &mut Vec<f64>) {
        u.clear();
        u.extend(q.iter().zip(&self.rest_q).map(|(a, b)| a - b));
    }

    /// Total strain energy of a configuration (absolute unknowns).
    pub fn strain_energy(&self, q: &[f64]) -> f64 {
        self.strain_energy_u(&self.displacements(q))
    }

    /// Total strain energy at displacements `u`.
    fn strain_energy_u(&self, u: &[f64]) -> f64 {
        self.elements
            .iter()
            .zip(&self.pairs)
            .zip(&self.rest_local)
            .map(|((e, &(a, b)), q0)| element::energy(self.model, e, &local_q(q0, u, a, b), q0))
            .sum()
    }

    fn potential(&self, u: &[f64], f: &[f64]) -> f64 {
        self.strain_energy_u(u) - u.iter().zip(f).map(|(a, b)| a * b).sum::<f64>()
    }

    /// Internal forces (gradient of the strain energy) of a configuration.
    pub fn internal_forces(&mut self, q: &[f64]) -> Vec<f64> {
        self.assemble(&self.displacements(q), false);
        self.grad.clone()
    }

    /// The tangent stiffness (Hessian of the strain energy), unconstrained.
    pub fn tangent(&mut self, q: &[f64]) -> BlockTridiag {
        self.assemble(&self.displacements(q), true);
        self.absolute_tangent();
        self.k.clone()
    }

    /// Assembles forces and the chain tangent at `q` as a Newton iteration
    /// does (for benchmarks); returns the strain energy.
    pub fn assemble_tangent(&mut self, q: &[f64]) -> f64 {
        self.assemble(&self.displacements(q), true)
    }

    /// The tangent stiffness in chain coordinates (see [`chain`]), unconstrained.
    pub fn chain_tangent(&mut self, q: &[f64]) -> chain::ChainTangent {
        self.assemble(&self.displacements(q), true);
        self.krel.clone()
    }

    /// Number of negative eigenvalues of the tangent at `state`, restricted to
    /// the dofs `constraints` leave free: zero at a stable equilibrium.
    /// `Err` names a vertex where the restricted tangent is singular (for
    /// example when a rigid motion is left free).
    ///
    /// The count comes from the chain solve's inertia (accurate on long
    /// curves, see [`chain`]), or from the plain factorisation where that
    /// does not apply (too many constraint rows, a singular border). (It
    /// takes the chain solve wherever the default
    /// [`chain::PlainLimits`] do, whatever
    /// [`SolverOptions::plain_elimination`] leaves to it in a solve: a count
    /// is for accuracy, not speed.)
    pub fn negative_eigenvalues(&mut self, state: &State, constraints: &Constraints) -> Result<usize, blocks::SingularBlock> {
        self.chain.set_plain_limits(chain::PlainLimits::default());
        let fixed = constraints.fixed_mask(self.n);
        // A rigid motion left free makes the restricted tangent singular:
        // say so (naming the vertex a solve would hold it at) rather than
        // count round-off.
        let mut held = fixed.clone();
        let zero = vec![0.0; 3 * self.n];
        if self.hold_free_rigid_modes(state.as_slice(), constraints, &mut held, &zero).is_ok() {
            if let Some(i) = (0..3 * self.n).find(|&i| held[i] && !fixed[i]) {
                return Err(blocks::SingularBlock { vertex: i / 3 });
            }
        }
        self.assemble(&self.displacements(state.as_slice()), true);
        let mut step = vec![0.0; 3 * self.n];
        let chained = self.chain.step(&self.krel, &zero, None, &fixed, &mut step);
        // (a factor at this state is no predictor for the next solve's start)
        self.chain.forget();
        if let Some(negative) = chained {
            return Ok(negative);
        }
        self.factor_eliminated(&fixed, false)?;
        Ok(self.factor.negative)
    }

    /// Length of the deformed rod, bows of the bent segments included: each
    /// element's centre line is the cubic deflection of its end rotations
    /// relative to the chord, integrated numerically (Gauss-Legendre). The
    /// nonlinear model keeps this length; the co-rotational one keeps only
    /// the chords, so its rod grows where it bends (the paper's figs. 6, 7).
    pub fn rod_length(&self, state: &State) -> f64 {
        let u = self.displacements(state.as_slice());
        // 5-point Gauss-Legendre on [0, 1].
        const X: [f64; 5] = [0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842, 0.953089922969332];
        const W: [f64; 5] = [0.118463442528095, 0.239314335249683, 0.284444444444444, 0.239314335249683, 0.118463442528095];
        let mut total = 0.0;
        for ((e, &(a, b)), q0) in self.elements.iter().zip(&self.pairs).zip(&self.rest_local) {
            let m = element::modes(self.model, e, &local_q(q0, &u, a, b), q0);
            let l = m.r1 + e.l0;
            let (t1, t2) = ((m.r3 - m.r2) / 2.0, (m.r3 + m.r2) / 2.0);
            // w(x) = l (t1 (x - 2x^2 + x^3) + t2 (x^3 - x^2)), x in [0, 1]: w' in chord units.
            total += l * X
                .iter()
                .zip(W)
                .map(|(&x, w)| {
                    let slope = t1 * (1.0 - 4.0 * x + 3.0 * x * x) + t2 * (3.0 * x * x - 2.0 * x);
                    w * (1.0 + slope * slope).sqrt()
                })
                .sum::<f64>();
        }
        total
    }

    /// Assembles energy, gradient, per-dof force magnitudes and, if asked,
    /// the chain tangent at displacements `q`. Returns the strain energy.
    /// The absolute tangent waits until the plain elimination asks for it
    /// ([`Solver::absolute_tangent`]).
    fn assemble(&mut self, q: &[f64], hessian: bool) -> f64 {
        // (the round-off floors known are of the configuration before)
        self.floors.assembly += 1;
        // (forces alone leave the cached tangent's configuration behind)
        self.chain_fresh = hessian;
        if hessian {
            // The element runs below write every entry of the gradient and
            // its magnitudes, and of the chain tangent's blocks and links,
            // as sums from zero: only the corner is cleared.
            if let Some(c) = self.krel.corner.as_mut() {
                *c = nalgebra::Vector3::zeros();
            }
            self.k_fresh = false;
        }
        let closed = self.krel.corner.is_some();
        // Elements joining (e, e + 1); a closed curve's last one closes it.
        let open = if closed { self.elements.len() - 1 } else { self.elements.len() };
        // Where the residuals have asked for the round-off floors of many
        // vertices, each element's row of them is made with its evaluation
        // here (the same bits as made alone later). Measured on the
        // benchmark's 10,000-vertex ring dragged 100 steps: from the 20th
        // step on, the residual after the predictor is within the tolerance
        // but not its cheap floor, and asks for the floors of up to 90% of
        // the vertices, each element evaluated again: a third of an
        // assembly's time on average, where writing the rows costs 5-12% of
        // one (measured apart, interleaved runs).
        let rows = self.floors.demand * FLOOR_ROWS_DEMAND > self.n;
        let ctx = RunContext { model: self.model, q, hessian, assembly: rows.then_some(self.floors.assembly) };
        let (mut energy, mut floor);
        if open >= PARALLEL_ELEMENTS {
            // Two halves on two threads, each writing its own vertices; the
            // first half's contributions to the vertex they share are merged
            // after.
            let mid = open / 2;
            let (c1, c2) = self.krel.diag.split_at_mut(mid);
            let (m1, m2) = self.krel.link.split_at_mut(mid);
            let (g1, g2) = self.grad.split_at_mut(3 * mid);
            let (a1, a2) = self.gabs.split_at_mut(3 * mid);
            let (e1, e2) = self.elements[..open].split_at(mid);
            let (r1, r2) = self.rest_local[..open].split_at(mid);
            let (f1, f2) = self.floors.rows[..open].split_at_mut(mid);
            let (s1, s2) = self.floors.stamp[..open].split_at_mut(mid);
            let (first, second) = self.helper.join(
                || assemble_run(&ctx, e1, r1, 0, c1, m1, g1, a1, (f1, s1)),
                || assemble_run(&ctx, e2, r2, mid, c2, m2, g2, a2, (f2, s2)),
            );
            energy = first.energy + second.energy;
            floor = first.energy_floor + second.energy_floor;
            self.krel.diag[mid][(0, 0)] += first.chain_last;
            for k in 0..3 {
                self.grad[3 * mid + k] += first.grad_last[k];
                self.gabs[3 * mid + k] += first.gabs_last[k];
            }
        } else {
            let (d, l) = (&mut self.krel.diag, &mut self.krel.link);
            let floors = (&mut self.floors.rows[..open], &mut self.floors.stamp[..open]);
            let run = assemble_run(&ctx, &self.elements[..open], &self.rest_local[..open], 0, d, l, &mut self.grad, &mut self.gabs, floors);
            (energy, floor) = (run.energy, run.energy_floor);
        }
        if closed {
            let (a, b) = self.pairs[open];
            let e = &self.elements[open];
            let q0 = &self.rest_local[open];
            let lq = local_q(q0, q, a, b);
            let ev = evaluate_local(self.model, e, q0, &lq);
            energy += ev.energy;
            floor += evaluation_floor(&lq, &ev);
            if let Some(assembly) = ctx.assembly {
                self.floors.rows[open] = floor_row(&lq, q, a, b, &ev);
                self.floors.stamp[open] = assembly;
            }
            for k in 0..3 {
                let (ga, gb) = (ev.grad_at(k), ev.grad_at(3 + k));
                self.grad[3 * a + k] += ga;
                self.grad[3 * b + k] += gb;
                self.gabs[3 * a + k] += ga.abs();
                self.gabs[3 * b + k] += gb.abs();
            }
            if hessian {
                self.krel.add_core(a, b, &ev.hess);
            }
        }
        // (four roundings' worth, for the steps of each input's formula)
        self.energy_floor = 4.0 * f64::EPSILON * floor;
        if hessian {
            self.fresh_q.clear();
            self.fresh_q.extend_from_slice(q);
            self.fresh_energy = energy;
        }
        energy
    }

    /// Assembles forces and chain tangent at `q` unless the latest assembly
    /// was already there (the equilibrium a solve ended on is where the next
    /// one starts); returns the strain energy.
    fn assemble_cached(&mut self, q: &[f64]) -> f64 {
        if self.chain_fresh && same_bits(&self.fresh_q, q) {
            self.fresh_energy
        } else {
            self.assemble(q, true)
        }
    }

    /// Makes `k` the absolute tangent at the latest assembly's configuration
    /// (no constraint applied), for the plain elimination.
    fn absolute_tangent(&mut self) {
        if self.k_fresh {
            return;
        }
        self.k.fill_zero();
        let u = &self.fresh_q;
        for ((e, &(a, b)), q0) in self.elements.iter().zip(&self.pairs).zip(&self.rest_local) {
            let ev = evaluate_at(self.model, e, q0, u, a, b);
            self.k.add_element(a, b, &ev.full_hess());
        }
        self.k_fresh = true;
    }

    /// The plain elimination: factors the tangent `k` in absolute coordinates
    /// with the `fixed` dofs' rows and columns replaced by a scaled identity
    /// (`k` is no longer the fresh assembly after this), with modified pivots
    /// if `modify` (see [`Factor::factor_modified`]).
    fn factor_eliminated(&mut self, fixed: &[bool], modify: bool) -> Result<(), blocks::SingularBlock> {
        self.absolute_tangent();
        let scale = self.k.max_diag().max(f64::MIN_POSITIVE);
        self.k.apply_dirichlet(fixed, scale);
        self.k_fresh = false;
        if modify { self.factor.factor_modified(&self.k) } else { self.factor.factor(&self.k) }
    }

    /// Residual `grad - f` on free dofs into `r` (zero on fixed ones) after
    /// an assembly, with the convergence test.
    fn residual(&mut self, energy: f64, q: &[f64], f: &[f64], fixed: &[bool], r: &mut [f64]) -> Residual {
        let tol = self.options.tolerance;
        let cheap_floor = 8.0 * self.force_floor();
        let (max_abs, work, excess, unloaded) = residual_pass(&self.helper, r, fixed, &self.grad, &self.gabs, f, q, tol);
        let potential = energy - work;
        // (forces that are not numbers: a chord of zero length, say)
        if max_abs.is_nan() {
            return Residual { potential, max_abs, converged: false, near: false, cheap: false, unloaded };
        }
        // Within the tolerance or its floor's cheap part everywhere: done.
        if excess <= cheap_floor {
            self.floors.demand /= 2;
            return Residual { potential, max_abs, converged: true, near: true, cheap: true, unloaded };
        }
        // Else the dofs past the cheap floor against the full one (which
        // reads the tangent at their vertex).
        let mut converged = true;
        let mut near = true;
        let mut last = (usize::MAX, [0.0; 3]);
        let mut asked = 0;
        for i in 0..r.len() {
            let a = r[i].abs();
            let scale = self.gabs[i] + f[i].abs();
            let allowed = tol * scale;
            if fixed[i] || a <= allowed + cheap_floor {
                continue;
            }
            // Once convergence has failed, only the looser test is left, and
            // the cheap floor decides it for most dofs.
            if !converged && a <= 1e-7 * scale + 8.0 * cheap_floor {
                continue;
            }
            // (a vertex's floors together: its dofs come one after another)
            if last.0 != i / 3 {
                last = (i / 3, self.round_off_floor_cached(i / 3, q));
                asked += 1;
            }
            let floor = last.1[i % 3];
            if a > allowed + 8.0 * floor {
                converged = false;
                if a > 1e-7 * scale + 64.0 * floor {
                    near = false;
                    break;
                }
            }
        }
        self.floors.demand = asked.max(self.floors.demand / 2);
        Residual { potential, max_abs, converged, near, cheap: false, unloaded }
    }

    /// That `res` and `r`, a residual kept from the line search, are what
    /// [`Solver::residual`] makes at `q` (tests' builds check every reuse).
    #[cfg(debug_assertions)]
    fn check_known_residual(&mut self, res: &Residual, energy: f64, q: &[f64], f: &[f64], fixed: &[bool], r: &[f64]) {
        let demand = self.floors.demand;
        let mut again = vec![0.0; r.len()];
        let fresh = self.residual(energy, q, f, fixed, &mut again);
        self.floors.demand = demand;
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        assert!(
            same_bits(&again, r)
                && same(fresh.max_abs, res.max_abs)
                && same(fresh.potential, res.potential)
                && (fresh.converged, fresh.near, fresh.cheap, fresh.unloaded) == (res.converged, res.near, res.cheap, res.unloaded),
            "the line search's residual is not the one at its point"
        );
    }

    /// Keeps `res`, just written into `buffers.r` at the latest assembly for
    /// the mask `fixed`, as [`Solver::residual_memo`] (if it had no loads).
    fn remember_residual(&mut self, res: &Residual, fixed: &[bool]) {
        let mut memo = self.residual_memo.take().unwrap_or(ResidualMemo { assembly: 0, fixed: Vec::new(), max_abs: 0.0, potential: 0.0 });
        if res.unloaded && self.reuse_residual {
            memo.assembly = self.floors.assembly;
            memo.fixed.clear();
            memo.fixed.extend_from_slice(fixed);
            (memo.max_abs, memo.potential) = (res.max_abs, res.potential);
            self.residual_memo = Some(memo);
        }
    }

    /// Whether `memo` is the residual at the latest assembly for the mask
    /// `fixed` and the loads `f` (none).
    fn remembered(&self, memo: Option<&ResidualMemo>, fixed: &[bool], f: &[f64]) -> bool {
        memo.is_some_and(|m| self.reuse_residual && m.assembly == self.floors.assembly && m.fixed == fixed && unloaded(f))
    }

    /// The force on the dofs of vertex `v` that rounding causes, below
    /// which no residual can be pushed: `16 eps` times the largest element
    /// force scale (an unstressed element's forces round at `eps EA`), plus
    /// `eps sum_e sum_j |K^e_ij| m_j` over the elements at `v`, `m_j` the
    /// magnitude each element reads dof `j` at (its chord components and
    /// displacements, as elements see positions only through chords rebuilt
    /// from displacements, or the rotation).
    /// (The reference for [`Solver::round_off_floor_cached`], which sums
    /// rows kept per element: this one evaluates the elements again, each
    /// time, in absolute coordinates.)
    #[cfg(test)]
    fn round_off_floor(&self, v: usize, u: &[f64]) -> [f64; 3] {
        let atol = self.force_floor();
        let at = |j: usize| self.rest_q[j] + u[j];
        let m = |j: usize| -> f64 {
            let c = j % 3;
            // a chord c0 + (u_b - u_a) rounds at eps (|c0| + |u_a| + |u_b|)
            if c == 2 { at(j).abs() } else { (at(j) - at(3 * v + c)).abs() + u[j].abs() }
        };
        let mut acc = [0.0; 3];
        for e in self.elements_at(v) {
            let (a, b) = self.pairs[e];
            let q0 = &self.rest_local[e];
            let ev = evaluate_at(self.model, &self.elements[e], q0, u, a, b);
            let (side, h) = (if a == v { 0 } else { 3 }, ev.full_hess());
            for (k, out) in acc.iter_mut().enumerate() {
                for j in 0..6 {
                    let g = if j < 3 { 3 * a + j } else { 3 * b + j - 3 };
                    *out += h[(side + k, j)].abs() * m(g);
                }
            }
        }
        acc.map(|x| atol + f64::EPSILON * x)
    }

    /// [`Solver::round_off_floor`] at the latest assembly's configuration
    /// `u`, from its elements' rows (the same sums, each element's position
    /// magnitudes added in another order, so equal to rounding), each made
    /// once per element and assembly. Near the round-off floor a closed
    /// curve's residual asks for the floors of a few percent of its dofs
    /// (6% on the benchmark's 10,000-vertex ring), each vertex's two
    /// elements evaluated again per dof made that residual cost as much as
    /// an assembly. (Rows written by every assembly would cost it 5-12%:
    /// the assembly writes them only where the residuals have been asking
    /// for many, see [`FloorCache::demand`].)
    fn round_off_floor_cached(&mut self, v: usize, u: &[f64]) -> [f64; 3] {
        let mut acc = [0.0f64; 3];
        for e in self.elements_at(v) {
            if self.floors.stamp[e] != self.floors.assembly {
                let (a, b) = self.pairs[e];
                let q0 = &self.rest_local[e];
                let lq = local_q(q0, u, a, b);
                let ev = evaluate_local(self.model, &self.elements[e], q0, &lq);
                self.floors.rows[e] = floor_row(&lq, u, a, b, &ev);
                self.floors.stamp[e] = self.floors.assembly;
            }
            let row = &self.floors.rows[e];
            // (rows 1 and 2 are the chord's, which both ends' x and y read;
            // the rotation's is row 0 at the element's first vertex, 3 at its last)
            let theta = if self.pairs[e].0 == v { row[0] } else { row[3] };
            acc[0] += row[1];
            acc[1] += row[2];
            acc[2] += theta;
        }
        let atol = self.force_floor();
        acc.map(|x| atol + f64::EPSILON * x)
    }

    /// The elements meeting at vertex `v`: `v - 1` and `v` (element `n - 1`
    /// closes a closed curve at vertex 0), the one before first.
    fn elements_at(&self, v: usize) -> impl Iterator<Item = usize> + use<> {
        self.elements_beside(v).into_iter().flatten()
    }

    /// [`Solver::elements_at`] as `[before, after]`.
    fn elements_beside(&self, v: usize) -> [Option<usize>; 2] {
        let ne = self.elements.len();
        let before = if v > 0 { Some(v - 1) } else { (ne == self.n).then(|| ne - 1) };
        let after = (v < ne).then_some(v);
        [before, after]
    }

    /// The part of [`Solver::round_off_floor`] common to every dof.
    fn force_floor(&self) -> f64 {
        16.0 * f64::EPSILON * self.force_scale
    }

    /// Solves `problem` from its rest state with zero initial loads.
    pub fn solve_problem(&mut self, problem: &Problem) -> Result<Equilibrium, SolveError> {
        problem.validate()?;
        let rest = State::rest(&problem.curve);
        self.solve(Step { from: &rest, from_loads: &[], constraints: &problem.constraints, loads: &problem.loads })
    }

    /// Finds the equilibrium of `step.constraints` and `step.loads`, starting
    /// from the equilibrium `step.from` (in equilibrium with
    /// `step.from_loads`). Prescribed motions are applied in adaptive
    /// sub-steps, then loads, with arc-length continuation past limit points.
    /// On failure nothing is changed and the error says why.
    pub fn solve(&mut self, step: Step<'_>) -> Result<Equilibrium, SolveError> {
        self.chain.set_plain_limits(self.options.plain_elimination);
        let mut work = [self.pooled(), self.pooled(), self.pooled()];
        let [f0, f1, q] = &mut work;
        let result = self.solve_from(step, f0, f1, q);
        self.pool.extend(work);
        if result.is_err() {
            // the factors of a failed search are of states far from any kept one
            self.chain.forget();
        }
        result
    }

    /// A vector from the pool (any length, any content).
    fn pooled(&mut self) -> Vec<f64> {
        self.pool.pop().unwrap_or_default()
    }

    /// A pooled copy of `v`.
    fn pooled_copy(&mut self, v: &[f64]) -> Vec<f64> {
        let mut c = self.pooled();
        c.clear();
        c.extend_from_slice(v);
        c
    }

    /// [`Solver::solve`] with storage for the load vectors and the
    /// displacements.
    fn solve_from(&mut self, step: Step<'_>, f0: &mut Vec<f64>, f1: &mut Vec<f64>, q: &mut Vec<f64>) -> Result<Equilibrium, SolveError> {
        let n = self.n;
        step.from.check_fits_count(n)?;
        step.constraints.validate(n)?;
        crate::model::check_state_resolution(step.from, self.shortest)?;
        crate::model::check_constraints_resolution(step.constraints, self.shortest)?;
        if let Some(&(a, b)) = self.pairs.iter().find(|&&(a, b)| step.from.point(a) == step.from.point(b)) {
            return Err(ModelError::CoincidentState { from: a, to: b }.into());
        }
        if let Some((a, b)) = step.constraints.coincident_neighbours(n, self.krel.corner.is_some()) {
            return Err(ModelError::CoincidentConstraints { from: a, to: b }.into());
        }
        load_vector_into(n, step.from_loads, f0)?;
        // (each solve searches its shifts afresh: its result depends on its
        // own start, not on earlier solves)
        self.shift_exponent = (SHIFT_EXPONENT_START, false);
        load_vector_into(n, step.loads, f1)?;
        let (f0, f1) = (f0.as_slice(), f1.as_slice());

        // The solver's unknowns are displacements from the rest state.
        let from = step.from.as_slice();
        match &self.last {
            Some((state, u)) if same_bits(state, from) => {
                q.clear();
                q.extend_from_slice(u);
            }
            _ => {
                // (nor is the factor the latest solve ended with near)
                self.chain.forget();
                self.displacements_into(from, q);
            }
        }
        let mut fixed = vec![false; 3 * n];
        let mut target = self.pooled_copy(q);
        for c in step.constraints.iter() {
            let i = c.index();
            fixed[i] = true;
            target[i] = c.value - self.rest_q[i];
        }
        let user_fixed = fixed.clone();
        self.hold_free_rigid_modes(from, step.constraints, &mut fixed, f1)?;
        let mut report = Report {
            converged: false,
            iterations: 0,
            substeps: 0,
            residual: 0.0,
            energy: 0.0,
            escapes: 0,
            arc_length: false,
        };

        // Stage 1: prescribed motion under the starting loads.
        let (start, mut trial) = (self.pooled_copy(q), self.pooled());
        let moved = self.displacement_stage(q, &start, &mut trial, &target, &fixed, f0, &mut report);
        self.pool.extend([target, start, trial]);
        moved?;
        // Stage 2: the loads.
        if f0 != f1 {
            self.load_stage(q, &fixed, f0, f1, &mut report)?;
        } else if report.substeps == 0 {
            // Nothing moved: still make sure the start is an equilibrium. It
            // may be far from one (the equilibrium of another model, after a
            // switch) and there is no path to split into sub-steps, so
            // Newton gets a larger budget.
            self.newton_within(q, &fixed, f1, &mut report, 4 * self.options.max_iterations)?;
        }

        // Final residual over every dof the user left free.
        let energy = self.assemble_cached(q);
        let (max_abs, potential) = match &self.residual_memo {
            Some(m) if self.remembered(Some(m), &user_fixed, f1) => (m.max_abs, m.potential),
            _ => {
                let mut r = self.pooled();
                r.resize(3 * n, 0.0);
                let res = self.residual(energy, q, f1, &user_fixed, &mut r);
                self.pool.push(r);
                (res.max_abs, res.potential)
            }
        };
        // A segment collapsed to (nearly) a point where the residual is not
        // small outright: no equilibrium. The element's frame is undefined
        // there and the round-off floors, which grow as the chord's inverse
        // square, accept anything (a newcomer's 3-vertex rod with both ends
        // pinned at one point ended "converged" on a point, residual 5; 4
        // vertices, 3e26). A short chord in equilibrium (a rod held straight
        // under an axial load of 0.99995 EA: residual 1e-15, a reviewer's),
        // or in the linear model, which has no frame to lose, stands. (The
        // end only: a path may pass through a collapse and snap out of it,
        // as a rod whose ends are brought together with its middle held on
        // their line does, folding.)
        if self.model != ModelKind::Linear
            && !(max_abs <= COLLAPSED_RESIDUAL * self.force_scale)
            && let Some((from, to)) = self.collapsed_segment(q)
        {
            return Err(SolveError::Collapsed { from, to, iterations: report.iterations });
        }
        report.residual = max_abs;
        report.energy = potential - f1.iter().zip(&self.rest_q).map(|(a, b)| a * b).sum::<f64>();
        report.converged = true;
        // Absolute unknowns; prescribed and held ones exactly as given.
        let mut abs: Vec<f64> = q.iter().zip(&self.rest_q).map(|(a, b)| a + b).collect();
        for i in 0..3 * n {
            if fixed[i] {
                abs[i] = from[i];
            }
        }
        for c in step.constraints.iter() {
            abs[c.index()] = c.value;
        }
        let state = State::from_vec(abs).map_err(|_| SolveError::NotConverged {
            iterations: report.iterations,
            residual: f64::NAN,
        })?;
        // (the displacements change places with the kept ones, whose
        // storage goes back to the pool with `q`)
        let (mut kept_state, mut kept_u) = self.last.take().unwrap_or_default();
        kept_state.clear();
        kept_state.extend_from_slice(state.as_slice());
        std::mem::swap(q, &mut kept_u);
        self.last = Some((kept_state, kept_u));
        Ok(Equilibrium { state, report })
    }

    /// The first element whose chord in the displacements `u` is shorter
    /// than [`COLLAPSED_CHORD`] of its rest length, as its two vertices.
    fn collapsed_segment(&self, u: &[f64]) -> Option<(usize, usize)> {
        let short = |&(&(a, b), q0): &(&(usize, usize), &[f64; 6])| {
            let lq = local_q(q0, u, a, b);
            // (squared lengths; a NaN chord is no collapse: the residual says NaN)
            lq[3] * lq[3] + lq[4] * lq[4] < COLLAPSED_CHORD * COLLAPSED_CHORD * (q0[3] * q0[3] + q0[4] * q0[4])
        };
        self.pairs.iter().zip(&self.rest_local).find(short).map(|(&p, _)| p)
    }

    /// Holds one extra dof per rigid motion the constraints leave free.
    fn hold_free_rigid_modes(
        &self,
        q: &[f64],
        constraints: &Constraints,
        fixed: &mut [bool],
        f: &[f64],
    ) -> Result<(), SolveError> {
        let n = self.n;
        let (mut cx, mut cy) = (0.0, 0.0);
        for i in 0..n {
            cx += q[3 * i];
            cy += q[3 * i + 1];
        }
        cx /= n as f64;
        cy /= n as f64;
        let size = self.rest_length.max(f64::MIN_POSITIVE);
        // Rigid modes at dof i: translation x, translation y, rotation about
        // the centroid (scaled so that all entries are of order one).
        let mode = |i: usize| -> [f64; 3] {
            let v = i / 3;
            match i % 3 {
                0 => [1.0, 0.0, -(q[3 * v + 1] - cy) / size],
                1 => [0.0, 1.0, (q[3 * v] - cx) / size],
                _ => [0.0, 0.0, 1.0 / size],
            }
        };
        let mut ctc = nalgebra::Matrix3::<f64>::zeros();
        let mut rows = 0usize;
        for (i, &fx) in fixed.iter().enumerate() {
            if fx {
                // Unit rows: a held rotation (row 1 / size) counts as much
                // as a held position, however long the curve.
                let m = nalgebra::Vector3::from(mode(i)).normalize();
                ctc += m * m.transpose();
                rows += 1;
            }
        }
        let eig = ctc.symmetric_eigen();
        let scale = ctc.trace().max(1.0 / (size * size));
        let mut free: Vec<nalgebra::Vector3<f64>> = Vec::new();
        for k in 0..3 {
            if rows == 0 || eig.eigenvalues[k] <= 1e-10 * scale {
                free.push(eig.eigenvectors.column(k).into_owned());
            }
        }
        if free.is_empty() {
            return Ok(());
        }
        // Loads doing work along a free motion: no equilibrium exists.
        let fnorm: f64 = f.iter().map(|v| v.abs()).sum();
        for c in &free {
            let work: f64 = (0..3 * n).map(|i| f[i] * nalgebra::Vector3::from(mode(i)).dot(c)).sum();
            if work.abs() > 1e-9 * fnorm.max(f64::MIN_POSITIVE) && fnorm > 0.0 {
                let motion = if c[2].abs() > 0.5 { "rotation" } else { "translation" };
                return Err(SolveError::Unbalanced { motion });
            }
        }
        // Candidates in order of preference: rotations of held vertices, then
        // the vertex nearest the centroid, then every other dof.
        let nearest = (0..n)
            .min_by(|&a, &b| {
                let da = (q[3 * a] - cx).powi(2) + (q[3 * a + 1] - cy).powi(2);
                let db = (q[3 * b] - cx).powi(2) + (q[3 * b + 1] - cy).powi(2);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        let mut candidates: Vec<usize> = Vec::new();
        for c in constraints.iter() {
            candidates.push(3 * c.vertex + 2);
        }
        candidates.extend([3 * nearest, 3 * nearest + 1, 3 * nearest + 2]);
        candidates.extend(0..3 * n);
        let mut chosen: Vec<Vec<f64>> = Vec::new();
        for i in candidates {
            if chosen.len() == free.len() {
                break;
            }
            if fixed[i] {
                continue;
            }
            let m = nalgebra::Vector3::from(mode(i));
            let mut row: Vec<f64> = free.iter().map(|c| m.dot(c)).collect();
            let norm0 = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm0 < 1e-6 {
                continue;
            }
            for prev in &chosen {
                let dot: f64 = row.iter().zip(prev).map(|(a, b)| a * b).sum();
                row.iter_mut().zip(prev).for_each(|(a, b)| *a -= dot * b);
            }
            let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.3 * norm0 {
                row.iter_mut().for_each(|v| *v /= norm);
                chosen.push(row);
                fixed[i] = true;
            }
        }
        Ok(())
    }

    /// Applies the prescribed values in adaptive sub-steps, from `start` (a
    /// copy of `q`), with storage for the sub-steps' trial states.
    #[allow(clippy::too_many_arguments)]
    fn displacement_stage(
        &mut self,
        q: &mut Vec<f64>,
        start: &[f64],
        trial: &mut Vec<f64>,
        target: &[f64],
        fixed: &[bool],
        f: &[f64],
        report: &mut Report,
    ) -> Result<(), SolveError> {
        let (mut max_rot, mut max_move): (f64, f64) = (0.0, 0.0);
        for v in 0..self.n {
            let (i, j, k) = (3 * v, 3 * v + 1, 3 * v + 2);
            if fixed[i] || fixed[j] {
                let dx = if fixed[i] { target[i] - start[i] } else { 0.0 };
                let dy = if fixed[j] { target[j] - start[j] } else { 0.0 };
                max_move = max_move.max(dx.hypot(dy));
            }
            if fixed[k] {
                max_rot = max_rot.max((target[k] - start[k]).abs());
            }
        }
        if max_rot == 0.0 && max_move == 0.0 {
            return Ok(());
        }
        let move_cap = self.options.max_move_step * self.rest_length;
        let mut dt_cap = 1.0f64;
        if self.model != ModelKind::Linear {
            if max_rot > 0.0 {
                dt_cap = dt_cap.min(self.options.max_rotation_step / max_rot);
            }
            if max_move > 0.0 {
                dt_cap = dt_cap.min(move_cap / max_move);
            }
        }
        let mut t = 0.0f64;
        let mut dt = dt_cap;
        let mut last_error = None;
        // (splits at saddles are bounded per stage, so that a path that kept
        // meeting them costs at most this many sub-steps more than before)
        let mut splits_left = MAX_SADDLE_SPLITS;
        let dt_min = smallest_substep(self.slender);
        // (nor does a split take a sub-step below the smallest one)
        let split_above = (SPLIT_SADDLES_ABOVE * dt_cap).max(2.0 * dt_min);
        while t < 1.0 {
            if report.substeps >= self.options.max_substeps || dt < dt_min {
                return Err(match last_error {
                    Some(e @ SolveError::NotConverged { residual, .. }) if residual.is_finite() => e,
                    Some(e @ SolveError::Singular { .. }) => e,
                    _ => SolveError::Unreached { what: "prescribed motion", reached: t, iterations: report.iterations },
                });
            }
            let t_next = if t + dt >= 1.0 - 1e-12 { 1.0 } else { t + dt };
            trial.clear();
            trial.extend_from_slice(q);
            for i in 0..trial.len() {
                if fixed[i] {
                    trial[i] = if t_next == 1.0 { target[i] } else { start[i] + t_next * (target[i] - start[i]) };
                }
            }
            report.substeps += 1;
            // On a sub-step this small the path has a limit point (a snap):
            // the equilibrium beyond may be far, so Newton gets longer, on
            // the first few such sizes only (a motion that cannot be followed
            // at all should fail in about the time it did).
            let snap = dt <= dt_cap / 64.0 && dt > dt_cap / 1024.0;
            let budget = if snap { 10 * self.options.max_iterations } else { self.options.max_iterations };
            self.split_saddles = (dt > split_above && splits_left > 0, false);
            let outcome = self.substep(q, trial, fixed, f, report, budget);
            let split = std::mem::replace(&mut self.split_saddles, (false, false)).1;
            match outcome {
                Err(_) if split => {
                    // (an attempt split at a saddle is not one of the path's
                    // sub-steps, and is bounded apart: `max_substeps` is
                    // not spent on it)
                    report.substeps -= 1;
                    splits_left -= 1;
                    dt *= 0.5;
                    self.chain.forget();
                }
                // A jump that persists on a tiny sub-step is a snap (a limit
                // point of the prescribed path, as when a twisted rod throws a
                // loop): a real rod snaps too, so the stable equilibrium on
                // the far side is taken.
                Ok(continuous) if continuous || dt <= dt_cap / 64.0 => {
                    std::mem::swap(q, trial);
                    t = t_next;
                    dt = (2.0 * dt).min(dt_cap);
                }
                Ok(_) => {
                    last_error = Some(SolveError::NotConverged { iterations: report.iterations, residual: f64::NAN });
                    dt *= 0.5;
                    // (its factors are of the rejected attempt, not of `q`)
                    self.chain.forget();
                }
                Err(e @ (SolveError::Invalid(_) | SolveError::Cancelled)) => return Err(e),
                Err(e) => {
                    last_error = Some(e);
                    dt *= 0.5;
                    self.chain.forget();
                }
            }
        }
        // Exact prescribed values, to the last bit.
        for i in 0..q.len() {
            if fixed[i] {
                q[i] = target[i];
            }
        }
        Ok(())
    }

    /// One sub-step from the equilibrium `q` to prescribed values already
    /// written into `trial`: tangent predictor, then Newton. `Ok(false)`:
    /// converged, but some relative rotation jumped (a snap, or a sub-step too
    /// large to follow the curve continuously).
    fn substep(
        &mut self,
        q: &[f64],
        trial: &mut Vec<f64>,
        fixed: &[bool],
        f: &[f64],
        report: &mut Report,
        budget: usize,
    ) -> Result<bool, SolveError> {
        let n3 = q.len();
        // Predictor: K_ff dq_f = -(r_f + K_fc dq_c) at the previous equilibrium.
        let memo = self.residual_memo.take();
        let energy = self.assemble_cached(q);
        let Buffers { mut r, step: mut rhs, trial: mut dc, mut work } = std::mem::take(&mut self.buffers).sized(n3);
        // (the residual the Newton solve that led to `q` ended on, if it was
        // of this configuration and mask without loads, is in `r` already)
        if !self.remembered(memo.as_ref(), fixed, f) {
            self.residual(energy, q, f, fixed, &mut r);
        }
        for i in 0..n3 {
            dc[i] = if fixed[i] { trial[i] - q[i] } else { 0.0 };
        }
        // The factor of the Newton iteration that led to `q` (one step from
        // it) serves the predictor if there is one; else a fresh one.
        // Its step gets one step of iterative refinement against the
        // tangent at `q` (the factor is of the tangent one Newton step away)
        // when the Newton solve that led to `q` took more than one iteration
        // or ended past the residual's cheap floor. Measured, after a
        // one-iteration solve that ended within it (most drags of open
        // curves): the refinement (a product, a solve and a bordered update)
        // changed no iteration count and cost 8% of a 10,000-vertex step.
        // Where the path is more nonlinear (long fine rods, the paper's
        // figure scripts) every solve takes several iterations and the
        // predictor is always refined, as before; on closed curves an
        // unrefined predictor's solve tends to end at the round-off floor,
        // which makes every residual there costlier than the refinement.
        // An unrefined predictor whose solve then took more than one
        // iteration (closed curves, say) has the refinement back for a
        // stretch of steps, doubling each time (4, 8, ... up to 1024), so
        // that steps do not alternate between the two.
        let refine = self.newton_iterations > 1 || !self.newton_cheap || self.refine_stretch.0 > 0;
        let again = self.options.reuse_factor && self.chain.step_again(&self.krel, &r, Some(&dc), fixed, &mut rhs, refine) == Some(0);
        let chained = again || self.chain.step(&self.krel, &r, Some(&dc), fixed, &mut rhs) == Some(0);
        let mut predicted: Option<(Vec<f64>, Vec<f64>, bool)> = None;
        let factored = chained || {
            // the plain elimination: rhs = -(r_f + K_fc dq_c)
            self.absolute_tangent();
            self.k.mul_vec(&dc, &mut rhs);
            for i in 0..n3 {
                rhs[i] = if fixed[i] { 0.0 } else { -(r[i] + rhs[i]) };
            }
            self.factor_eliminated(fixed, true).is_ok() && {
                self.factor.solve_in_place(&mut rhs);
                true
            }
        };
        // Whether Newton starts from the tangent predictor of a stable start.
        let mut from_stable = false;
        if factored {
            let stable = chained || self.factor.is_positive_definite();
            report.iterations += 1;
            let max_rot = (0..self.n).filter(|v| !fixed[3 * v + 2]).map(|v| rhs[3 * v + 2].abs()).fold(0.0, f64::max);
            // A predictor from an indefinite tangent, one that turns vertices
            // by more than a radian, or one the factorisation could not
            // resolve, is dropped: Newton starts from the prescribed values.
            let usable = stable && rhs.iter().all(|v| v.is_finite()) && (self.model == ModelKind::Linear || max_rot <= 1.0);
            from_stable = usable;
            if usable {
                for i in 0..n3 {
                    if !fixed[i] {
                        trial[i] = q[i] + rhs[i];
                    }
                }
                if self.model != ModelKind::Linear {
                    self.turn_with_chords(q, trial, fixed, &mut work);
                }
                // The first-order prediction and the increment, kept to
                // measure this sub-step's correction; the previous one's
                // added where it continues that one. (Not while the tangent
                // predictor alone leaves Newton one iteration: there is
                // nothing to gain, and on long curves the copies cost.)
                let wanted = self.newton_iterations > 1 || self.correction.is_some();
                if self.options.second_order_predictor && self.model != ModelKind::Linear && wanted {
                    let first = self.pooled_copy(trial);
                    let increment = self.pooled_copy(&dc);
                    let continued = self.add_correction(q, trial, &increment, fixed, f);
                    predicted = Some((first, increment, continued));
                }
            }
        }
        self.buffers = Buffers { r, step: rhs, trial: dc, work };
        if trial.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NotConverged { iterations: report.iterations, residual: f64::NAN });
        }
        let escapes = report.escapes;
        // A predicted state whose tangent is indefinite, from a stable start:
        // the sub-step passed a bifurcation (a rod pushed past buckling),
        // and Newton's modified steps from there leave the saddle toward a
        // side that round-off picks (measured: a clamped rod of 184
        // vertices pushed toward its clamp and lowered in one step bowed
        // down or up as atan2's last bit went, the continuous path up; a
        // newcomer found 7 of 18 lowered pushes of a 500-vertex rod bowed
        // the wrong way). The sub-step is halved instead, down to where
        // the predictor stays stable past the bifurcation: the path is
        // followed as a slow push would (the 184-vertex drag: 16 sub-steps
        // and 103 iterations, against 1 and 40; pushes of 500 and 700
        // vertices 75-290 iterations, against 150-380). A push exactly along the
        // rod's axis has no side: its predictor stays straight however
        // small the sub-step, which is halved down to the split's bound
        // before round-off picks the side as before (a reviewer measured
        // 110-140 iterations where 13-55 were taken). The inertia is the
        // chain solve's, or the plain elimination's where that takes the
        // mask. (Long curves also split at saddles at rest with many
        // directions down, see [`SPLIT_SADDLES_VERTICES`]: a sub-step
        // whose predictor is indefinite already is not split here; nor where
        // saddles are to be kept, `max_escapes` 0.)
        self.split_past_bifurcation = from_stable && self.options.split_past_bifurcations && self.options.max_escapes > 0;
        let solved = self.newton_within(trial, fixed, f, report, budget);
        self.split_past_bifurcation = false;
        solved?;
        if again {
            let (left, next) = &mut self.refine_stretch;
            if refine {
                *left = left.saturating_sub(1);
            } else if self.newton_iterations > 1 || !self.newton_cheap {
                *left = *next;
                *next = (2 * *next).min(1024);
            }
        }
        let continuous = self.model == ModelKind::Linear || self.follows_continuously(q, trial);
        // (a sub-step that jumped or left a saddle is not a smooth path's)
        match predicted {
            Some((first, increment, continued)) if continuous && report.escapes == escapes && self.newton_iterations <= SMOOTH_NEWTON => {
                self.keep_correction(trial, first, increment, fixed, f, continued)
            }
            Some((first, increment, _)) => {
                self.correction = None;
                self.pool.extend([first, increment]);
            }
            None => {}
        }
        Ok(continuous)
    }

    /// Adds to the prediction `trial` from the equilibrium `q` the
    /// correction of [`Correction`] for the increment `dc`, if the latest
    /// sub-step ended at `q` with this mask and these loads and `dc`
    /// continues its increment: nearly parallel (off it by at most a
    /// tenth), `0 < s <= 2` times as long. With the correction before it,
    /// the two are extrapolated linearly to this sub-step (each taken at
    /// the middle of its increment). Returns whether it applied.
    fn add_correction(&self, q: &[f64], trial: &mut [f64], dc: &[f64], fixed: &[bool], f: &[f64]) -> bool {
        let Some(m) = &self.correction else { return false };
        if m.fixed != fixed || !same_bits(&m.loads, f) || !same_bits(&m.end, q) {
            return false;
        }
        let (mut dd, mut dp, mut pp) = (0.0f64, 0.0f64, 0.0f64);
        for &i in &m.held {
            dd += dc[i] * dc[i];
            dp += dc[i] * m.dc[i];
            pp += m.dc[i] * m.dc[i];
        }
        if !(pp > 0.0 && dd > 0.0) {
            return false;
        }
        let ratio = dp / pp;
        let off = (dd - 2.0 * ratio * dp + ratio * ratio * pp).max(0.0);
        if !(ratio > 0.0 && ratio <= 2.0 && off <= 0.01 * dd) {
            return false;
        }
        let h = ratio * m.h;
        let h2 = h * h;
        match &m.prev {
            Some((before, h0)) => {
                let w = (m.h + h) / (h0 + m.h);
                for i in 0..trial.len() {
                    if !fixed[i] {
                        trial[i] += h2 * (m.corr[i] + w * (m.corr[i] - before[i]));
                    }
                }
            }
            None => {
                for i in 0..trial.len() {
                    if !fixed[i] {
                        trial[i] += h2 * m.corr[i];
                    }
                }
            }
        }
        true
    }

    /// Keeps what Newton added to the first-order prediction `first` to
    /// reach the equilibrium `end`, for the next sub-step (see
    /// [`Correction`]); `increment` is this sub-step's prescribed one, and
    /// `continued` whether the latest correction applied to it.
    fn keep_correction(&mut self, end: &[f64], mut first: Vec<f64>, increment: Vec<f64>, fixed: &[bool], f: &[f64], continued: bool) {
        let mut m = self.correction.take().unwrap_or_default();
        if m.fixed != fixed {
            m.fixed.clear();
            m.fixed.extend_from_slice(fixed);
            m.held = (0..fixed.len()).filter(|&i| fixed[i]).collect();
        }
        let h = m.held.iter().map(|&i| increment[i] * increment[i]).sum::<f64>().sqrt();
        if !(h > 0.0) {
            self.pool.extend([first, increment]);
            return;
        }
        let scale = 1.0 / (h * h);
        for i in 0..first.len() {
            first[i] = if fixed[i] { 0.0 } else { (end[i] - first[i]) * scale };
        }
        m.end.clear();
        m.end.extend_from_slice(end);
        m.loads.clear();
        m.loads.extend_from_slice(f);
        let (old_corr, old_h) = (std::mem::replace(&mut m.corr, first), std::mem::replace(&mut m.h, h));
        self.pool.push(std::mem::replace(&mut m.dc, increment));
        if let Some((before, _)) = m.prev.take() {
            self.pool.push(before);
        }
        if continued {
            m.prev = Some((old_corr, old_h));
        } else {
            self.pool.push(old_corr);
        }
        self.correction = Some(m);
    }

    /// Corrects the free rotations of a linear prediction `trial` from `q`
    /// by how far its chords really turned beyond their linearised turn
    /// (`atan2(c x c', c . c')` against `c x dc / |c|^2`), averaged over the
    /// chords at the vertex. The linear predictor turns a vertex by the
    /// linearised turn of its chords, so a rod bent by a slope `s` gets
    /// rotations off by about `s^3 / 3`: against a bending stiffness `3 EI /
    /// l0` per element, moments that grow as the segments shrink (on a fine
    /// rod they made the predicted state's tangent indefinite by the
    /// thousand). `acc` is working storage of `3 n` entries.
    fn turn_with_chords(&self, q: &[f64], trial: &mut [f64], fixed: &[bool], acc: &mut [f64]) {
        // acc[e]: how much further than linearised element e's chord turned
        // (the chords of local_q, read directly)
        let chord = |u: &[f64], a: usize, b: usize, q0: &[f64; 6]| (q0[3] + (u[3 * b] - u[3 * a]), q0[4] + (u[3 * b + 1] - u[3 * a + 1]));
        // (atan2 for every turn, four at a time as the assembly's: a turn
        // is not small where a loop is thrown)
        // (the elements from `from` on, into `acc`; on two threads where
        // the curve is long, each element's the same bits)
        let turns = |acc: &mut [f64], from: usize| {
            let end = from + acc.len();
            for e0 in (from..end).step_by(4) {
                let (mut ys, mut xs) = ([0.0f64; 4], [1.0f64; 4]);
                let mut ends = [(0.0f64, 0.0f64); 4];
                for k in 0..4.min(end - e0) {
                    let ((a, b), q0) = (self.pairs[e0 + k], &self.rest_local[e0 + k]);
                    let ((cx, cy), (nx, ny)) = (chord(q, a, b, q0), chord(trial, a, b, q0));
                    ys[k] = cx * ny - cy * nx;
                    xs[k] = cx * nx + cy * ny;
                    let (dx, dy) = (nx - cx, ny - cy);
                    ends[k] = (cx * dy - cy * dx, cx * cx + cy * cy);
                }
                let turned = wide::f64x4::from(ys).atan2(wide::f64x4::from(xs)).to_array();
                for k in 0..4.min(end - e0) {
                    acc[e0 - from + k] = turned[k] - ends[k].0 / ends[k].1;
                }
            }
        };
        self.helper.halves_mut(&mut acc[..self.pairs.len()], PARALLEL_ELEMENTS, turns);
        // Per vertex, the mean over its elements, summed in their order.
        for v in 0..self.n {
            let i = 3 * v + 2;
            if fixed[i] {
                continue;
            }
            let mean = match self.elements_beside(v) {
                [Some(p), Some(e)] => (0.0 + acc[p] + acc[e]) / 2.0,
                [Some(e), None] | [None, Some(e)] => 0.0 + acc[e],
                [None, None] => continue,
            };
            trial[i] += mean;
        }
    }

    /// Whether no element's relative rotation changes by more than 1.5
    /// between two states (displacements): a sub-step must follow the curve
    /// continuously, never jump a turn.
    fn follows_continuously(&self, a: &[f64], b: &[f64]) -> bool {
        // Per element, a cheap bound first: a relative rotation changes by at
        // most its vertex's rotation plus its chord's, and two chords u, v
        // at an angle phi <= pi satisfy |u - v| >= 2 min(|u|, |v|) phi / pi.
        // Only where the bound is not below 0.5 is the change computed
        // exactly. (Squared, the bound's chord part needs no square root:
        // 2 chord_turn < m is pi^2 |u - v|^2 < m^2 min(|u|^2, |v|^2); where
        // that holds by a margin the bound is below 0.5 whatever the
        // rounding, else the bound is computed as it always was, so that
        // the verdict near its threshold is the same too.)
        let pi2 = std::f64::consts::PI * std::f64::consts::PI;
        // (the elements of `range`; on two threads where the curve is long)
        // (a jump found in one half ends the other's search too)
        let jumped = std::sync::atomic::AtomicBool::new(false);
        let within = |mut range: std::ops::Range<usize>| {
            range.all(|e| {
                let ok = !jumped.load(std::sync::atomic::Ordering::Relaxed) && self.turns_within(e, a, b, pi2);
                if !ok {
                    jumped.store(true, std::sync::atomic::Ordering::Relaxed);
                }
                ok
            })
        };
        match self.helper.halves(self.elements.len(), PARALLEL_ELEMENTS, within) {
            (first, Some(second)) => first && second,
            (all, None) => all,
        }
    }

    /// [`Solver::follows_continuously`] for the element `e`.
    #[inline(always)]
    fn turns_within(&self, e: usize, a: &[f64], b: &[f64], pi2: f64) -> bool {
        let ((i, j), q0, e) = (self.pairs[e], &self.rest_local[e], &self.elements[e]);
        let turn = (b[3 * i + 2] - a[3 * i + 2]).abs().max((b[3 * j + 2] - a[3 * j + 2]).abs());
        let (ux, uy) = (q0[3] + (a[3 * j] - a[3 * i]), q0[4] + (a[3 * j + 1] - a[3 * i + 1]));
        let (vx, vy) = (q0[3] + (b[3 * j] - b[3 * i]), q0[4] + (b[3 * j + 1] - b[3 * i + 1]));
        let (dx, dy) = (vx - ux, vy - uy);
        let (dd2, l2) = (dx * dx + dy * dy, (ux * ux + uy * uy).min(vx * vx + vy * vy));
        let m = 0.5 - 2.0 * turn;
        if m > 1e-3 && pi2 * dd2 < 0.99 * (m * m * l2) {
            return true;
        }
        let chord_turn = std::f64::consts::FRAC_PI_2 * (dd2 / l2).sqrt();
        if turn * 2.0 + 2.0 * chord_turn < 0.5 {
            return true;
        }
        let ma = element::modes(self.model, e, &local_q(q0, a, i, j), q0);
        let mb = element::modes(self.model, e, &local_q(q0, b, i, j), q0);
        !((ma.r2 - mb.r2).abs().max((ma.r3 - mb.r3).abs()) > 1.5)
    }

    /// Newton-Raphson on the free dofs of `q`, with line search on the total
    /// potential energy, modified pivots (or diagonal shifts) where the
    /// tangent is not positive definite and escape along negative curvature
    /// from saddles.
    fn newton(&mut self, q: &mut [f64], fixed: &[bool], f: &[f64], report: &mut Report) -> Result<(), SolveError> {
        self.newton_within(q, fixed, f, report, self.options.max_iterations)
    }

    /// [`Solver::newton`] with at most `budget` iterations.
    fn newton_within(&mut self, q: &mut [f64], fixed: &[bool], f: &[f64], report: &mut Report, budget: usize) -> Result<(), SolveError> {
        let mut buffers = std::mem::take(&mut self.buffers).sized(q.len());
        let before = report.iterations;
        self.newton_cheap = false;
        let result = self.newton_in(q, fixed, f, report, budget, &mut buffers);
        self.newton_iterations = report.iterations - before;
        self.buffers = buffers;
        result
    }

    /// [`Solver::newton_within`] with its working vectors.
    fn newton_in(
        &mut self,
        q: &mut [f64],
        fixed: &[bool],
        f: &[f64],
        report: &mut Report,
        budget: usize,
        buffers: &mut Buffers,
    ) -> Result<(), SolveError> {
        let n3 = q.len();
        let Buffers { r, step, trial, work } = buffers;
        let (mut r, mut step, trial, mut work) = (r.as_mut_slice(), step.as_mut_slice(), trial.as_mut_slice(), work.as_mut_slice());
        // Whether the inertia at the latest factorisation is known.
        // The inertia of the equilibrium a solve starts from says nothing
        // about the one it ends on (a straight rod pushed toward its clamp is
        // a saddle reached by a perfectly stable linear predictor), so
        // convergence is accepted only on the inertia of a factorisation made
        // here, at the last iterate (one Newton step from the point).
        let mut inertia_known = false;
        // Whether that factorisation found the tangent indefinite on the
        // constraints (the chain solve's inertia where it applies): a point
        // of zero residual is then a saddle, whatever direction is known
        // (a known direction implies it).
        let mut saddle = false;
        let mut escapes_here = 0;
        // Escapes from a point of zero residual, counted apart (escapes on
        // the way must not use up the ones that leave a saddle); each that
        // goes down lengthens the budget, as the stable equilibrium beyond
        // may be far (a long rod's buckled shape from its straight one).
        let mut escapes_at_rest = 0;
        let mut limit = budget;
        let mut done = 0;
        // Strain energy when the assembly (forces, tangent) is already at `q`.
        let mut assembled: Option<f64> = None;
        // The residual at `q`, in `work`, when the line search made it there.
        let mut known: Option<Residual> = None;
        let mut best = f64::INFINITY;
        let mut lowest = f64::INFINITY;
        let (mut stalled, mut unhalved) = (0, 0);
        // Whether an iterate was at rest by the rule without the potential's
        // fall (where the solve used to end): then one near at the end of
        // the budget is taken too.
        let mut stable_at_rest = false;
        // Whether the latest iterate could not be improved on (no step above
        // the unknowns' resolution, or no step length that goes down) while
        // near convergence, at a saddle: it is then taken as at rest.
        let mut stuck = false;
        while done < limit {
            done += 1;
            if self.cancelled() {
                return Err(SolveError::Cancelled);
            }
            let energy = match assembled.take() {
                Some(e) => e,
                None => self.assemble(q, true),
            };
            // (the energy's rounding at `q`: the assembly just made or kept is there)
            let energy_floor = self.energy_floor;
            let res = match known.take() {
                Some(res) => {
                    r.copy_from_slice(work);
                    #[cfg(debug_assertions)]
                    self.check_known_residual(&res, energy, q, f, fixed, r);
                    res
                }
                None => self.residual(energy, q, f, fixed, &mut r),
            };
            self.remember_residual(&res, fixed);
            if !res.potential.is_finite() || res.max_abs.is_nan() {
                return Err(SolveError::NotConverged { iterations: report.iterations, residual: f64::NAN });
            }
            // Stagnation at the round-off floor: no halving of the residual in
            // three iterations while it is within the loose tolerance, nor a
            // fall of the potential past its rounding (and a 1e-12 of itself).
            // (Measured: a rod of 10,000 vertices with I = 0.01 pushed to 0.9
            // of its length in one step went down a very flat energy for
            // dozens of iterations without halving its residual, and was taken
            // as at rest 5e-4 short of the elastica's sway; 100,000 unit
            // segments, 1.7% short.)
            // The rule without that fall (`unhalved`) still decides where the
            // solve used to: at a saddle (whose escapes it times), and as the
            // way out when the budget ends while the potential still falls.
            let progress = res.potential < lowest - (16.0 * energy_floor).max(1e-12 * res.potential.abs());
            lowest = lowest.min(res.potential);
            if res.max_abs < 0.5 * best {
                best = res.max_abs;
                (stalled, unhalved) = (0, 0);
            } else {
                unhalved += 1;
                stalled = if progress { 0 } else { stalled + 1 };
            }
            let resting = std::mem::take(&mut stuck);
            let at_rest = res.converged || (stalled >= 3 && res.near) || resting;
            // (as the rule was: at rest, or at a saddle at rest)
            let was_at_rest = res.converged || (unhalved >= 3 && res.near) || resting;
            if unhalved >= 3 && res.near && inertia_known && !saddle {
                stable_at_rest = true;
            }
            if stalled >= 3 && res.near && inertia_known && !saddle {
                return Ok(());
            }
            if res.converged && inertia_known && !saddle {
                self.newton_cheap = res.cheap;
                return Ok(());
            }
            report.iterations += 1;
            // A direction of negative curvature, if this iterate's tangent is
            // indefinite and one is found.
            let mut negative_dir: Option<Vec<f64>> = None;
            self.shift_exponent.1 = false;
            // The accurate solve when the constrained tangent is positive
            // definite; else the plain elimination with modified pivots,
            // which also gives directions of negative curvature.
            let chain_negative = self.chain.step(&self.krel, &r, None, fixed, &mut step);
            let chained = chain_negative == Some(0);
            if !chained {
                // (the chain solve's factor, if any, is of an earlier iterate)
                self.chain.forget();
            }
            // Whether the plain elimination's inertia agrees with the chain
            // solve's (on a long curve its round-off can make up negative
            // pivots by the hundred; its directions and steps lead nowhere).
            let mut plain_agrees = true;
            let ok = chained || {
                let ok = self.factor_eliminated(fixed, true).is_ok();
                plain_agrees = ok && chain_negative.is_none_or(|k| k == self.factor.negative);
                // Its direction of negative curvature; away from equilibrium
                // only if it agrees.
                let trusted = was_at_rest || plain_agrees;
                if ok && !self.factor.is_positive_definite() && trusted {
                    negative_dir = self.factor.negative_direction();
                }
                ok
            };
            inertia_known = ok;
            saddle = match chain_negative {
                Some(k) => k > 0,
                None => ok && !self.factor.is_positive_definite(),
            };
            let at_rest = at_rest || (saddle && was_at_rest);
            // Resting at a saddle with many directions down, on a large
            // sub-step: the path passed that many bifurcations (a straight
            // rod pushed far toward its clamp); leaving along one of them
            // wrinkles the rod and Newton crawls through the shapes between
            // (1,000 iterations on 10,000 vertices). A smaller sub-step
            // meets fewer, and the buckled shape it reaches is the next
            // one's start. (Not down to one: leaving a saddle that has just
            // appeared is slow too, the energy being flat to fourth order.)
            let many_ways_down = self.n >= SPLIT_SADDLES_VERTICES && at_rest && chain_negative.unwrap_or(self.factor.negative) >= self.options.split_saddles_from;
            let past_bifurcation = done == 1 && self.split_past_bifurcation;
            if saddle && self.split_saddles.0 && (many_ways_down || past_bifurcation) {
                self.split_saddles.1 = true;
                return Err(SolveError::NotConverged { iterations: report.iterations, residual: res.max_abs });
            }
            // At a saddle whose inertia the plain elimination gets wrong (a
            // long straight rod pushed along its axis, say: it stayed
            // straight, compressed like a spring), the chain solve's own
            // direction of negative curvature (its factor is still that of
            // this iterate's tangent).
            if at_rest && saddle && !plain_agrees {
                if let Some(d) = self.chain.negative_direction(&self.krel) {
                    negative_dir = Some(d);
                }
            }
            if at_rest {
                if let Some(d) = negative_dir.take() {
                    if escapes_at_rest < self.options.max_escapes {
                        escapes_at_rest += 1;
                        if self.escape(q, &d, fixed, f, res.potential) {
                            report.escapes += 1;
                            limit = (limit + self.options.max_iterations).min(budget + 10 * self.options.max_iterations);
                            continue;
                        }
                    }
                }
                // A saddle is kept only where no way down was found: no
                // direction of negative curvature (the chain solve's needs
                // more negative pivots than constraint rows), an escape
                // that finds no lower energy, or `max_escapes` used up (0:
                // never leave a saddle).
                return Ok(());
            }
            // Indefinite away from equilibrium: first try to go down along
            // the negative curvature, which a modified Newton step ignores.
            if let Some(d) = &negative_dir {
                if escapes_here < self.options.max_escapes && self.escape(q, d, fixed, f, res.potential) {
                    escapes_here += 1;
                    report.escapes += 1;
                    inertia_known = false;
                    continue;
                }
            }
            let exact = ok && negative_dir.is_none();
            // Indefinite, as the chain solve's accurate inertia says: its
            // modified step (descent, and accurate on long curves, where the
            // plain factorisation's is not) rather than the plain one's.
            // The shifted step only on long curves: on short ones the plain
            // elimination is accurate (its modified count can still exceed
            // the chain solve's inertia, which made the shifted step fire on
            // curves of 5-60 vertices and end worse there, found by review).
            let indefinite = chain_negative.is_some_and(|k| k > 0);
            let long = self.n >= LONG_CURVE;
            let chained = chained
                || (indefinite && self.chain.step_modified(&self.krel, &r, fixed, &mut step))
                || (indefinite && long && !plain_agrees && self.shifted_chain_step(&r, fixed, &mut step));
            if !ok && !chained {
                // Singular pivots: shift the diagonal until it factors.
                let scale = self.k.max_diag().max(f64::MIN_POSITIVE);
                let mut shift = 1e-8;
                loop {
                    if shift > 1e8 {
                        return Err(SolveError::Singular { vertex: 0 });
                    }
                    let mut shifted = self.k.clone();
                    shifted.shift_diagonal(fixed, shift, 1e-8 * scale);
                    if self.factor.factor_modified(&shifted).is_ok() {
                        break;
                    }
                    shift *= 10.0;
                }
            }
            if !chained {
                for i in 0..n3 {
                    step[i] = -r[i];
                }
                self.factor.solve_in_place(&mut step);
            }
            if exact && !chained {
                // One step of iterative refinement against the tangent itself.
                self.k.mul_vec(&step, &mut work);
                for i in 0..n3 {
                    work[i] = if fixed[i] { 0.0 } else { -r[i] - work[i] };
                }
                self.factor.solve_in_place(&mut work);
                for i in 0..n3 {
                    step[i] += work[i];
                }
            }
            for i in 0..n3 {
                if fixed[i] {
                    step[i] = 0.0;
                }
            }
            if step.iter().any(|v| !v.is_finite()) {
                // The factorisation broke down (overflow): fall back to a
                // scaled steepest descent step.
                let scale = self.k.max_diag().max(f64::MIN_POSITIVE);
                for i in 0..n3 {
                    step[i] = if fixed[i] { 0.0 } else { -r[i] / scale };
                }
            }
            // Cap rotations per iteration so that no relative rotation jumps a turn.
            let max_rot = (0..self.n).map(|v| step[3 * v + 2].abs()).fold(0.0, f64::max);
            let cap = if self.model == ModelKind::Linear { f64::INFINITY } else { 0.5 };
            if max_rot > cap {
                let s = cap / max_rot;
                step.iter_mut().for_each(|v| *v *= s);
            }
            // A step below the resolution of the stored unknowns changes nothing.
            if (0..n3).all(|i| step[i].abs() <= 4.0 * f64::EPSILON * q[i].abs().max(1e-300)) {
                if res.near {
                    if !saddle {
                        return Ok(());
                    }
                    // (at a saddle: the next iteration, from the same point,
                    // leaves it or keeps it as one at rest, even past the
                    // budget)
                    stuck = true;
                    limit = limit.max(done + 1);
                    continue;
                }
                return Err(SolveError::NotConverged { iterations: report.iterations, residual: res.max_abs });
            }
            // Backtracking line search (Armijo) on the potential energy; the
            // full step's assembly is kept for the next iteration.
            let slope: f64 = r.iter().zip(step.iter()).map(|(a, b)| a * b).sum();
            // Energy flat to round-off: within a relative slack; for the full
            // step near convergence, also within the energy's floor (two
            // energies compared, each rounded up to it). (Only there: on
            // shortened steps far from equilibrium the floor let noise-level
            // "decreases" of the residual through, which a reviewer's fuzzing
            // found masking a line search failure that should have cut the
            // sub-step, and the solve converged to a branch 1% higher in
            // energy than the continuous path's.)
            let slack = 1e-13 * (res.potential.abs() + energy.abs()) + 1e-300;
            let full_slack = slack + if res.near { 2.0 * energy_floor } else { 0.0 };
            let mut alpha = 1.0;
            let mut accepted = false;
            for attempt in 0..40 {
                for i in 0..n3 {
                    trial[i] = q[i] + alpha * step[i];
                }
                let full = attempt == 0;
                let e = if full { self.assemble(&trial, true) } else { self.strain_energy_u(&trial) };
                let p = e - trial.iter().zip(f).map(|(a, b)| a * b).sum::<f64>();
                if p.is_finite() && p <= res.potential + 1e-4 * alpha * slope {
                    accepted = true;
                    if full {
                        assembled = Some(e);
                    }
                    break;
                }
                // Energy flat to round-off: judge the step by the residual.
                if p.is_finite() && p <= res.potential + if full { full_slack } else { slack } {
                    let e = if full { e } else { self.assemble(&trial, true) };
                    let rt = self.residual(e, &trial, f, fixed, &mut work);
                    if rt.max_abs < (1.0 - 1e-4 * alpha) * res.max_abs {
                        accepted = true;
                        assembled = Some(e);
                        known = Some(rt);
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !accepted {
                // Round-off floor: accept if already nearly converged.
                let energy = self.assemble(q, true);
                let res = self.residual(energy, q, f, fixed, &mut r);
                if res.near {
                    if !saddle {
                        return Ok(());
                    }
                    assembled = Some(energy);
                    stuck = true;
                    limit = limit.max(done + 1);
                    continue;
                }
                return Err(SolveError::NotConverged { iterations: report.iterations, residual: res.max_abs });
            }
            if let (k, true) = self.shift_exponent {
                self.shift_exponent = (if alpha == 1.0 { (k - 1).max(-8) } else { (k + 1).min(0) }, false);
            }
            q.copy_from_slice(&trial);
        }
        let energy = self.assemble(q, false);
        let res = self.residual(energy, q, f, fixed, &mut r);
        // (still going down from where the solve used to end: as good)
        if stable_at_rest && res.near && inertia_known && !saddle {
            return Ok(());
        }
        Err(SolveError::NotConverged { iterations: report.iterations, residual: res.max_abs })
    }

    /// A Levenberg-Marquardt step from the chain solve
    /// ([`chain::ChainSolve::step_shifted`]): the smallest shift of `10^k`
    /// times the diagonal, `k` from [`Solver::shift_exponent`] up to 0, that
    /// makes the tangent positive definite on the constraints; `false` if
    /// none does. Taken where the chain solve's modified step failed and the
    /// plain elimination is not to be trusted either: on a long rod pulled
    /// so that part of it buckles, the plain steps turned vertices by 1e200
    /// radians (cut to half a radian, they made no progress for dozens of
    /// iterations). The exponent found is where the next such step starts:
    /// one lower after a full step, one higher after a shortened one.
    fn shifted_chain_step(&mut self, r: &[f64], fixed: &[bool], step: &mut [f64]) -> bool {
        let from = self.shift_exponent.0;
        // (a shift whose step does not descend, as its refinement toward the
        // tangent itself can make it, counts as too small)
        let descends = |step: &[f64]| r.iter().zip(step.iter()).map(|(a, b)| a * b).sum::<f64>() < 0.0;
        match (from..=0).find(|&k| self.chain.step_shifted(&self.krel, r, fixed, 10f64.powi(k), step) && descends(step)) {
            Some(k) => {
                self.shift_exponent = (k, true);
                true
            }
            None => false,
        }
    }

    /// Leaves a saddle along the direction of negative curvature `d`; returns
    /// whether the energy went down.
    fn escape(&self, q: &mut [f64], d: &[f64], fixed: &[bool], f: &[f64], potential: f64) -> bool {
        let mut d: Vec<f64> = d.iter().enumerate().map(|(i, v)| if fixed[i] { 0.0 } else { *v }).collect();
        let mut size: f64 = 0.0;
        for v in 0..self.n {
            size = size.max(d[3 * v].hypot(d[3 * v + 1]) / self.mean_segment).max(d[3 * v + 2].abs());
        }
        if size == 0.0 || !size.is_finite() {
            return false;
        }
        d.iter_mut().for_each(|v| *v *= 0.05 / size);
        let mut trial = q.to_vec();
        // Growing steps first; then, as the energy is sure to go down close
        // enough to the saddle along negative curvature, shrinking ones (a
        // direction that bends the rod within its segments, whose length
        // the nonlinear model keeps, stiffens within a hundredth of a
        // segment).
        let taus = (0..12).map(|k| 2f64.powi(k)).chain((1..=24).map(|k| 0.5f64.powi(k)));
        for tau in taus {
            let mut best: Option<(f64, f64)> = None;
            for sign in [1.0, -1.0] {
                for i in 0..q.len() {
                    trial[i] = q[i] + sign * tau * d[i];
                }
                let p = self.potential(&trial, f);
                if p.is_finite() && p < potential && best.is_none_or(|(bp, _)| p < bp - 1e-15 * bp.abs()) {
                    best = Some((p, sign));
                }
            }
            if let Some((_, sign)) = best {
                for i in 0..q.len() {
                    q[i] += sign * tau * d[i];
                }
                return true;
            }
        }
        false
    }

    /// Applies the change of loads from `f0` to `f1`: load control in
    /// adaptive increments, falling back to arc-length continuation.
    fn load_stage(
        &mut self,
        q: &mut Vec<f64>,
        fixed: &[bool],
        f0: &[f64],
        f1: &[f64],
        report: &mut Report,
    ) -> Result<(), SolveError> {
        let mut lambda = 0.0f64;
        let mut dl = 1.0f64;
        while lambda < 1.0 {
            if report.substeps >= self.options.max_substeps {
                return Err(SolveError::Unreached { what: "loads", reached: lambda, iterations: report.iterations });
            }
            if dl < 1e-3 {
                report.arc_length = true;
                return self.arc_length(q, fixed, f0, f1, lambda, report);
            }
            let next = (lambda + dl).min(1.0);
            let mut trial = q.clone();
            report.substeps += 1;
            let fl = interpolate(f0, f1, next);
            let outcome = self.newton(&mut trial, fixed, &fl, report);
            if outcome == Err(SolveError::Cancelled) {
                return Err(SolveError::Cancelled);
            }
            match outcome {
                Ok(()) if self.model == ModelKind::Linear || self.follows_continuously(q, &trial) => {
                    *q = trial;
                    lambda = next;
                    dl *= 2.0;
                }
                _ => dl *= 0.5,
            }
        }
        Ok(())
    }

    /// Crisfield's (1981) cylindrical arc-length method from load factor
    /// `lambda0` to 1, passing limit points; finishes with load control at 1.
    fn arc_length(
        &mut self,
        q: &mut Vec<f64>,
        fixed: &[bool],
        f0: &[f64],
        f1: &[f64],
        lambda0: f64,
        report: &mut Report,
    ) -> Result<(), SolveError> {
        let n3 = q.len();
        let fhat: Vec<f64> = (0..n3).map(|i| if fixed[i] { 0.0 } else { f1[i] - f0[i] }).collect();
        let loads = |l: f64| interpolate(f0, f1, l);
        let mut lambda = lambda0;
        let mut radius = 0.1 * self.mean_segment * (self.n as f64).sqrt();
        let mut prev_dir: Option<Vec<f64>> = None;
        let mut r = vec![0.0; n3];
        for _ in 0..2000 {
            if self.cancelled() {
                return Err(SolveError::Cancelled);
            }
            report.substeps += 1;
            if radius < 1e-9 * self.rest_length {
                break;
            }
            // Predictor.
            let energy = self.assemble(q, true);
            self.residual(energy, q, &loads(lambda), fixed, &mut r);
            if self.factor_eliminated(fixed, false).is_err() {
                radius *= 0.5;
                continue;
            }
            report.iterations += 1;
            let mut uf = fhat.clone();
            self.factor.solve_in_place(&mut uf);
            let norm = uf.iter().map(|v| v * v).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
            let mut sign = 1.0;
            if let Some(p) = &prev_dir {
                if p.iter().zip(&uf).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
                    sign = -1.0;
                }
            }
            let mut dlam = sign * radius / norm;
            let mut du: Vec<f64> = uf.iter().map(|v| dlam * v).collect();
            let mut trial: Vec<f64> = (0..n3).map(|i| q[i] + du[i]).collect();
            let mut ok = false;
            for _ in 0..self.options.max_iterations {
                let lam = lambda + dlam;
                let energy = self.assemble(&trial, true);
                let res = self.residual(energy, &trial, &loads(lam), fixed, &mut r);
                if !res.potential.is_finite() {
                    break;
                }
                if res.converged {
                    ok = true;
                    break;
                }
                if self.factor_eliminated(fixed, false).is_err() {
                    break;
                }
                report.iterations += 1;
                let mut ug: Vec<f64> = r.iter().map(|v| -v).collect();
                self.factor.solve_in_place(&mut ug);
                let mut uf = fhat.clone();
                self.factor.solve_in_place(&mut uf);
                // |du + ug + dl uf|^2 = radius^2
                let a: f64 = uf.iter().map(|v| v * v).sum();
                let w: Vec<f64> = (0..n3).map(|i| du[i] + ug[i]).collect();
                let b: f64 = 2.0 * uf.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>();
                let c: f64 = w.iter().map(|v| v * v).sum::<f64>() - radius * radius;
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 || a == 0.0 {
                    break;
                }
                let roots = [(-b + disc.sqrt()) / (2.0 * a), (-b - disc.sqrt()) / (2.0 * a)];
                // The root whose increment keeps the direction of the current one.
                let pick = roots
                    .iter()
                    .copied()
                    .max_by(|x, y| {
                        let cx: f64 = (0..n3).map(|i| du[i] * (w[i] + x * uf[i])).sum();
                        let cy: f64 = (0..n3).map(|i| du[i] * (w[i] + y * uf[i])).sum();
                        cx.total_cmp(&cy)
                    })
                    .unwrap_or(roots[0]);
                for i in 0..n3 {
                    du[i] = w[i] + pick * uf[i];
                    trial[i] = q[i] + du[i];
                }
                dlam += pick;
            }
            if !ok {
                radius *= 0.5;
                continue;
            }
            let new_lambda = lambda + dlam;
            if new_lambda >= 1.0 {
                // Crossed the target: finish with load control at 1 from the
                // nearer side.
                let mut fin = if (1.0 - lambda).abs() < (new_lambda - 1.0).abs() { q.clone() } else { trial.clone() };
                if self.newton(&mut fin, fixed, f1, report).is_ok() {
                    *q = fin;
                    return Ok(());
                }
                radius *= 0.5;
                continue;
            }
            prev_dir = Some(du.clone());
            *q = trial;
            lambda = new_lambda;
            radius *= 1.5;
        }
        Err(SolveError::Unreached { what: "loads", reached: lambda.clamp(0.0, 1.0), iterations: report.iterations })
    }
}

/// The residual's one pass without branches: `r = grad - f` on free dofs
/// (zero on fixed ones), its largest entry (NaN if any is), the work of the loads `q . f`
/// and the largest excess of `|r|` over the tolerance `tol (|grad| + |f|)`,
/// `gabs` holding the gradient's magnitudes (fixed dofs have none); and
/// whether every load was `+0.0`.
fn residual_pass(helper: &helper::Helper, r: &mut [f64], fixed: &[bool], grad: &[f64], gabs: &[f64], f: &[f64], q: &[f64], tol: f64) -> (f64, f64, f64, bool) {
    let (mut max_abs, mut work, mut excess, mut nan) = (0.0f64, 0.0, f64::NEG_INFINITY, false);
    let unloaded = unloaded(f);
    if unloaded {
        // No loads (a drag, say): the same pass without reading the loads
        // and the unknowns (a third less memory traffic), with the same
        // values: `g - 0.0` is `g`, and the work is `+0.0` for finite
        // unknowns (non-finite ones make the energy non-finite anyway).
        // On two threads where the curve is long: the largest of a set does
        // not depend on the order (NaN never wins, and neither `|r|` nor
        // `|r| - tol |g|` is ever `-0.0`).
        let part = |r: &mut [f64], from: usize| {
            let dofs = from..from + r.len();
            unloaded_pass(r, &fixed[dofs.clone()], &grad[dofs.clone()], &gabs[dofs], tol)
        };
        let (first, second) = helper.halves_mut(r, 3 * PARALLEL_ELEMENTS, part);
        for (a, e, n) in std::iter::once(first).chain(second) {
            max_abs = if a > max_abs { a } else { max_abs };
            excess = if e > excess { e } else { excess };
            nan |= n;
        }
    } else {
        let dofs = r.iter_mut().zip(fixed).zip(grad.iter().zip(gabs)).zip(f.iter().zip(q));
        for (((ri, &fx), (&g, &gabs)), (&fi, &qi)) in dofs {
            work += qi * fi;
            *ri = if fx { 0.0 } else { g - fi };
            let a = ri.abs();
            nan |= a.is_nan();
            max_abs = if a > max_abs { a } else { max_abs };
            let over = a - tol * (gabs + fi.abs());
            excess = if over > excess { over } else { excess };
        }
    }
    // (a NaN entry, which no comparison above lets win: its largest entry is NaN)
    (if nan { f64::NAN } else { max_abs }, work, excess, unloaded)
}

/// The unloaded residual of [`residual_pass`] over its dofs: `r` the
/// gradient, zero where `fixed`; its largest magnitude, largest excess over
/// `tol` times `gabs`, and whether one was NaN. Four lanes of maxima, so
/// that their comparisons overlap.
fn unloaded_pass(r: &mut [f64], fixed: &[bool], grad: &[f64], gabs: &[f64], tol: f64) -> (f64, f64, bool) {
    let (mut max_abs, mut excess, mut nan) = (0.0f64, f64::NEG_INFINITY, false);
    let (mut lane_abs, mut lane_excess, mut lane_nan) = ([0.0f64; 4], [f64::NEG_INFINITY; 4], [false; 4]);
    let quads = r.len() / 4 * 4;
    let (gq, aq) = (&grad[..quads], &gabs[..quads]);
    for ((rs, fx), (gs, ga)) in r[..quads].chunks_exact_mut(4).zip(fixed[..quads].chunks_exact(4)).zip(gq.chunks_exact(4).zip(aq.chunks_exact(4))) {
        for k in 0..4 {
            rs[k] = if fx[k] { 0.0 } else { gs[k] };
            let a = rs[k].abs();
            lane_nan[k] |= a.is_nan();
            lane_abs[k] = if a > lane_abs[k] { a } else { lane_abs[k] };
            let over = a - tol * ga[k];
            lane_excess[k] = if over > lane_excess[k] { over } else { lane_excess[k] };
        }
    }
    for i in quads..r.len() {
        r[i] = if fixed[i] { 0.0 } else { grad[i] };
        let a = r[i].abs();
        nan |= a.is_nan();
        max_abs = if a > max_abs { a } else { max_abs };
        let over = a - tol * gabs[i];
        excess = if over > excess { over } else { excess };
    }
    for k in 0..4 {
        max_abs = if lane_abs[k] > max_abs { lane_abs[k] } else { max_abs };
        excess = if lane_excess[k] > excess { lane_excess[k] } else { excess };
        nan |= lane_nan[k];
    }
    (max_abs, excess, nan)
}

/// Whether every load of `f` is `+0.0`.
fn unloaded(f: &[f64]) -> bool {
    f.iter().all(|fi| fi.to_bits() == 0)
}

/// The loads `f0 + l (f1 - f0)` at load factor `l`.
fn interpolate(f0: &[f64], f1: &[f64], l: f64) -> Vec<f64> {
    f0.iter().zip(f1).map(|(a, b)| a + l * (b - a)).collect()
}

/// Vertices from which Newton takes a shifted chain step where the modified
/// one fails and the plain elimination disagrees ([`Solver::shifted_chain_step`]):
/// on the fine rod's pull, the plain steps failed from about 1,000 vertices
/// (1,001: 99 iterations and 3 sub-steps against 16 and 1; 501: 36 against 31).
const LONG_CURVE: usize = 1000;

/// The smallest shift a solve's first shifted step tries: `10^-6` times the
/// diagonal.
const SHIFT_EXPONENT_START: i32 = -6;

/// Sub-steps larger than this fraction of the largest one (and than twice
/// the smallest, [`smallest_substep`]) are halved where they end at a
/// saddle with [`SolverOptions::split_saddles_from`] or more directions of
/// negative curvature, or past a bifurcation (see
/// [`Solver::newton_in`], [`Solver::substep`]).
const SPLIT_SADDLES_ABOVE: f64 = 1e-4;

/// Directions of negative curvature from which a saddle at rest splits its
/// sub-step, by default. Measured on a clamped rod pushed toward its clamp by 2, 10 and
/// 30% of its length in one step (Newton iterations with 2 / 8 / none):
/// 50 vertices 171 / 20 / 20, 1,000 vertices 148 / 125 / 240, 3,000
/// vertices 211 / 199 / 768, 10,000 vertices 522 / 522 / 1,022 at 10%; at
/// 2% and 30%, 1,000 and 3,000 vertices 1.6-3.4 times fewer, 200 vertices
/// 10% more.
pub const SPLIT_SADDLES_FROM: usize = 8;

/// Curves from which sub-steps are split at saddles at rest with many
/// directions down (every curve's are split past bifurcations, see
/// [`Solver::substep`]). A reviewer's fuzzing
/// (1,100 scenes; the split fired on straight rods pushed along their axis
/// only, and every result was the same shape): on 50-400 vertices it cost
/// up to 1.9 times the Newton iterations (mostly pinned-pinned rods pushed
/// 16-30%, median 1.0); on 500-5,000 vertices the medians were 0.36-0.94
/// times (the worst 1.68, pinned-pinned; clamped ones down to 0.18).
const SPLIT_SADDLES_VERTICES: usize = 500;

/// The smallest sub-step (a fraction of the prescribed motion) tried before
/// the motion is given up, on a curve whose `EI / (EA L^2)` is `slender`:
/// 1e-6 down to the benchmark's rod of 1,000 unit segments with the default
/// material (`EI / EA` = 1/3), then less in proportion, as the strain at
/// which a straight rod first buckles (`c^2 EI / (EA L^2)`, `c` from its
/// ends: pi pinned-pinned, 4.49 clamped-pinned), and never below 1e-12.
/// A straight rod pushed toward its clamp in one step meets saddles: past
/// the saddle splits (down to [`SPLIT_SADDLES_ABOVE`]) its sub-steps are
/// halved until one leaves the straight shape. At 30,000 unit segments
/// pushed 10% (a buckling strain of 7.5e-9) none did above 1e-6, each
/// failing in 6-25 iterations, and the solve failed; the next halving,
/// 9.5e-7 (a strain of 13 buckling strains), left in 49 iterations (1,200
/// in all, the same shape as 10,000 and 20,000 vertices reach), and 50,000
/// converge too (1,722). The floor there, 1.1e-9, is the old ratio at 1,000
/// vertices carried over, not a measured need. A motion that converged
/// before this floor was lowered is solved as it was: it only lets halving
/// go on where it used to give up (each attempt within the Newton budget,
/// the sub-steps within `max_substeps`; Esc or play's `--timeout` cancel).
/// Splits at saddles and past bifurcations stop at twice this size, so that
/// they never end a motion a sub-step could still follow (a reviewer's
/// 41-vertex rod moved 20 lengths sideways while squeezed 20%: its
/// largest sub-step is a hundredth of the motion, and splits past the
/// buckling halved it below this floor, where the motion was given up).
fn smallest_substep(slender: f64) -> f64 {
    let reference = 1.0 / 3.0 / (999.0f64 * 999.0);
    (1e-6 * (slender / reference).min(1.0)).max(1e-12)
}

/// Sub-steps one stage of a prescribed motion splits at saddles at most
/// (from the largest sub-step down to [`SPLIT_SADDLES_ABOVE`] takes 14).
const MAX_SADDLE_SPLITS: usize = 64;

/// A chord shorter than this fraction of its rest length is a collapsed
/// segment, and a solve that ends with one and a residual above
/// [`COLLAPSED_RESIDUAL`] fails (see [`SolveError::Collapsed`]): a strain
/// of -0.9999, while the round-off floors there are at most 1e8 times their
/// rest size.
const COLLAPSED_CHORD: f64 = 1e-4;

/// A residual within this fraction of the force scale outright (no
/// round-off floor) is an equilibrium even with a collapsed chord.
const COLLAPSED_RESIDUAL: f64 = 1e-8;

/// Curves with at least this many open elements are assembled on two threads.
const PARALLEL_ELEMENTS: usize = 4096;

/// The assembly writes the elements' round-off floor rows where the
/// residuals ask for the floors of more than one vertex in this many
/// (see [`FloorCache::demand`]).
const FLOOR_ROWS_DEMAND: usize = 25;

/// What an assembly run reads.
struct RunContext<'a> {
    model: ModelKind,
    q: &'a [f64],
    hessian: bool,
    /// The assembly's number, if it writes the elements' round-off floor
    /// rows (see [`FloorCache`]).
    assembly: Option<u64>,
}

/// What an assembly run adds to the vertex just past its slices.
struct RunPartial {
    energy: f64,
    /// [`Solver::energy_floor`]'s sum over the run, before its `eps` factor.
    energy_floor: f64,
    chain_last: f64,
    grad_last: [f64; 3],
    gabs_last: [f64; 3],
}

/// Assembles the elements `first + e` joining vertices `(first + e, first +
/// e + 1)` into slices (chain tangent blocks and links, gradient and its
/// magnitudes) that start at vertex `first`; contributions to the vertex
/// just past the slices are returned apart.
#[allow(clippy::too_many_arguments)]
fn assemble_run(
    ctx: &RunContext<'_>,
    elements: &[ElementRest],
    rest_local: &[[f64; 6]],
    first: usize,
    cdiag: &mut [chain::Sym3],
    link: &mut [nalgebra::Vector3<f64>],
    grad: &mut [f64],
    gabs: &mut [f64],
    (rows, stamp): (&mut [[f64; 4]], &mut [u64]),
) -> RunPartial {
    let mut w = RunWriter {
        hessian: ctx.hessian,
        cdiag,
        link,
        grad,
        gabs,
        floors: ctx.assembly.map(|assembly| FloorRows { assembly, rows, stamp }),
        carry: 0.0,
        carry_grad: [0.0; 3],
        carry_gabs: [0.0; 3],
        out: RunPartial { energy: 0.0, energy_floor: 0.0, chain_last: 0.0, grad_last: [0.0; 3], gabs_last: [0.0; 3] },
    };
    // The co-rotational models' elements four at a time, side by side (the
    // same bits as one by one, see [`element::Lanes`]), the rest one by one.
    let lanes = if ctx.model == ModelKind::Linear { 0 } else { elements.len() / 4 * 4 };
    let nonlinear = ctx.model == ModelKind::Nonlinear;
    for la in (0..lanes).step_by(4) {
        // (the five vertices' displacements and four elements' data, as
        // slices of known lengths: no bounds checks below)
        let u = &ctx.q[3 * (first + la)..3 * (first + la) + 15];
        let (es, q0s) = (&elements[la..la + 4], &rest_local[la..la + 4]);
        let lq = [local_q(&q0s[0], u, 0, 1), local_q(&q0s[1], u, 1, 2), local_q(&q0s[2], u, 2, 3), local_q(&q0s[3], u, 3, 4)];
        let core = [element::core_of(&lq[0]), element::core_of(&lq[1]), element::core_of(&lq[2]), element::core_of(&lq[3])];
        let ev = element::evaluate_core4(nonlinear, [&es[0], &es[1], &es[2], &es[3]], &core);
        if let Some(f) = &mut w.floors {
            f.rows[la..la + 4].copy_from_slice(&floor_rows4(&lq, u, &ev.hess));
            f.stamp[la..la + 4].fill(f.assembly);
        }
        let ev = ev.arrays();
        for (k, lq) in lq.iter().enumerate() {
            w.add(la + k, lq, &Lane(&ev, k));
        }
    }
    for la in lanes..elements.len() {
        let lq = local_q(&rest_local[la], ctx.q, first + la, first + la + 1);
        let ev = evaluate_local(ctx.model, &elements[la], &rest_local[la], &lq);
        if let Some(f) = &mut w.floors {
            f.rows[la] = floor_row(&lq, ctx.q, first + la, first + la + 1, &ev);
            f.stamp[la] = f.assembly;
        }
        w.add(la, &lq, &ev);
    }
    // A vertex past the run's last element within its slices (the last
    // vertex of an open curve, or of a closed one before its closing
    // element) has no element of its own here: only the carried entries.
    let past = elements.len();
    if past < w.cdiag.len() {
        for k in 0..3 {
            w.grad[3 * past + k] = w.carry_grad[k];
            w.gabs[3 * past + k] = w.carry_gabs[k];
        }
        if ctx.hessian {
            for b in &mut w.cdiag[past..] {
                *b = chain::Sym3::zeros();
            }
            w.cdiag[past][(0, 0)] = w.carry;
            let from = past.min(w.link.len());
            for l in &mut w.link[from..] {
                *l = nalgebra::Vector3::zeros();
            }
        }
    }
    w.out
}

/// What an assembly run writes, and what each element leaves for the next
/// vertex: the rotation entry of its block, its gradient and magnitudes.
struct RunWriter<'s> {
    hessian: bool,
    cdiag: &'s mut [chain::Sym3],
    link: &'s mut [nalgebra::Vector3<f64>],
    grad: &'s mut [f64],
    gabs: &'s mut [f64],
    floors: Option<FloorRows<'s>>,
    carry: f64,
    carry_grad: [f64; 3],
    carry_gabs: [f64; 3],
    out: RunPartial,
}

/// The run's slices of [`FloorCache`]'s rows and stamps, written by the
/// assembly numbered `assembly`.
struct FloorRows<'s> {
    assembly: u64,
    rows: &'s mut [[f64; 4]],
    stamp: &'s mut [u64],
}

impl RunWriter<'_> {
    /// Adds the run's element `la`, its unknowns `lq` and evaluation `ev`.
    #[inline(always)]
    fn add(&mut self, la: usize, lq: &[f64; 6], ev: &impl Evaluated) {
        let out = &mut self.out;
        out.energy += ev.energy();
        out.energy_floor += evaluation_floor(lq, ev);
        let lb = la + 1;
        let inside = lb < self.cdiag.len();
        let ga: [f64; 3] = std::array::from_fn(|k| ev.grad_at(k));
        let gb: [f64; 3] = std::array::from_fn(|k| ev.grad_at(3 + k));
        // (written as the tangent's blocks are: what the element before
        // left, carried, plus this element's part)
        for k in 0..3 {
            self.grad[3 * la + k] = self.carry_grad[k] + ga[k];
            self.gabs[3 * la + k] = self.carry_gabs[k] + ga[k].abs();
        }
        if inside {
            for k in 0..3 {
                self.carry_grad[k] = 0.0 + gb[k];
                self.carry_gabs[k] = 0.0 + gb[k].abs();
            }
        } else {
            for k in 0..3 {
                out.grad_last[k] += gb[k];
                out.gabs_last[k] += gb[k].abs();
            }
        }
        if self.hessian {
            // Written, not added: the block of `la` is element la's part
            // plus, in its rotation entry, the part of the element before
            // (carried), each a sum from zero as an accumulation into a
            // cleared tangent makes it.
            let h = |r: usize, c: usize| ev.hess(r, c);
            let mut block = chain::Sym3::upper(&nalgebra::Matrix3::from_fn(|i, j| 0.0 + h(i, j)));
            block[(0, 0)] = self.carry + h(0, 0);
            self.cdiag[la] = block;
            if la < self.link.len() {
                self.link[la] = nalgebra::Vector3::new(0.0 + h(3, 0), 0.0 + h(3, 1), 0.0 + h(3, 2));
            }
            if inside {
                self.carry = 0.0 + h(3, 3);
            } else {
                out.chain_last += h(3, 3);
            }
        }
    }
}

/// The unknowns of the element joining `a` and `b` at displacements `u`, in
/// the element's own origin: `(0, 0, theta_a, chord_x, chord_y, theta_b)`
/// from its rest ones `q0`. Elements see only chords, so the resolution of
/// a chord is that of the displacements, not of the absolute positions
/// (which, on a curve 100,000 segments long, would round every chord at
/// 1e-11 and fill the residual and tangent with spurious axial forces).
#[inline(always)]
fn local_q(q0: &[f64; 6], u: &[f64], a: usize, b: usize) -> [f64; 6] {
    [
        0.0,
        0.0,
        q0[2] + u[3 * a + 2],
        q0[3] + (u[3 * b] - u[3 * a]),
        q0[4] + (u[3 * b + 1] - u[3 * a + 1]),
        q0[5] + u[3 * b + 2],
    ]
}

/// How far rounding can move one element's computed energy, over `eps`: its
/// inputs' rounding (`eps` times their magnitude: the chord's components,
/// and each relative rotation `theta - alpha`, the chord's turn `alpha`
/// from its rest angle being in `(-pi, pi]`, so up to `|theta| + pi`) times
/// the energy's derivative in them, plus the
/// energy's own. (A bound, not an estimate. Measured on the benchmark's
/// cantilever of 1,000 unit segments dragged 6 sideways: rounding moves its
/// energy of 6e-7 by 4e-19, and the line search's differences of two such
/// energies by up to 1.3e-18, where a relative slack of 1e-13 allows 1.3e-19;
/// this floor is 9e-17.)
#[inline(always)]
fn evaluation_floor(lq: &[f64; 6], ev: &impl Evaluated) -> f64 {
    let turn = std::f64::consts::PI;
    let g = |c: usize| ev.grad(c).abs();
    g(0) * (lq[2].abs() + turn) + g(1) * lq[3].abs() + g(2) * lq[4].abs() + g(3) * (lq[5].abs() + turn) + ev.energy().abs()
}

/// The element's part of the round-off floors of its vertices' dofs (see
/// [`Solver::round_off_floor`]): for each row `r` of its core Hessian,
/// `sum_c |H_rc| m_c`, where a rotation is read at its magnitude and a
/// chord component at the chord's plus both ends' displacements (the
/// magnitudes a chord `c0 + (u_b - u_a)` rounds at: the dofs' own
/// magnitudes as seen from either end, summed over both ends).
#[inline(always)]
fn floor_row(lq: &[f64; 6], u: &[f64], a: usize, b: usize, ev: &impl Evaluated) -> [f64; 4] {
    let m = [lq[2].abs(), lq[3].abs() + u[3 * a].abs() + u[3 * b].abs(), lq[4].abs() + u[3 * a + 1].abs() + u[3 * b + 1].abs(), lq[5].abs()];
    let h = |r: usize, c: usize| ev.hess(r, c).abs();
    let row = |r: usize| h(r, 0) * m[0] + h(r, 1) * m[1] + h(r, 2) * m[2] + h(r, 3) * m[3];
    [row(0), row(1), row(2), row(3)]
}

/// [`floor_row`] of four elements joining consecutive vertices, evaluated
/// side by side: `u` holds their five vertices' displacements, `hess` their
/// core Hessians (element `k`'s in lane `k`). The same operations in the
/// same order, lane by lane: the same bits.
#[inline(always)]
fn floor_rows4(lq: &[[f64; 6]; 4], u: &[f64], hess: &[[f64x4; 4]; 4]) -> [[f64; 4]; 4] {
    #[inline(always)]
    fn lanes(m: impl Fn(usize) -> f64) -> f64x4 {
        f64x4::from([m(0), m(1), m(2), m(3)])
    }
    let m = [
        lanes(|k| lq[k][2].abs()),
        lanes(|k| lq[k][3].abs() + u[3 * k].abs() + u[3 * k + 3].abs()),
        lanes(|k| lq[k][4].abs() + u[3 * k + 1].abs() + u[3 * k + 4].abs()),
        lanes(|k| lq[k][5].abs()),
    ];
    let row = |r: usize| (hess[r][0].abs() * m[0] + hess[r][1].abs() * m[1] + hess[r][2].abs() * m[2] + hess[r][3].abs() * m[3]).to_array();
    let rows = [row(0), row(1), row(2), row(3)];
    let element = |k: usize| [rows[0][k], rows[1][k], rows[2][k], rows[3][k]];
    [element(0), element(1), element(2), element(3)]
}

/// Energy, gradient and core Hessian of the element joining `a` and `b` at
/// displacements `u` (its rest unknowns `q0`, see [`local_q`]).
#[inline(always)]
fn evaluate_at(model: ModelKind, e: &ElementRest, q0: &[f64; 6], u: &[f64], a: usize, b: usize) -> element::CoreEvaluation {
    evaluate_local(model, e, q0, &local_q(q0, u, a, b))
}

/// [`evaluate_at`] from the element's unknowns `lq` already taken (see
/// [`local_q`]), for an assembly that also reads them.
#[inline(always)]
fn evaluate_local(model: ModelKind, e: &ElementRest, q0: &[f64; 6], lq: &[f64; 6]) -> element::CoreEvaluation {
    element::evaluate_core(model, e, &element::core_of(lq), &element::core_of(q0))
}

/// Whether two vectors hold the same bits (a cache test: one pass that
/// vectorises, unlike `==` on floats).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u64, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits())) == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Dof, Point};

    /// A small deterministic generator of numbers in `[-1, 1)`.
    fn noise(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The energy's round-off floor bounds how far rounding moves the
    /// computed strain energy. Reference: the energy's second-order Taylor
    /// model from the exact gradient and tangent, along a displacement `t d`
    /// so small that its cubic terms are far below rounding, from an
    /// equilibrium of a long cantilever dragged sideways (and of a ring
    /// pulled out): the energy less the model stays within twice the floor
    /// (the line search's slack), while on the cantilever it is above the
    /// relative slack the line search had alone (with which 5 of 30 such
    /// drag steps stalled at the round-off floor). The floor is a bound, not
    /// an estimate: measured, it is 240 times the cantilever's rounding and
    /// 27,000 times the ring's.
    #[test]
    fn the_energy_floor_bounds_the_rounding_of_the_energy() {
        for closed in [false, true] {
            let n = 1000;
            let (curve, mut cons, v) = crate::bench::case(n, closed);
            let mut solver = Solver::new(&curve, &crate::model::Material::default(), ModelKind::Nonlinear).unwrap();
            let mut state = State::rest(&curve);
            for _ in 0..12 {
                crate::bench::drag_step(&mut cons, &state, v, closed);
                state = solver.solve(Step { from: &state, from_loads: &[], constraints: &cons, loads: &[] }).unwrap().state;
            }
            let u = solver.displacements(state.as_slice());
            let e0 = solver.assemble(&u, true);
            let (floor, g) = (solver.energy_floor, solver.grad.clone());
            solver.absolute_tangent();
            // a smooth displacement with some noise on every dof, 3e-9 at most
            let mut rnd = noise(5);
            let d: Vec<f64> = (0..3 * n)
                .map(|i| {
                    let s = (i / 3) as f64 / n as f64;
                    let smooth = [-1e-12 * s, 3e-9 * s * s, 6e-12 * s][i % 3];
                    smooth + 1e-12 * rnd()
                })
                .collect();
            let mut kd = vec![0.0; 3 * n];
            solver.k.mul_vec(&d, &mut kd);
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let (gd, dkd) = (dot(&g, &d), dot(&d, &kd));
            let mut worst = 0.0f64;
            for j in 0..=64 {
                let t = j as f64 / 64.0;
                let ut: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                let off = solver.strain_energy_u(&ut) - (e0 + t * gd + 0.5 * t * t * dkd);
                worst = worst.max(off.abs());
            }
            assert!(worst <= 2.0 * floor, "closed={closed}: rounding {worst:e} past twice the floor {floor:e}");
            // (the relative slack: 1e-13 of the two energies compared; the
            // ring's rounding is within it, the cantilever's is not)
            if !closed {
                assert!(worst > 2e-13 * e0.abs(), "rounding {worst:e} within the relative slack of energy {e0:e}");
            }
        }
    }

    /// The residual pass without loads (four lanes, no loads read) against
    /// the pass with them, given the same all-zero loads: the same residual,
    /// largest entry, work and excess, bit for bit, on every length up to 13
    /// and long ones (the longest in halves on two threads), with fixed dofs
    /// and NaN, infinite and zero gradients on every lane.
    #[test]
    fn the_unloaded_residual_pass_matches_the_loaded_one_bit_for_bit() {
        let mut rnd = noise(11);
        let helper = helper::Helper::default();
        // (the last lengths in two halves on two threads, the halves' ends
        // in and past the lanes of four)
        for len in (0..14).chain([1001, 3 * PARALLEL_ELEMENTS, 3 * PARALLEL_ELEMENTS + 7]) {
            for special in [None, Some(f64::NAN), Some(f64::INFINITY), Some(-0.0), Some(1e3)] {
                let at = (rnd().abs() * len as f64) as usize;
                let mut grad: Vec<f64> = (0..len).map(|_| rnd() * 10f64.powi((rnd() * 6.0) as i32)).collect();
                if let (Some(v), true) = (special, at < len) {
                    grad[at] = v;
                }
                let gabs: Vec<f64> = grad.iter().map(|g| g.abs() * (1.0 + rnd().abs())).collect();
                let fixed: Vec<bool> = (0..len).map(|_| rnd() > 0.6).collect();
                let q: Vec<f64> = (0..len).map(|_| rnd()).collect();
                let zero = vec![0.0; len];
                let (mut r, mut r_ref) = (vec![7.0; len], vec![7.0; len]);
                let got = residual_pass(&helper, &mut r, &fixed, &grad, &gabs, &zero, &q, 1e-3);
                assert!(got.3, "zero loads are no loads");
                // the loaded pass, made to run on the same zero loads
                let (mut max_abs, mut work, mut excess, mut nan) = (0.0f64, 0.0, f64::NEG_INFINITY, false);
                for i in 0..len {
                    work += q[i] * zero[i];
                    r_ref[i] = if fixed[i] { 0.0 } else { grad[i] - zero[i] };
                    let a = r_ref[i].abs();
                    nan |= a.is_nan();
                    max_abs = if a > max_abs { a } else { max_abs };
                    let over = a - 1e-3 * (gabs[i] + zero[i].abs());
                    excess = if over > excess { over } else { excess };
                }
                if nan {
                    max_abs = f64::NAN;
                }
                // a NaN force on a free dof makes the largest entry NaN (no
                // comparison lets it win: a state with coincident vertices
                // was reported converged at a residual of 0)
                let free_nan = special.is_some_and(f64::is_nan) && at < len && !fixed[at];
                assert_eq!(got.0.is_nan(), free_nan, "length {len}, {special:?} at {at}");
                let (mut lr, zeros) = (vec![7.0; len], vec![-0.0; len]);
                let loaded = residual_pass(&helper, &mut lr, &fixed, &grad, &gabs, &zeros, &q, 1e-3);
                assert!((!loaded.3 || len == 0) && loaded.0.is_nan() == free_nan, "the loaded pass, length {len}, {special:?} at {at}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&r), bits(&r_ref), "residual, length {len}, {special:?} at {at}");
                assert_eq!([got.0, got.1, got.2].map(f64::to_bits), [max_abs, work, excess].map(f64::to_bits), "length {len}, {special:?} at {at}");
            }
        }
    }

    /// A sequence of solves with the remembered residual taken and without:
    /// the same equilibria and reports, bit for bit. The sequence changes
    /// what the memo is keyed on between solves: drags without loads, a load
    /// put on and taken off, a pin added and released (the mask), forces
    /// queried at another configuration, and a solve that fails (its last
    /// iterate is not the state the next solve starts from), on an open and
    /// a closed curve.
    #[test]
    fn the_remembered_residual_changes_no_solve() {
        for closed in [false, true] {
            let n = 40;
            let pts: Vec<Point> = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    if closed { Point::new(6.0 * a.cos(), 6.0 * a.sin()) } else { Point::new(i as f64, 0.1 * (i as f64 * 0.3).sin()) }
                })
                .collect();
            let curve = Curve::new(pts, closed).unwrap();
            let run = |reuse: bool| -> Vec<(Vec<u64>, usize, u64, u64)> {
                let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
                solver.reuse_residual = reuse;
                let mut cons = Constraints::new();
                let p0 = curve.points()[0];
                cons.set(0, Dof::X, p0.x);
                cons.set(0, Dof::Y, p0.y);
                cons.set(0, Dof::Theta, 0.0);
                let v = if closed { n / 2 } else { n - 1 };
                let mut state = State::rest(&curve);
                let mut out = Vec::new();
                let load = [Load { vertex: n / 3, force: nalgebra::Vector2::new(0.0, -0.02), moment: 0.01 }];
                for k in 0..14 {
                    let p = state.point(v);
                    cons.set(v, Dof::X, p.x + 0.3);
                    cons.set(v, Dof::Y, p.y + 0.4);
                    match k {
                        4 => cons.set(n / 4, Dof::Y, state.point(n / 4).y),
                        7 => {
                            cons.remove(n / 4, Dof::Y);
                        }
                        9 => {
                            let q: Vec<f64> = state.as_slice().iter().map(|x| 1.01 * x).collect();
                            let _ = solver.internal_forces(&q);
                        }
                        _ => {}
                    }
                    let loads: &[Load] = if (5..8).contains(&k) { &load } else { &[] };
                    let from_loads: &[Load] = if [6, 7, 8, 10].contains(&k) { &load } else { &[] };
                    // (one sub-step of two iterations for a long pull: it fails)
                    let defaults = SolverOptions::default();
                    (solver.options.max_iterations, solver.options.max_substeps) = if k == 11 { (2, 1) } else { (defaults.max_iterations, defaults.max_substeps) };
                    if k == 11 {
                        cons.set(v, Dof::X, state.point(v).x + 12.0);
                    }
                    match solver.solve(Step { from: &state, from_loads, constraints: &cons, loads }) {
                        Ok(eq) => {
                            out.push((eq.state.as_slice().iter().map(|x| x.to_bits()).collect(), eq.report.iterations, eq.report.residual.to_bits(), eq.report.energy.to_bits()));
                            state = eq.state;
                        }
                        Err(_) => out.push((Vec::new(), k, 0, 0)),
                    }
                }
                out
            };
            let (with, without) = (run(true), run(false));
            assert!(without.iter().any(|o| o.0.is_empty()), "closed {closed}: the sequence must have a failing solve");
            for (k, (a, b)) in with.iter().zip(&without).enumerate() {
                assert_eq!(a, b, "closed {closed}: solve {k} differs with the remembered residual");
            }
        }
    }

    /// The largest change of any element's relative rotations between two
    /// displacement states, from the modes themselves (the definition the
    /// continuity check's cheap bound stands in for).
    fn largest_mode_change(s: &Solver, a: &[f64], b: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for ((e, &(i, j)), q0) in s.elements.iter().zip(&s.pairs).zip(&s.rest_local) {
            let ma = element::modes(s.model, e, &local_q(q0, a, i, j), q0);
            let mb = element::modes(s.model, e, &local_q(q0, b, i, j), q0);
            worst = worst.max((ma.r2 - mb.r2).abs()).max((ma.r3 - mb.r3).abs());
        }
        worst
    }

    /// The continuity check against the modes' changes, on curves (open,
    /// closed, with corners) moved from near rest by motions from tiny to
    /// several radians: the same verdict every time, both verdicts seen.
    #[test]
    fn the_continuity_check_agrees_with_the_modes_changes() {
        let mut rnd = noise(7);
        let (mut pass, mut fail) = (0, 0);
        for case in 0..400 {
            let n = 3 + case % 9;
            let closed = case % 3 == 0;
            let points: Vec<Point> = (0..n)
                .map(|k| {
                    let t = k as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 2.0 + 0.6 * rnd();
                    if closed { Point::new(r * t.cos(), r * t.sin()) } else { Point::new(k as f64, 0.5 * rnd()) }
                })
                .collect();
            let curve = Curve::new(points, closed).unwrap();
            let model = [ModelKind::Nonlinear, ModelKind::Corotational, ModelKind::Linear][case % 3];
            let s = Solver::new(&curve, &Material::default(), model).unwrap();
            // near rest: every relative rotation well inside (-1, 1)
            let a: Vec<f64> = (0..3 * n).map(|_| 0.05 * rnd()).collect();
            let size = 10f64.powf(-2.0 + 2.5 * (rnd() + 1.0) / 2.0);
            // (every dof, or positions only: chords swung with no vertex turned)
            let rotations = if case % 2 == 0 { 1.0 } else { 0.0 };
            let b: Vec<f64> = a.iter().enumerate().map(|(i, v)| v + size * rnd() * if i % 3 == 2 { rotations } else { 1.0 }).collect();
            let reference = largest_mode_change(&s, &a, &b) <= 1.5;
            assert_eq!(s.follows_continuously(&a, &b), reference, "case {case}: size {size}");
            if reference { pass += 1 } else { fail += 1 }
        }
        assert!(pass > 50 && fail > 50, "{pass} continuous, {fail} jumps");
    }

    /// On a curve long enough for two threads, the continuity check and the
    /// predictor's chord turns split their elements in halves: a jump in
    /// either half, or at the element where they meet, is seen, and the
    /// turns are each element's as computed alone (the four-lane grouping
    /// of a curve of one element less than a multiple of four included).
    #[test]
    fn long_curves_check_and_turn_their_elements_in_halves_as_alone() {
        let mut rnd = noise(13);
        for (n, closed) in [(2 * PARALLEL_ELEMENTS + 3, false), (2 * PARALLEL_ELEMENTS + 2, true)] {
            let points: Vec<Point> = (0..n).map(|k| Point::new(k as f64, 0.1 * rnd())).collect();
            let curve = Curve::new(points, closed).unwrap();
            let s = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
            let elements = s.pairs.len();
            let a: Vec<f64> = (0..3 * n).map(|_| 0.01 * rnd()).collect();
            assert!(s.follows_continuously(&a, &a));
            let mid = elements / 8 * 4;
            for e in [3, mid - 1, mid, elements - 1] {
                let mut b = a.clone();
                // (element e's end vertex turned by 2.5 radians alone)
                let (_, j) = s.pairs[e];
                b[3 * j + 2] += 2.5;
                assert!(largest_mode_change(&s, &a, &b) > 1.5);
                assert!(!s.follows_continuously(&a, &b), "a jump at element {e} of {elements}");
            }
            // the predictor's turns, against each element's alone
            // (displacements, as the solver's unknowns)
            let q = a.clone();
            let trial: Vec<f64> = q.iter().map(|v| v + 0.3 * rnd()).collect();
            let fixed = vec![false; 3 * n];
            let mut turned = trial.clone();
            let mut acc = vec![0.0; 3 * n];
            s.turn_with_chords(&q, &mut turned, &fixed, &mut acc);
            for e in 0..elements {
                let ((i, j), q0) = (s.pairs[e], &s.rest_local[e]);
                let chord = |u: &[f64]| (q0[3] + (u[3 * j] - u[3 * i]), q0[4] + (u[3 * j + 1] - u[3 * i + 1]));
                let ((cx, cy), (nx, ny)) = (chord(&q), chord(&trial));
                let lanes = |v: f64| wide::f64x4::from([v, 0.0, 0.0, 0.0]);
                let t = lanes(cx * ny - cy * nx).atan2(lanes(cx * nx + cy * ny)).to_array()[0];
                let (dx, dy) = (nx - cx, ny - cy);
                let alone = t - (cx * dy - cy * dx) / (cx * cx + cy * cy);
                assert_eq!(acc[e].to_bits(), alone.to_bits(), "element {e} of {elements}");
            }
        }
    }

    /// A motion whose cheap bound is 0.5 to within rounding while its
    /// relative rotation crosses the wrap at pi (found by a reviewer): the
    /// squared bound alone said the sub-step follows; the bound as computed
    /// before (and the modes) say it jumps.
    #[test]
    fn the_continuity_check_keeps_its_verdict_at_the_bounds_threshold() {
        let curve = Curve::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)], false).unwrap();
        let s = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        let a = [0.0, 0.0, 2.878542210342797, -0.07809167694070662, -0.19295073981672528, 0.0];
        let b = [0.0, 0.0, 2.878542210342797, -0.12037945813445317, -0.3367679415413257, 0.0];
        assert!(largest_mode_change(&s, &a, &b) > 1.5);
        assert!(!s.follows_continuously(&a, &b));
    }

    /// The round-off floors summed from the elements' kept rows are those
    /// of the latest assembly's configuration: equal, to rounding, to the
    /// floors of the elements evaluated again there (their full 6x6
    /// Hessians and the dofs' magnitudes from the absolute positions), on
    /// open and closed curves (the closing element's vertices), at every
    /// vertex in either order (the rows made for one vertex serve the
    /// next), after each of several assemblies (none kept from the one
    /// before).
    #[test]
    fn cached_round_off_floors_follow_the_assembly() {
        let mut rnd = noise(11);
        for closed in [false, true] {
            let points: Vec<Point> = (0..12).map(|k| Point::new(k as f64, 0.3 * rnd() + if closed { (k as f64 - 5.5).powi(2) } else { 0.0 })).collect();
            let curve = Curve::new(points, closed).unwrap();
            let mut s = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
            for turn in 0..4 {
                let u: Vec<f64> = (0..36).map(|_| 0.2 * rnd()).collect();
                s.assemble(&u, true);
                let order: Vec<usize> = if turn % 2 == 0 { (0..12).collect() } else { (0..12).rev().collect() };
                for v in order {
                    let (cached, fresh) = (s.round_off_floor_cached(v, &u), s.round_off_floor(v, &u));
                    let atol = s.force_floor();
                    for k in 0..3 {
                        let (c, f) = (cached[k] - atol, fresh[k] - atol);
                        assert!(f > 0.0 && (c - f).abs() <= 1e-12 * f, "closed {closed}, vertex {v}, dof {k}: {cached:?} against {fresh:?}");
                    }
                }
            }
        }
    }

    /// Where the residuals have asked for many vertices' floors, the
    /// assembly writes every element's row: the same bits as the row made
    /// from the element evaluated alone, on both threads' halves or one, the four
    /// side by side and the remainder, and a closed curve's closing
    /// element, for every model. Where few were asked, it writes none.
    #[test]
    fn floor_rows_written_by_the_assembly_are_those_made_alone() {
        let mut rnd = noise(5);
        for (n, closed) in [(2 * PARALLEL_ELEMENTS + 7, false), (2 * PARALLEL_ELEMENTS + 7, true), (37, false), (38, true)] {
            for model in [ModelKind::Nonlinear, ModelKind::Corotational, ModelKind::Linear] {
                let points: Vec<Point> = (0..n).map(|k| Point::new(k as f64, 0.3 * rnd())).collect();
                let curve = Curve::new(points, closed).unwrap();
                let mut s = Solver::new(&curve, &Material::default(), model).unwrap();
                let u: Vec<f64> = (0..3 * n).map(|_| 0.05 * rnd()).collect();
                s.floors.demand = 0;
                s.assemble(&u, true);
                assert!(s.floors.stamp.iter().all(|&a| a != s.floors.assembly), "rows written unasked");
                s.floors.demand = n / FLOOR_ROWS_DEMAND + 1;
                s.assemble(&u, true);
                for (e, (&(a, b), q0)) in s.pairs.iter().zip(&s.rest_local).enumerate() {
                    assert_eq!(s.floors.stamp[e], s.floors.assembly, "closed {closed}, {model:?}: element {e} not written");
                    let lq = local_q(q0, &u, a, b);
                    let alone = floor_row(&lq, &u, a, b, &evaluate_local(model, &s.elements[e], q0, &lq));
                    let written = s.floors.rows[e];
                    assert!(alone.iter().zip(&written).all(|(x, y)| x.to_bits() == y.to_bits()), "{n} vertices, closed {closed}, {model:?}, element {e}: {written:?} against {alone:?}");
                }
            }
        }
    }

    /// The smallest sub-step falls with the rod's first buckling strain,
    /// `EI / (EA L^2)`: from the benchmark's 1,000 unit segments on, the
    /// same for a longer rod, the same length in longer segments, or a
    /// softer material; 1e-6 for shorter or stiffer rods, 1e-12 at least.
    #[test]
    fn the_smallest_substep_follows_the_buckling_strain() {
        let rod = |n: usize, seg: f64, mat: Material| {
            let curve = Curve::new((0..n).map(|k| Point::new(seg * k as f64, 0.0)).collect(), false).unwrap();
            smallest_substep(Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap().slender)
        };
        let d = Material::default();
        assert_eq!(rod(100, 1.0, d), 1e-6);
        assert_eq!(rod(1000, 1.0, d), 1e-6);
        assert_eq!(rod(1000, 1.0, Material { i: 2.0, ..d }), 1e-6);
        let ratio = (999.0f64 / 29_999.0).powi(2);
        let long = rod(30_000, 1.0, d);
        assert!((long / (1e-6 * ratio) - 1.0).abs() < 1e-9, "{long}");
        for same in [rod(1000, 29_999.0 / 999.0, d), rod(1000, 1.0, Material { i: ratio, ..d })] {
            assert!((same / long - 1.0).abs() < 1e-9, "{same} against {long}");
        }
        assert_eq!(rod(1000, 1e9, d), 1e-12);
    }

    #[test]
    fn the_continuity_check_sees_rigid_turns_and_single_vertex_turns() {
        let points: Vec<Point> = (0..5).map(|k| Point::new(k as f64, 0.0)).collect();
        let curve = Curve::new(points, false).unwrap();
        let s = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear).unwrap();
        let a = vec![0.0; 15];
        let (c, sn) = (2.0f64.cos(), 2.0f64.sin());
        let mut turned = vec![0.0; 15];
        for k in 0..5 {
            let x = k as f64;
            turned[3 * k] = c * x - x;
            turned[3 * k + 1] = sn * x;
            turned[3 * k + 2] = 2.0;
        }
        assert!(s.follows_continuously(&a, &turned));
        for (angle, expected) in [(1.4, true), (1.6, false)] {
            let mut b = a.clone();
            b[3 * 2 + 2] = angle;
            assert_eq!(s.follows_continuously(&a, &b), expected, "vertex turned by {angle}");
        }
    }
}
