//! The projected-Newton box-QP on random positive-definite QPs of 1–4 variables with active
//! and inactive bounds, against two truths: the exact minimiser by enumeration of the 3^N faces
//! of the box (each bound active at its lower side, its upper side or free), and clarabel (an
//! interior-point solver).
//!
//! Against clarabel the test compares objective values, not points: an interior-point method
//! stops on its duality gap (1e-10 here), and on a weakly active bound (a multiplier of 2e-5, say)
//! that gap leaves the point 1e-10 / 2e-5 = 5e-6 inside the box although its objective is
//! within 1e-10 of the optimum. Strong convexity bounds the distance that a gap allows,
//! ½λ_min(H)‖x − x*‖² ≤ f(x) − f(x*), and the test checks that bound.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use proptest::prelude::*;
use sinew_ddp::{solve_box_qp, BoxQpOptions};

/// min ½xᵀHx + gᵀx s.t. lower ≤ x ≤ upper with clarabel (finite bounds only become rows);
/// `None` when clarabel does not report `Solved` (a badly conditioned random H can make the
/// interior-point method stall at its iteration limit: it then says nothing about our answer).
fn clarabel_box_qp<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let mut triplets = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..N {
        for i in 0..=j {
            triplets.0.push(i);
            triplets.1.push(j);
            triplets.2.push(h[(i, j)]);
        }
    }
    let p = CscMatrix::new_from_triplets(N, N, triplets.0, triplets.1, triplets.2);
    let (mut rows, mut cols, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..N {
        if upper[i].is_finite() {
            rows.push(b.len());
            cols.push(i);
            vals.push(1.0);
            b.push(upper[i]);
        }
        if lower[i].is_finite() {
            rows.push(b.len());
            cols.push(i);
            vals.push(-1.0);
            b.push(-lower[i]);
        }
    }
    let m = b.len();
    let a = CscMatrix::new_from_triplets(m, N, rows, cols, vals);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(1000)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, g.as_slice(), &a, &b, &cones, settings).unwrap();
    solver.solve();
    matches!(solver.solution.status, SolverStatus::Solved)
        .then(|| SVector::from_column_slice(&solver.solution.x))
}

/// The exact minimiser: on every face of the box (each variable at its lower bound, at its upper
/// bound or free) solve the free block of H·x = −g with the fixed values, keep the feasible
/// candidate of least objective (the QP is strictly convex: the minimiser is unique).
fn exact_box_qp<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut best: Option<(f64, SVector<f64, N>)> = None;
    for face in 0..3usize.pow(N as u32) {
        let mut code = face;
        let mut side = [0usize; N];
        for s in side.iter_mut() {
            *s = code % 3;
            code /= 3;
        }
        let mut x = SVector::<f64, N>::zeros();
        let mut fixable = true;
        for i in 0..N {
            match side[i] {
                1 => x[i] = lower[i],
                2 => x[i] = upper[i],
                _ => {}
            }
            fixable &= x[i].is_finite();
        }
        if !fixable {
            continue;
        }
        let free: Vec<usize> = (0..N).filter(|&i| side[i] == 0).collect();
        if !free.is_empty() {
            let block = DMatrix::from_fn(free.len(), free.len(), |a, b| h[(free[a], free[b])]);
            let rhs = DVector::from_fn(free.len(), |a, _| {
                -g[free[a]]
                    - (0..N)
                        .filter(|&j| side[j] != 0)
                        .map(|j| h[(free[a], j)] * x[j])
                        .sum::<f64>()
            });
            let solved = block
                .cholesky()
                .expect("H is positive definite")
                .solve(&rhs);
            for (a, &i) in free.iter().enumerate() {
                x[i] = solved[a];
            }
        }
        if (0..N).any(|i| x[i] < lower[i] || x[i] > upper[i]) {
            continue;
        }
        let value = objective(h, g, &x);
        if best.is_none_or(|(v, _)| value < v) {
            best = Some((value, x));
        }
    }
    best.expect("the box is not empty").1
}

fn objective<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    x: &SVector<f64, N>,
) -> f64 {
    g.dot(x) + 0.5 * x.dot(&(h * x))
}

/// A random QP: H = LLᵀ + 0.1 I, g, and bounds where each side is finite or infinite and may
/// or may not bind (a box around a random centre).
fn check<const N: usize>(
    entries: &[f64],
    g: &[f64],
    centre: &[f64],
    width: &[f64],
    mask: &[u8],
    start: &[f64],
) {
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| entries[i * 4 + j]);
    let h = l * l.transpose() + SMatrix::<f64, N, N>::identity() * 0.1;
    let g = SVector::<f64, N>::from_fn(|i, _| g[i]);
    let lower = SVector::<f64, N>::from_fn(|i, _| {
        if mask[i] & 1 == 0 {
            centre[i] - width[i]
        } else {
            f64::NEG_INFINITY
        }
    });
    let upper = SVector::<f64, N>::from_fn(|i, _| {
        if mask[i] & 2 == 0 {
            centre[i] + width[i]
        } else {
            f64::INFINITY
        }
    });
    let x0 = SVector::<f64, N>::from_fn(|i, _| start[i]);

    let ours = solve_box_qp(&h, &g, &lower, &upper, &x0, &BoxQpOptions::default());
    assert!(ours.status.is_success(), "status {:?}", ours.status);
    let exact = exact_box_qp(&h, &g, &lower, &upper);
    let scale = exact.amax().max(1.0);
    assert!(
        (ours.x - exact).amax() < 1e-9 * scale,
        "box-QP {} vs exact {} (H = {h}, g = {g}, [{lower}, {upper}])",
        ours.x,
        exact
    );
    // clarabel: its objective is no better than ours (beyond its own tolerances), and its point
    // is as close as that objective gap allows under strong convexity. The face enumeration
    // above already fixed the point; a case clarabel cannot solve skips only this comparison.
    let Some(reference) = clarabel_box_qp(&h, &g, &lower, &upper) else {
        return;
    };
    let (f_ours, f_reference) = (objective(&h, &g, &ours.x), objective(&h, &g, &reference));
    let slack = 1e-9 * (1.0 + f_ours.abs());
    assert!(
        f_ours <= f_reference + slack,
        "box-QP objective {f_ours} above clarabel's {f_reference}"
    );
    let lambda_min = DMatrix::from_fn(N, N, |i, j| h[(i, j)])
        .symmetric_eigenvalues()
        .min();
    let allowed = (2.0 * (f_reference - f_ours + slack).max(0.0) / lambda_min).sqrt();
    assert!(
        (ours.x - reference).norm() <= allowed,
        "box-QP {} vs clarabel {}: {:e} apart, strong convexity allows {allowed:e}",
        ours.x,
        reference,
        (ours.x - reference).norm()
    );
    // Free dimensions are interior or have a zero gradient; clamped ones sit on a bound.
    let gradient = g + h * ours.x;
    for i in 0..N {
        if !ours.free[i] {
            assert!(ours.x[i] == lower[i] || ours.x[i] == upper[i]);
        } else {
            let interior = ours.x[i] > lower[i] && ours.x[i] < upper[i];
            assert!(interior || gradient[i].abs() < 1e-6 * scale);
        }
    }
}

/// (L entries, g, box centre, box half-width, infinite-side mask, start point).
type QpInputs = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<u8>, Vec<f64>);

fn qp_inputs() -> impl Strategy<Value = QpInputs> {
    (
        prop::collection::vec(-2.0..2.0f64, 16),
        prop::collection::vec(-5.0..5.0f64, 4),
        prop::collection::vec(-1.0..1.0f64, 4),
        prop::collection::vec(0.05..2.0f64, 4),
        prop::collection::vec(0u8..4, 4),
        prop::collection::vec(-3.0..3.0f64, 4),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn one_variable((h, g, c, w, m, s) in qp_inputs()) { check::<1>(&h, &g, &c, &w, &m, &s); }

    #[test]
    fn two_variables((h, g, c, w, m, s) in qp_inputs()) { check::<2>(&h, &g, &c, &w, &m, &s); }

    #[test]
    fn three_variables((h, g, c, w, m, s) in qp_inputs()) { check::<3>(&h, &g, &c, &w, &m, &s); }

    #[test]
    fn four_variables((h, g, c, w, m, s) in qp_inputs()) { check::<4>(&h, &g, &c, &w, &m, &s); }
}

/// The clamped rows of the feedback gain are zero and the free rows equal −H_ff⁻¹B_f.
#[test]
fn free_solve_zeroes_clamped_rows() {
    let h = SMatrix::<f64, 2, 2>::from_row_slice(&[2.0, 0.5, 0.5, 1.0]);
    let g = SVector::from([-10.0, 0.2]);
    let qp = solve_box_qp(
        &h,
        &g,
        &SVector::repeat(-1.0),
        &SVector::repeat(1.0),
        &SVector::zeros(),
        &BoxQpOptions::default(),
    );
    assert_eq!(qp.free, [false, true]);
    let b = SMatrix::<f64, 2, 3>::from_row_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let k = qp.free_solve(&b);
    assert_eq!(k.row(0).amax(), 0.0);
    // Free block is the scalar H_11 = 1: K_1 = −B_1.
    assert!((k.row(1) + b.row(1)).amax() < 1e-15);
}

/// An indefinite Hessian is reported, not silently solved.
#[test]
fn indefinite_hessian_is_reported() {
    let h = SMatrix::<f64, 2, 2>::from_row_slice(&[1.0, 0.0, 0.0, -1.0]);
    let qp = solve_box_qp(
        &h,
        &SVector::from([0.1, 0.1]),
        &SVector::repeat(-1.0),
        &SVector::repeat(1.0),
        &SVector::zeros(),
        &BoxQpOptions::default(),
    );
    assert!(!qp.status.is_success());
}

/// A bound that is active with a multiplier of only 2.2e-5 (x₁ at its lower bound): clarabel
/// stops 2.3e-6 inside the box with an objective within its gap of the optimum, the box-QP
/// lands on the bound, as the exact solution does. Comparing points with clarabel to 1e-6 failed
/// here; the objective and strong-convexity checks hold.
#[test]
fn weakly_active_bound() {
    let entries = [
        1.3434258319414423,
        0.9596572410846401,
        -1.6050081211990883,
        0.0,
        0.4146823453789321,
        1.7561991081700319,
        0.9354305657856459,
        0.0,
        -0.89349766312057,
        1.5235210855642682,
        -0.12073637441477503,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    let g = [-1.2915113740574127, 4.495612892094934, 0.0, 0.0];
    let centre = [0.0, 0.34602309480659044, -0.8581896894678066, 0.0];
    let width = [
        1.7480834301941481,
        1.787193897744384,
        1.4585806303057438,
        0.05,
    ];
    check::<3>(&entries, &g, &centre, &width, &[0, 2, 0, 0], &[0.0; 4]);
}
