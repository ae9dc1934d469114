//! The projected-Newton box-QP equals clarabel (an interior-point solver) on random
//! positive-definite QPs of 1–4 variables with active and inactive bounds.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use sinew_ddp::{solve_box_qp, BoxQpOptions};

/// min ½xᵀHx + gᵀx s.t. lower ≤ x ≤ upper with clarabel (finite bounds only become rows).
fn clarabel_box_qp<const N: usize>(
    h: &SMatrix<f64, N, N>,
    g: &SVector<f64, N>,
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> SVector<f64, N> {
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
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, g.as_slice(), &a, &b, &cones, settings).unwrap();
    solver.solve();
    assert!(
        matches!(solver.solution.status, SolverStatus::Solved),
        "clarabel: {:?}",
        solver.solution.status
    );
    SVector::from_column_slice(&solver.solution.x)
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
    let reference = clarabel_box_qp(&h, &g, &lower, &upper);
    let scale = reference.amax().max(1.0);
    assert!(
        (ours.x - reference).amax() < 1e-6 * scale,
        "box-QP {} vs clarabel {} (H = {h}, g = {g}, [{lower}, {upper}])",
        ours.x,
        reference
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
