//! The drag-step benchmark behind `flexcurve bench`: headless, so it times
//! exactly what the editor does after a key press. Figures are medians over
//! repeated steps; ratios compare one Newton iteration with one bare
//! factorisation + solve of the same tangent, with the block `L D L^T` of
//! [`crate::solver::blocks`] and with faer's general sparse Cholesky. Each
//! step's ratio pairs its iteration with a factorisation timed right after
//! it, of the tangent it ended on, so that a machine whose speed drifts
//! (shared, noisy) moves both alike; the ratios reported are the medians of
//! those pairs.

use std::time::{Duration, Instant};

use crate::model::{Constraints, Curve, Dof, Material, ModelKind, Point, State};
use crate::solver::blocks::Factor;
use crate::solver::chain::ChainFactor;
use crate::solver::{SolveError, Solver, Step};

/// Figures of one case.
#[derive(Clone, Debug)]
pub struct DragFigures {
    pub vertices: usize,
    pub closed: bool,
    pub steps: usize,
    /// Median wall time of one drag step (one vertex moved, solved to convergence).
    pub step: Duration,
    /// Median Newton iterations per step.
    pub iterations: f64,
    /// Median time of one iteration (step time / iterations).
    pub iteration: Duration,
    /// Median time of one assembly of forces and chain tangent.
    pub assembly: Duration,
    /// Median time of one bare block factorisation + solve.
    pub factor_solve: Duration,
    /// Median time of one factorisation + solve of the chain tangent (the
    /// matrix a Newton iteration factors, see [`crate::solver::chain`]).
    pub chain_factor_solve: Duration,
    /// Median over the steps of a step's iteration time over the bare block
    /// factorisation + solve timed just after it.
    pub iteration_per_factor_solve: f64,
    /// The same against the chain tangent's factorisation + solve.
    pub iteration_per_chain_factor_solve: f64,
    /// Median time of one faer sparse Cholesky (analysis included) + solve.
    pub faer_factor_solve: Option<Duration>,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn median_f(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The curve of a case: a straight open curve clamped at vertex 0 and dragged
/// at its free end, or a circle pinned at vertex 0 and dragged at the
/// opposite vertex; segments of unit length, the paper's material.
pub fn case(n: usize, closed: bool) -> (Curve, Constraints, usize) {
    let mut cons = Constraints::new();
    if closed {
        let r = n as f64 / std::f64::consts::TAU;
        let pts = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                Point::new(r * a.cos(), r * a.sin())
            })
            .collect();
        let curve = Curve::new(pts, true).expect("valid circle");
        let p = curve.points()[0];
        cons.set(0, Dof::X, p.x);
        cons.set(0, Dof::Y, p.y);
        cons.set(0, Dof::Theta, 0.0);
        (curve, cons, n / 2)
    } else {
        let curve = Curve::new((0..n).map(|i| Point::new(i as f64, 0.0)).collect(), false).expect("valid line");
        cons.set(0, Dof::X, 0.0);
        cons.set(0, Dof::Y, 0.0);
        cons.set(0, Dof::Theta, 0.0);
        (curve, cons, n - 1)
    }
}

/// Prescribes the next drag step of a case on the dragged vertex `v`: half a
/// segment from where it is in `state`, up on the open curve, outward on the
/// circle.
pub fn drag_step(cons: &mut Constraints, state: &State, v: usize, closed: bool) {
    let p = state.point(v);
    let dir = if closed { p.coords.normalize() } else { nalgebra::Vector2::new(0.0, 1.0) };
    let target = p + 0.5 * dir;
    cons.set(v, Dof::X, target.x);
    cons.set(v, Dof::Y, target.y);
}

/// Times `steps` drag steps of half a segment each on one case.
pub fn drag(n: usize, closed: bool, steps: usize) -> Result<DragFigures, SolveError> {
    let (curve, mut cons, v) = case(n, closed);
    let mut solver = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear)?;
    let mut state = State::rest(&curve);
    let mut times = Vec::new();
    let mut iters = Vec::new();
    let mut per_iter = Vec::new();
    // (a solver of its own for the bare factorisations, so that the drag's
    // solver keeps its caches as the editor's would)
    let mut probe = Solver::new(&curve, &Material::default(), ModelKind::Nonlinear)?;
    let (mut fs, mut cfs, mut ratios, mut chain_ratios) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..=steps {
        drag_step(&mut cons, &state, v, closed);
        let t0 = Instant::now();
        let eq = solver.solve(Step { from: &state, from_loads: &[], constraints: &cons, loads: &[] })?;
        let dt = t0.elapsed();
        state = eq.state;
        if k > 0 {
            // the first step warms caches and allocations up
            let it = dt / eq.report.iterations.max(1) as u32;
            times.push(dt);
            iters.push(eq.report.iterations as f64);
            per_iter.push(it);
            let (block, chain) = bare_factor_solves(&mut probe, &state, &cons, closed)?;
            fs.push(block);
            cfs.push(chain);
            ratios.push(it.as_secs_f64() / block.as_secs_f64().max(1e-12));
            chain_ratios.push(it.as_secs_f64() / chain.as_secs_f64().max(1e-12));
        }
    }
    // One assembly (forces and chain tangent) alone, at the last equilibrium.
    let mut asm = Vec::new();
    for _ in 0..steps.max(3) {
        let t0 = Instant::now();
        std::hint::black_box(solver.assemble_tangent(state.as_slice()));
        asm.push(t0.elapsed());
    }
    // faer's on the tangent at the last equilibrium.
    let (k, fixed) = masked_tangent(&mut probe, &state, &cons);
    let faer_fs = faer_factor_solve(&k, &probe_rhs(&fixed), steps.max(3));
    Ok(DragFigures {
        vertices: n,
        closed,
        steps,
        step: median(times),
        iterations: median_f(iters),
        iteration: median(per_iter),
        factor_solve: median(fs),
        chain_factor_solve: median(cfs),
        iteration_per_factor_solve: median_f(ratios),
        iteration_per_chain_factor_solve: median_f(chain_ratios),
        assembly: median(asm),
        faer_factor_solve: faer_fs,
    })
}

/// One bare factorisation + solve, timed, of the tangent at `state`: the
/// block `L D L^T` of the absolute tangent with the prescribed dofs
/// replaced by a scaled identity, and the chain tangent's, masked as a
/// Newton iteration masks it (each timed on its second run: the first
/// allocates the factor's storage, which a Newton iteration reuses).
fn bare_factor_solves(probe: &mut Solver, state: &State, cons: &Constraints, closed: bool) -> Result<(Duration, Duration), SolveError> {
    let (k, fixed) = masked_tangent(probe, state, cons);
    let mut factor = Factor::default();
    let block = second_run(&probe_rhs(&fixed), |x| {
        factor.factor(&k).map_err(|e| SolveError::Singular { vertex: e.vertex })?;
        factor.solve_in_place(x);
        Ok(())
    })?;
    let kc = probe.chain_tangent(state.as_slice());
    let (zfixed, _) = crate::solver::chain::chain_mask(&fixed, closed);
    let scale = kc.max_diag();
    let mut chain = ChainFactor::default();
    let chained = second_run(&probe_rhs(&zfixed), |x| {
        chain.factor_masked(&kc, &zfixed, scale).map_err(|_| SolveError::Singular { vertex: 0 })?;
        chain.solve_in_place(x);
        Ok(())
    })?;
    Ok((block, chained))
}

/// The absolute tangent at `state` with the dofs `cons` prescribes replaced
/// by a scaled identity, and that mask.
fn masked_tangent(probe: &mut Solver, state: &State, cons: &Constraints) -> (crate::solver::blocks::BlockTridiag, Vec<bool>) {
    let mut k = probe.tangent(state.as_slice());
    let fixed = cons.fixed_mask(probe.vertex_count());
    let scale = k.max_diag();
    k.apply_dirichlet(&fixed, scale);
    (k, fixed)
}

/// A right-hand side for the bare solves: small, varied, zero where `mask`.
fn probe_rhs(mask: &[bool]) -> Vec<f64> {
    (0..mask.len()).map(|i| if mask[i] { 0.0 } else { 1e-3 * ((i % 7) as f64 - 3.0) }).collect()
}

/// The time of `factor_solve` on a copy of `rhs` at its second run.
fn second_run(rhs: &[f64], mut factor_solve: impl FnMut(&mut [f64]) -> Result<(), SolveError>) -> Result<Duration, SolveError> {
    let mut took = Duration::ZERO;
    for _ in 0..2 {
        let mut x = rhs.to_vec();
        let t0 = Instant::now();
        factor_solve(&mut x)?;
        took = t0.elapsed();
        std::hint::black_box(&x);
    }
    Ok(took)
}

/// faer's general sparse Cholesky (ordering, symbolic and numeric
/// factorisation) + solve on the same matrix, timed; `None` when faer finds
/// the matrix not positive definite (at 100,000 vertices round-off does).
fn faer_factor_solve(k: &crate::solver::blocks::BlockTridiag, rhs: &[f64], reps: usize) -> Option<Duration> {
    use faer::sparse::{SparseColMat, Triplet};
    let n = k.n();
    let mut trip = Vec::new();
    let mut push = |r: usize, c: usize, m: &nalgebra::Matrix3<f64>| {
        for i in 0..3 {
            for j in 0..3 {
                if m[(i, j)] != 0.0 {
                    trip.push(Triplet::new(3 * r + i, 3 * c + j, m[(i, j)]));
                }
            }
        }
    };
    for i in 0..n {
        push(i, i, &k.diag[i]);
        if i + 1 < n {
            push(i + 1, i, &k.lower[i]);
            push(i, i + 1, &k.lower[i].transpose());
        }
    }
    if let Some(c) = &k.corner {
        push(n - 1, 0, c);
        push(0, n - 1, &c.transpose());
    }
    let mat = SparseColMat::<usize, f64>::try_new_from_triplets(3 * n, 3 * n, &trip).ok()?;
    let mut out = Vec::new();
    for _ in 0..reps {
        let mut x = faer::Mat::<f64>::from_fn(3 * n, 1, |i, _| rhs[i]);
        let t0 = Instant::now();
        let llt = mat.as_ref().sp_cholesky(faer::Side::Lower).ok()?;
        use faer::linalg::solvers::SolveCore;
        llt.solve_in_place_with_conj(faer::Conj::No, x.as_mut());
        out.push(t0.elapsed());
        std::hint::black_box(&x);
    }
    Some(median(out))
}
