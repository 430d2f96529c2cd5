//! Internal forces and tangent against central finite differences of the
//! energy, on random configurations of open and closed curves with corners,
//! rotations past 2 pi included; and invariance under rigid motions.

mod support;

use flexcurve::model::{Curve, Material, ModelKind, Point, State, Theory};
use flexcurve::solver::Solver;
use flexcurve::solver::element::{self, ElementRest};
use nalgebra::Vector2;
use support::Rng;

const MODELS: [ModelKind; 3] = [ModelKind::Nonlinear, ModelKind::Corotational, ModelKind::Linear];

fn materials() -> [Material; 2] {
    [
        Material::default(),
        Material { e: 2.0, g: 0.7, a: 5.0, i: 0.4, theory: Theory::Timoshenko },
    ]
}

/// A random element configuration: endpoints perturbed, rotations anywhere in
/// several turns (relative rotations kept below pi so the energy is smooth).
fn random_element(rng: &mut Rng) -> (ElementRest, [f64; 6], [f64; 6], Material) {
    let mat = materials()[(rng.next_u64() % 2) as usize];
    let p1 = Vector2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
    let ang = rng.uniform(-3.0, 3.0);
    let len = rng.uniform(0.5, 2.0);
    let p2 = p1 + len * Vector2::new(ang.cos(), ang.sin());
    let rest = ElementRest::new(p1, p2, &mat);
    let q0 = [p1.x, p1.y, 0.0, p2.x, p2.y, 0.0];
    // Deformed: rotate the chord by beta (any number of turns), stretch it, and
    // give each end a rotation of beta plus a moderate relative rotation.
    let beta = rng.uniform(-15.0, 15.0);
    let stretch = rng.uniform(0.7, 1.3);
    let c = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
    let d = stretch * len * Vector2::new((ang + beta).cos(), (ang + beta).sin());
    let q = [c.x, c.y, beta + rng.uniform(-1.2, 1.2), c.x + d.x, c.y + d.y, beta + rng.uniform(-1.2, 1.2)];
    (rest, q, q0, mat)
}

#[test]
fn element_gradient_and_hessian_match_central_differences() {
    let mut rng = Rng::new(7);
    for case in 0..300 {
        let (rest, q, q0, _) = random_element(&mut rng);
        for model in MODELS {
            let ev = element::evaluate(model, &rest, &q, &q0);
            assert!((ev.energy - element::energy(model, &rest, &q, &q0)).abs() <= 1e-12 * ev.energy.abs().max(1.0));
            let h = 1e-6;
            for i in 0..6 {
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let fd = (element::energy(model, &rest, &qp, &q0) - element::energy(model, &rest, &qm, &q0)) / (2.0 * h);
                let scale = ev.grad.amax().max(1e-3);
                assert!(
                    (fd - ev.grad[i]).abs() <= 1e-6 * scale,
                    "case {case} {model:?}: grad[{i}] = {} but finite differences give {fd}",
                    ev.grad[i]
                );
                let gp = element::evaluate(model, &rest, &qp, &q0).grad;
                let gm = element::evaluate(model, &rest, &qm, &q0).grad;
                let hscale = ev.hess.amax().max(1e-3);
                for j in 0..6 {
                    let fdh = (gp[j] - gm[j]) / (2.0 * h);
                    assert!(
                        (fdh - ev.hess[(i, j)]).abs() <= 1e-6 * hscale,
                        "case {case} {model:?}: hess[{i}][{j}] = {} but finite differences give {fdh}",
                        ev.hess[(i, j)]
                    );
                }
            }
            for i in 0..6 {
                for j in 0..6 {
                    assert_eq!(ev.hess[(i, j)], ev.hess[(j, i)], "tangent must be exactly symmetric");
                }
            }
        }
    }
}

/// The assembly evaluates the co-rotational models' elements four at a
/// time, side by side: each gets the bits it gets alone (rotations past
/// 2 pi included, where some lanes need wrapping and some not).
#[test]
fn four_elements_side_by_side_give_the_bits_of_each_alone() {
    use element::{Evaluated, Lane};
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let four: Vec<_> = (0..4).map(|_| random_element(&mut rng)).collect();
        let core: [[f64; 4]; 4] = std::array::from_fn(|k| element::core_of(&four[k].1));
        for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
            let rests = [&four[0].0, &four[1].0, &four[2].0, &four[3].0];
            let lanes = element::evaluate_core4(model == ModelKind::Nonlinear, rests, &core).arrays();
            for (k, (rest, _, q0, _)) in four.iter().enumerate() {
                let alone = element::evaluate_core(model, rest, &core[k], &element::core_of(q0));
                let lane = Lane(&lanes, k);
                assert_eq!(lane.energy().to_bits(), alone.energy.to_bits(), "{model:?} lane {k}: energy");
                for r in 0..4 {
                    assert_eq!(lane.grad(r).to_bits(), alone.grad[r].to_bits(), "{model:?} lane {k}: gradient {r}");
                    for c in 0..4 {
                        assert_eq!(lane.hess(r, c).to_bits(), alone.hess[r][c].to_bits(), "{model:?} lane {k}: Hessian ({r}, {c})");
                    }
                }
            }
        }
    }
}

/// The paper's eq. (5) for Psi = 0: end moments EI/l0 (4 tb1 + 2 tb2) and
/// EI/l0 (2 tb1 + 4 tb2) for a straight element whose ends rotate, and
/// N = EA/l0 (l - l0) for a stretch (no bending).
#[test]
fn element_forces_are_the_textbook_beam_end_forces() {
    let mat = Material { e: 2.0, g: 1.0, a: 3.0, i: 0.5, theory: Theory::EulerBernoulli };
    let l0 = 1.5;
    let rest = ElementRest::new(Vector2::new(0.0, 0.0), Vector2::new(l0, 0.0), &mat);
    let q0 = [0.0, 0.0, 0.0, l0, 0.0, 0.0];
    let (t1, t2) = (0.01, -0.004);
    let ev = element::evaluate(ModelKind::Corotational, &rest, &[0.0, 0.0, t1, l0, 0.0, t2], &q0);
    let ei = mat.e * mat.i;
    assert!((ev.grad[2] - ei / l0 * (4.0 * t1 + 2.0 * t2)).abs() < 1e-12);
    assert!((ev.grad[5] - ei / l0 * (2.0 * t1 + 4.0 * t2)).abs() < 1e-12);
    // shear forces balance the end moments: V = (M1 + M2) / l0
    assert!((ev.grad[4] + 6.0 * ei / (l0 * l0) * (t1 + t2)).abs() < 1e-12);
    let dl = 0.002;
    let ev = element::evaluate(ModelKind::Nonlinear, &rest, &[0.0, 0.0, 0.0, l0 + dl, 0.0, 0.0], &q0);
    assert!((ev.grad[3] - mat.e * mat.a / l0 * dl).abs() < 1e-12);
    assert!((ev.grad[0] + mat.e * mat.a / l0 * dl).abs() < 1e-12);
}

/// A random curve with sharp corners: a jagged polyline, open or closed.
fn jagged_curve(rng: &mut Rng, n: usize, closed: bool) -> Curve {
    let pts = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let r = 5.0 + rng.uniform(-1.0, 1.0);
            if closed { Point::new(r * t.cos(), r * t.sin()) } else { Point::new(i as f64 + rng.uniform(-0.3, 0.3), rng.uniform(-0.8, 0.8)) }
        })
        .collect();
    Curve::new(pts, closed).unwrap()
}

/// A random configuration near a rigidly moved rest state, rotations past 2 pi.
fn random_state(rng: &mut Rng, curve: &Curve) -> State {
    let beta = rng.uniform(6.5, 9.0);
    let (s, c) = beta.sin_cos();
    let pts: Vec<Point> = curve
        .points()
        .iter()
        .map(|p| Point::new(c * p.x - s * p.y + rng.uniform(-0.1, 0.1), s * p.x + c * p.y + rng.uniform(-0.1, 0.1)))
        .collect();
    let th: Vec<f64> = pts.iter().map(|_| beta + rng.uniform(-0.3, 0.3)).collect();
    State::from_parts(&pts, &th).unwrap()
}

#[test]
fn assembled_forces_and_tangent_match_central_differences() {
    let mut rng = Rng::new(11);
    for closed in [false, true] {
        for model in MODELS {
            for mat in materials() {
                let curve = jagged_curve(&mut rng, 9, closed);
                let mut solver = Solver::new(&curve, &mat, model).unwrap();
                let state = random_state(&mut rng, &curve);
                let q = state.as_slice().to_vec();
                let g = solver.internal_forces(&q);
                let k = solver.tangent(&q);
                let n3 = q.len();
                let h = 1e-6;
                let gscale = g.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-3);
                for i in 0..n3 {
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[i] += h;
                    qm[i] -= h;
                    let fd = (solver.strain_energy(&qp) - solver.strain_energy(&qm)) / (2.0 * h);
                    assert!((fd - g[i]).abs() <= 1e-6 * gscale, "{model:?} closed={closed}: force {i}: {} vs {fd}", g[i]);
                    // column i of the tangent against differences of the forces
                    let gp = solver.internal_forces(&qp);
                    let gm = solver.internal_forces(&qm);
                    let mut e = vec![0.0; n3];
                    e[i] = 1.0;
                    let mut col = vec![0.0; n3];
                    k.mul_vec(&e, &mut col);
                    let kscale = k.max_diag().max(1e-3);
                    for j in 0..n3 {
                        let fdk = (gp[j] - gm[j]) / (2.0 * h);
                        assert!(
                            (fdk - col[j]).abs() <= 1e-6 * kscale,
                            "{model:?} closed={closed}: K[{j}][{i}] = {} vs {fdk}",
                            col[j]
                        );
                    }
                }
            }
        }
    }
}

/// Rigid motions: the rest shape moved rigidly (any number of turns) has no
/// internal force; any configuration moved rigidly keeps its energy and its
/// forces turn with it.
#[test]
fn rigid_motions_cost_nothing() {
    let mut rng = Rng::new(3);
    for closed in [false, true] {
        for model in [ModelKind::Nonlinear, ModelKind::Corotational] {
            let curve = jagged_curve(&mut rng, 12, closed);
            let mut solver = Solver::new(&curve, &Material::default(), model).unwrap();
            for beta in [0.3, -2.0, 7.0, 20.0] {
                let (s, c) = f64::sin_cos(beta);
                let (tx, ty) = (rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
                let moved = |st: &State| -> State {
                    let pts: Vec<Point> =
                        st.points().iter().map(|p| Point::new(c * p.x - s * p.y + tx, s * p.x + c * p.y + ty)).collect();
                    let th: Vec<f64> = st.thetas().iter().map(|t| t + beta).collect();
                    State::from_parts(&pts, &th).unwrap()
                };
                let rest = State::rest(&curve);
                let rigid = moved(&rest);
                let g = solver.internal_forces(rigid.as_slice());
                assert!(g.iter().all(|v| v.abs() < 1e-11), "{model:?}: rigid motion by {beta} gives forces {g:?}");
                assert!(solver.strain_energy(rigid.as_slice()).abs() < 1e-20);

                let any = random_state(&mut rng, &curve);
                let e0 = solver.strain_energy(any.as_slice());
                let g0 = solver.internal_forces(any.as_slice());
                let any_moved = moved(&any);
                let e1 = solver.strain_energy(any_moved.as_slice());
                assert!((e0 - e1).abs() <= 1e-10 * e0.abs().max(1e-12), "energy changed under a rigid motion: {e0} vs {e1}");
                let g1 = solver.internal_forces(any_moved.as_slice());
                for v in 0..curve.vertex_count() {
                    let (fx, fy) = (g0[3 * v], g0[3 * v + 1]);
                    let rx = c * fx - s * fy;
                    let ry = s * fx + c * fy;
                    assert!((g1[3 * v] - rx).abs() < 1e-9 && (g1[3 * v + 1] - ry).abs() < 1e-9);
                    assert!((g1[3 * v + 2] - g0[3 * v + 2]).abs() < 1e-9);
                }
            }
        }
    }
}

/// The assembly of a long chain (split over two threads) equals the plain sum
/// of its element forces and tangents, vertex by vertex.
#[test]
fn long_assembly_equals_the_sum_of_its_elements() {
    let mut rng = Rng::new(21);
    for closed in [false, true] {
        let n = 9001;
        let curve = jagged_curve(&mut rng, n, closed);
        let mat = Material::default();
        let mut solver = Solver::new(&curve, &mat, ModelKind::Nonlinear).unwrap();
        let state = random_state(&mut rng, &curve);
        let q = state.as_slice();
        let g = solver.internal_forces(q);
        let k = solver.tangent(q);
        let mut g_ref = vec![0.0; 3 * n];
        let mut diag_ref = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        let pts = curve.points();
        let segments: Vec<(usize, usize)> = curve.segments().collect();
        for (a, b) in segments {
            let rest = ElementRest::new(pts[a].coords, pts[b].coords, &mat);
            let qe = [q[3 * a], q[3 * a + 1], q[3 * a + 2], q[3 * b], q[3 * b + 1], q[3 * b + 2]];
            let q0 = [pts[a].x, pts[a].y, 0.0, pts[b].x, pts[b].y, 0.0];
            let ev = element::evaluate(ModelKind::Nonlinear, &rest, &qe, &q0);
            for i in 0..3 {
                g_ref[3 * a + i] += ev.grad[i];
                g_ref[3 * b + i] += ev.grad[3 + i];
            }
            diag_ref[a] += ev.hess.fixed_view::<3, 3>(0, 0);
            diag_ref[b] += ev.hess.fixed_view::<3, 3>(3, 3);
        }
        // The reference reads chords off absolute positions, rounded at
        // eps |q|; the solver reads them off displacements. They agree to
        // that rounding times the stiffness.
        let qmax = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..3 * n {
            let stiff = diag_ref[i / 3].amax();
            let tol = 1e-12 * (1.0 + g_ref[i].abs()) + 8.0 * f64::EPSILON * qmax * stiff;
            assert!((g[i] - g_ref[i]).abs() <= tol, "closed={closed}: force {i}");
        }
        for v in 0..n {
            // the tangent changes by about K / l per unit of chord (l >= 0.4 here)
            let tol = (1.0 + diag_ref[v].amax()) * (1e-12 + 32.0 * f64::EPSILON * qmax);
            assert!((k.diag[v] - diag_ref[v]).amax() <= tol, "closed={closed}: block {v}");
        }
    }
}
