//! DDP on a linear-quadratic problem equals the discrete Riccati recursion, computed here
//! independently (affine dynamics, cross and linear cost terms, both solver modes).

use nalgebra::{SMatrix, SVector};
use sinew_costs::QuadraticCost;
use sinew_ddp::{Mode, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::LinearDynamics;

const NX: usize = 4;
const NU: usize = 2;
type Mx = SMatrix<f64, NX, NX>;

fn problem_data() -> (LinearDynamics<NX, NU>, QuadraticCost<NX, NU>) {
    // A lightly unstable system so the gains matter.
    let a = Mx::from_row_slice(&[
        1.01, 0.10, 0.00, 0.02, //
        -0.05, 0.98, 0.10, 0.00, //
        0.00, 0.03, 1.02, 0.10, //
        0.01, 0.00, -0.04, 0.97,
    ]);
    let b = SMatrix::<f64, NX, NU>::from_row_slice(&[0.0, 0.1, 0.1, 0.0, 0.0, 0.05, 0.2, 0.0]);
    let c = SVector::<f64, NX>::from([0.01, -0.02, 0.0, 0.03]);
    let q = Mx::from_diagonal(&SVector::from([2.0, 1.0, 0.5, 1.5]));
    let r = SMatrix::<f64, NU, NU>::from_row_slice(&[0.3, 0.05, 0.05, 0.2]);
    let n = SMatrix::<f64, NX, NU>::from_row_slice(&[0.05, 0.0, 0.0, 0.02, -0.01, 0.0, 0.0, 0.03]);
    let cost = QuadraticCost::new(q, r)
        .with_cross(n)
        .with_linear(
            SVector::from([0.1, -0.2, 0.3, 0.0]),
            SVector::from([0.05, -0.1]),
        )
        .with_terminal(q * 10.0, SVector::from([0.0, 0.5, -0.5, 1.0]));
    (LinearDynamics::new(a, b, c), cost)
}

/// Finite-horizon LQR with affine terms by the textbook backward Riccati recursion on
/// V_k(x) = ½xᵀP_k x + p_kᵀx: returns (u, x, K, cost) of the optimal rollout from x0.
#[allow(clippy::type_complexity)]
fn riccati(
    dynamics: &LinearDynamics<NX, NU>,
    cost: &QuadraticCost<NX, NU>,
    horizon: usize,
    x0: SVector<f64, NX>,
) -> (
    Vec<SVector<f64, NU>>,
    Vec<SVector<f64, NX>>,
    Vec<SMatrix<f64, NU, NX>>,
    f64,
) {
    let (a, b, c) = (dynamics.a, dynamics.b, dynamics.c);
    let mut p = cost.terminal_q_xx;
    let mut p_lin = cost.terminal_q_x;
    let mut gains = vec![SMatrix::<f64, NU, NX>::zeros(); horizon];
    let mut offsets = vec![SVector::<f64, NU>::zeros(); horizon];
    for k in (0..horizon).rev() {
        // Q(x, u) = l(x, u) + V_{k+1}(Ax + Bu + c)
        let next_lin = p * c + p_lin;
        let h = cost.r_uu + b.transpose() * p * b;
        let g = cost.n_xu.transpose() + b.transpose() * p * a;
        let h_lin = cost.r_u + b.transpose() * next_lin;
        let h_inv = h.try_inverse().unwrap();
        gains[k] = -h_inv * g;
        offsets[k] = -h_inv * h_lin;
        let new_p = cost.q_xx + a.transpose() * p * a - g.transpose() * h_inv * g;
        let new_p_lin = cost.q_x + a.transpose() * next_lin + g.transpose() * offsets[k];
        p = (new_p + new_p.transpose()) * 0.5;
        p_lin = new_p_lin;
    }
    let mut xs = vec![x0];
    let mut us = Vec::new();
    let mut total = 0.0;
    for k in 0..horizon {
        let x = xs[k];
        let u = gains[k] * x + offsets[k];
        total += 0.5 * x.dot(&(cost.q_xx * x))
            + 0.5 * u.dot(&(cost.r_uu * u))
            + x.dot(&(cost.n_xu * u))
            + cost.q_x.dot(&x)
            + cost.r_u.dot(&u);
        xs.push(a * x + b * u + c);
        us.push(u);
    }
    let xt = xs[horizon];
    total += 0.5 * xt.dot(&(cost.terminal_q_xx * xt)) + cost.terminal_q_x.dot(&xt);
    (us, xs, gains, total)
}

fn check(mode: Mode, horizon: usize) {
    let (dynamics, cost) = problem_data();
    let x0 = SVector::from([1.0, -0.5, 0.3, 0.8]);
    let (u_ref, x_ref, k_ref, cost_ref) = riccati(&dynamics, &cost, horizon, x0);

    // Tight tolerances: the default ones stop within 1e-7 of the optimal cost, not at 1e-9 in u.
    let options = Options {
        mode,
        tolerance_cost: 1e-14,
        tolerance_gradient: 1e-12,
        tolerance_expected_reduction: 1e-20,
        ..Options::default()
    };
    let mut solver = Solver::new(Problem::new(dynamics, cost, horizon), options).unwrap();
    let s = solver.solve(&x0, WarmStart::Zeros).unwrap();
    assert!(s.converged(), "status {:?}", s.status);
    assert!(
        ((s.cost - cost_ref) / cost_ref.abs().max(1.0)).abs() < 1e-9,
        "cost {} vs Riccati {}",
        s.cost,
        cost_ref
    );
    for k in 0..horizon {
        assert!(
            (s.u[k] - u_ref[k]).amax() < 1e-9,
            "u[{k}]: {} vs {}",
            s.u[k],
            u_ref[k]
        );
        assert!((s.gains[k] - k_ref[k]).amax() < 1e-9, "K[{k}]");
    }
    for (k, (x, x_expected)) in s.x.iter().zip(&x_ref).enumerate() {
        assert!((x - x_expected).amax() < 1e-9, "x[{k}]");
    }
}

#[test]
fn ilqr_equals_riccati_recursion() {
    check(Mode::IterativeLqr, 50);
}

#[test]
fn full_ddp_equals_riccati_recursion() {
    check(Mode::FullDdp, 50);
}

#[test]
fn one_knot_horizon_equals_riccati_recursion() {
    check(Mode::IterativeLqr, 1);
}
