//! General linear control constraints (a total current budget across two motors) through
//! clarabel stage QPs: on a linear-quadratic problem the DDP solution equals the solution of
//! the whole horizon written as one convex QP and solved by clarabel directly.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use sinew_costs::QuadraticCost;
use sinew_ddp::{ControlBounds, Options, Problem, Solver, WarmStart};
use sinew_dynamics::models::LinearDynamics;

const T: usize = 30;
const BUDGET: f64 = 2.5; // |u₁ + u₂| ≤ 2.5 A in total
const LIMIT: f64 = 2.0; // |uᵢ| ≤ 2 A each

/// A joint (angle, velocity) driven by two motors of different strength and cost.
fn data() -> (LinearDynamics<2, 2>, QuadraticCost<2, 2>) {
    let a = SMatrix::<f64, 2, 2>::from_row_slice(&[1.0, 0.05, 0.0, 0.99]);
    let b = SMatrix::<f64, 2, 2>::from_row_slice(&[0.0, 0.0, 0.05, 0.08]);
    let cost = QuadraticCost::new(
        SMatrix::from_diagonal(&SVector::from([10.0, 0.1])),
        SMatrix::from_diagonal(&SVector::from([0.01, 0.02])),
    )
    .with_terminal(
        SMatrix::from_diagonal(&SVector::from([100.0, 10.0])),
        SVector::zeros(),
    );
    (LinearDynamics::new(a, b, SVector::zeros()), cost)
}

/// Condensed QP: x_k = A^k x0 + Σ_j A^{k−1−j} B u_j, minimise over U = (u_0 … u_{T−1}).
fn condensed(x0: SVector<f64, 2>) -> (DVector<f64>, f64) {
    let (dyn_, cost) = data();
    let (a, b) = (dyn_.a, dyn_.b);
    let n = 2 * T;
    // Rows of X: x_k = s_x[k] x0 + s_u[k] U.
    let mut s_x = vec![SMatrix::<f64, 2, 2>::identity()];
    let mut s_u = vec![DMatrix::<f64>::zeros(2, n)];
    for k in 0..T {
        s_x.push(a * s_x[k]);
        let mut next = DMatrix::<f64>::zeros(2, n);
        let prev = &s_u[k];
        for col in 0..n {
            for row in 0..2 {
                next[(row, col)] = a[(row, 0)] * prev[(0, col)] + a[(row, 1)] * prev[(1, col)];
            }
        }
        for row in 0..2 {
            for j in 0..2 {
                next[(row, 2 * k + j)] += b[(row, j)];
            }
        }
        s_u.push(next);
    }
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    let mut constant = 0.0;
    for k in 0..=T {
        let q = if k < T { cost.q_xx } else { cost.terminal_q_xx };
        let q_d = DMatrix::from_column_slice(2, 2, q.as_slice());
        let free = s_x[k] * x0;
        let free_d = DVector::from_column_slice(free.as_slice());
        h += s_u[k].transpose() * &q_d * &s_u[k];
        g += s_u[k].transpose() * (&q_d * &free_d);
        constant += 0.5 * free.dot(&(q * free));
    }
    for k in 0..T {
        for j in 0..2 {
            h[(2 * k + j, 2 * k + j)] += cost.r_uu[(j, j)];
        }
    }
    // Constraints A_c U ≤ b_c: ±u_i ≤ LIMIT, ±(u₁ + u₂) ≤ BUDGET at every knot.
    let (mut rows, mut cols, mut vals, mut rhs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..T {
        for (coefficients, limit) in [
            ([1.0, 0.0], LIMIT),
            ([-1.0, 0.0], LIMIT),
            ([0.0, 1.0], LIMIT),
            ([0.0, -1.0], LIMIT),
            ([1.0, 1.0], BUDGET),
            ([-1.0, -1.0], BUDGET),
        ] {
            for (j, c) in coefficients.iter().enumerate() {
                if *c != 0.0 {
                    rows.push(rhs.len());
                    cols.push(2 * k + j);
                    vals.push(*c);
                }
            }
            rhs.push(limit);
        }
    }
    let m = rhs.len();
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            if h[(i, j)] != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(h[(i, j)]);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let a_c = CscMatrix::new_from_triplets(m, n, rows, cols, vals);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(
        &p,
        g.as_slice(),
        &a_c,
        &rhs,
        &[SupportedConeT::NonnegativeConeT(m)],
        settings,
    )
    .unwrap();
    solver.solve();
    assert_eq!(solver.solution.status, SolverStatus::Solved);
    let u = DVector::from_column_slice(&solver.solution.x);
    let value = 0.5 * u.dot(&(&h * &u)) + g.dot(&u) + constant;
    (u, value)
}

#[test]
fn budget_constrained_lq_equals_the_condensed_qp() {
    let x0 = SVector::from([1.0, 0.0]); // 1 rad away: the budget binds early on
    let (u_ref, cost_ref) = condensed(x0);

    let (dynamics, cost) = data();
    let problem = Problem::new(dynamics, cost, T)
        .with_bounds(ControlBounds::symmetric(SVector::repeat(LIMIT)))
        .with_linear_constraint(SVector::from([1.0, 1.0]), -BUDGET, BUDGET);
    let options = Options {
        tolerance_cost: 1e-12,
        tolerance_gradient: 1e-10,
        ..Options::default()
    };
    let mut solver = Solver::new(problem, options).unwrap();
    let s = solver.solve(&x0, WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);

    let binding =
        s.u.iter()
            .filter(|u| (u[0] + u[1]).abs() > BUDGET - 1e-6)
            .count();
    assert!(binding >= 3, "the budget must bind ({binding} knots)");
    assert!(s
        .u
        .iter()
        .all(|u| (u[0] + u[1]).abs() <= BUDGET + 1e-9 && u.amax() <= LIMIT + 1e-9));
    for k in 0..T {
        let du = (s.u[k][0] - u_ref[2 * k])
            .abs()
            .max((s.u[k][1] - u_ref[2 * k + 1]).abs());
        assert!(
            du < 1e-5,
            "u[{k}] = {} vs QP ({}, {})",
            s.u[k],
            u_ref[2 * k],
            u_ref[2 * k + 1]
        );
    }
    assert!(
        (s.cost - cost_ref).abs() / cost_ref < 1e-8,
        "{} vs {}",
        s.cost,
        cost_ref
    );
    // On binding knots the feedback keeps the total inside the budget to first order:
    // a gain row sum of zero means K·δx does not change u₁ + u₂.
    for k in 0..T {
        if (s.u[k][0] + s.u[k][1]).abs() > BUDGET - 1e-6 && s.u[k].amax() < LIMIT - 1e-6 {
            let total = s.gains[k].row(0) + s.gains[k].row(1);
            assert!(
                total.amax() < 1e-6,
                "K[{k}] moves the total: {}",
                s.gains[k]
            );
        }
    }
}
