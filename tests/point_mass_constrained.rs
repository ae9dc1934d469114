//! The augmented-Lagrangian DDP on the constrained point mass (`sinew bench
//! point-mass-constrained`) against the same problem written as one sparse QP and solved by
//! clarabel: the optimum, the trajectory and the multipliers agree; the KKT conditions hold
//! with the solver's multipliers; constraints are active at the start, at the end and never;
//! an infeasible start is a clear error that keeps the last trajectory.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use sinew::prelude::*;
use sinew_cli::benchmarks::{
    point_mass_dynamics, point_mass_problem, POINT_MASS_DT, POINT_MASS_GOAL,
};

const T: usize = 100;
const NX: usize = 4;
const NU: usize = 2;
const Q: [f64; 4] = [1.0, 1.0, 0.1, 0.1];
const QT: [f64; 4] = [100.0, 100.0, 10.0, 10.0];
const R: f64 = 0.01;
/// Rows of the state limits per knot, as the bench problem orders them: (coefficients, limit),
/// each a·x ≤ b.
const ROWS: [([f64; 4], f64); 4] = [
    ([1.0, 0.0, 0.0, 0.0], 0.6),
    ([0.0, 1.0, 0.0, 0.0], 0.3),
    ([0.0, 0.0, 1.0, 0.0], 0.4),
    ([0.0, 0.0, -1.0, 0.0], 0.4),
];

/// The QP's solution: cost (constants included), controls, states x_1..x_T, duals of the
/// state rows per knot 1..T.
struct QpSolution {
    cost: f64,
    u: Vec<[f64; NU]>,
    x: Vec<[f64; NX]>,
    duals: Vec<[f64; 4]>,
}

/// Variables z = [u_0 … u_{T−1}, x_1 … x_T]; dynamics as equality rows, the state limits and
/// |u| ≤ 2 as inequalities; clarabel to 1e-12.
fn solve_qp(x0: [f64; NX], state_rows: bool) -> QpSolution {
    let dynamics = point_mass_dynamics(POINT_MASS_DT);
    let (a, b) = (dynamics.a, dynamics.b);
    let goal = POINT_MASS_GOAL;
    let n = T * NU + T * NX;
    let ui = |k: usize, i: usize| k * NU + i;
    let xi = |k: usize, i: usize| T * NU + (k - 1) * NX + i; // k = 1..T
                                                             // Objective: ½zᵀPz + qᵀz + constant (diagonal P).
    let mut p_diag = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut constant = 0.0;
    for k in 0..T {
        for i in 0..NU {
            p_diag[ui(k, i)] = R;
        }
    }
    // Knot 0 contributes ½(x0 − x_g)ᵀQ(x0 − x_g).
    for i in 0..NX {
        constant += 0.5 * Q[i] * (x0[i] - goal[i]).powi(2);
    }
    for k in 1..=T {
        let w = if k == T { QT } else { Q };
        for i in 0..NX {
            p_diag[xi(k, i)] = w[i];
            q[xi(k, i)] = -w[i] * goal[i];
            constant += 0.5 * w[i] * goal[i] * goal[i];
        }
    }
    let p = CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), p_diag.clone());
    // Constraint rows, built as triplets then compressed by column.
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    let mut rhs = Vec::new();
    let mut row = 0;
    // x_{k+1} − A x_k − B u_k = A x0 (k = 0) or 0.
    for k in 0..T {
        for i in 0..NX {
            triplets.push((row, xi(k + 1, i), 1.0));
            for j in 0..NX {
                if k > 0 && a[(i, j)] != 0.0 {
                    triplets.push((row, xi(k, j), -a[(i, j)]));
                }
            }
            for j in 0..NU {
                if b[(i, j)] != 0.0 {
                    triplets.push((row, ui(k, j), -b[(i, j)]));
                }
            }
            rhs.push(if k == 0 {
                (0..NX).map(|j| a[(i, j)] * x0[j]).sum()
            } else {
                0.0
            });
            row += 1;
        }
    }
    let equalities = row;
    let first_state_row = row;
    if state_rows {
        for k in 1..=T {
            for (coefficients, limit) in ROWS {
                for (j, c) in coefficients.iter().enumerate() {
                    if *c != 0.0 {
                        triplets.push((row, xi(k, j), *c));
                    }
                }
                rhs.push(limit);
                row += 1;
            }
        }
    }
    for k in 0..T {
        for i in 0..NU {
            triplets.push((row, ui(k, i), 1.0));
            rhs.push(2.0);
            row += 1;
            triplets.push((row, ui(k, i), -1.0));
            rhs.push(2.0);
            row += 1;
        }
    }
    let m = row;
    triplets.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0; n + 1];
    for &(_, c, _) in &triplets {
        colptr[c + 1] += 1;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    let a_matrix = CscMatrix::new(
        m,
        n,
        colptr,
        triplets.iter().map(|t| t.0).collect(),
        triplets.iter().map(|t| t.2).collect(),
    );
    let cones = [
        SupportedConeT::ZeroConeT(equalities),
        SupportedConeT::NonnegativeConeT(m - equalities),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .tol_ktratio(1e-10)
        .max_iter(200)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a_matrix, &rhs, &cones, settings).unwrap();
    solver.solve();
    assert!(
        matches!(solver.solution.status, SolverStatus::Solved),
        "clarabel: {:?}",
        solver.solution.status
    );
    let z = &solver.solution.x;
    let cost = (0..n)
        .map(|i| 0.5 * p_diag[i] * z[i] * z[i] + q[i] * z[i])
        .sum::<f64>()
        + constant;
    let duals = if state_rows {
        (0..T)
            .map(|k| std::array::from_fn(|r| solver.solution.z[first_state_row + 4 * k + r]))
            .collect()
    } else {
        Vec::new()
    };
    QpSolution {
        cost,
        u: (0..T)
            .map(|k| std::array::from_fn(|i| z[ui(k, i)]))
            .collect(),
        x: (1..=T)
            .map(|k| std::array::from_fn(|i| z[xi(k, i)]))
            .collect(),
        duals,
    }
}

fn solve_ddp(x0: [f64; NX]) -> Solution<NX, NU> {
    let mut solver = Solver::new(point_mass_problem(T), Options::default()).unwrap();
    solver
        .solve(&SVector::from(x0), WarmStart::Zeros)
        .unwrap()
        .clone()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn optimum_trajectory_and_multipliers_equal_the_sparse_qp() {
    let qp = solve_qp([0.0; NX], true);
    let s = solve_ddp([0.0; NX]);
    assert!(s.converged(), "{:?}", s.status);
    assert!(
        relative(s.cost, qp.cost) < 1e-7,
        "DDP {} vs clarabel {} ({:e})",
        s.cost,
        qp.cost,
        relative(s.cost, qp.cost)
    );
    assert!(s.max_violation <= 1e-6, "violation {:e}", s.max_violation);
    let mut du: f64 = 0.0;
    let mut dx: f64 = 0.0;
    for k in 0..T {
        for i in 0..NU {
            du = du.max((s.u[k][i] - qp.u[k][i]).abs());
        }
        for i in 0..NX {
            dx = dx.max((s.x[k + 1][i] - qp.x[k][i]).abs());
        }
    }
    assert!(
        du < 1e-4 && dx < 1e-6,
        "max |Δu| = {du:e}, max |Δx| = {dx:e}"
    );
    // Multipliers of the state rows against clarabel's duals, relative to the largest.
    let largest = qp
        .duals
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // Where vx reaches 0.4 m/s exactly with ax on its bound just before, the vx row and the
    // bound are both active and their multipliers are not unique (the KKT test covers those).
    let degenerate = |k: usize, r: usize| r >= 2 && s.u[k - 1][0].abs() >= 2.0 - 1e-12;
    let mut dlambda: f64 = 0.0;
    for k in 1..=T {
        for r in (0..4).filter(|&r| !degenerate(k, r)) {
            dlambda = dlambda.max((s.multipliers_at(k)[r] - qp.duals[k - 1][r]).abs());
        }
    }
    assert!(
        dlambda < 1e-3 * largest,
        "max |Δλ| = {dlambda:e} (largest dual {largest})"
    );
}

/// The KKT conditions with the solver's multipliers: the gradient of J + Σλᵀg with respect to
/// each control (by the adjoint recursion of the dynamics) vanishes on free controls and
/// pushes outwards on clamped ones; λ ≥ 0 and λ·g = 0.
#[test]
fn kkt_conditions_hold_with_the_reported_multipliers() {
    let s = solve_ddp([0.0; NX]);
    let dynamics = point_mass_dynamics(POINT_MASS_DT);
    let (a, b) = (dynamics.a, dynamics.b);
    let goal = SVector::<f64, NX>::from(POINT_MASS_GOAL);
    let rows: Vec<SVector<f64, NX>> = ROWS.iter().map(|r| SVector::from(r.0)).collect();
    let constraint_gradient = |k: usize| -> SVector<f64, NX> {
        let mut g = SVector::zeros();
        for (r, row) in rows.iter().enumerate() {
            g += row * s.multipliers_at(k)[r];
        }
        g
    };
    let mut costate = SMatrix::<f64, NX, NX>::from_diagonal(&SVector::from(QT)) * (s.x[T] - goal)
        + constraint_gradient(T);
    let mut worst: f64 = 0.0;
    let q = SMatrix::<f64, NX, NX>::from_diagonal(&SVector::from(Q));
    for k in (0..T).rev() {
        let gradient = s.u[k] * R + b.transpose() * costate;
        for i in 0..NU {
            let (u, g) = (s.u[k][i], gradient[i]);
            let residual = if u >= 2.0 - 1e-9 {
                g.max(0.0) // at the upper bound the gradient may only point down (≤ 0)
            } else if u <= -2.0 + 1e-9 {
                (-g).max(0.0)
            } else {
                g.abs()
            };
            worst = worst.max(residual);
        }
        costate = q * (s.x[k] - goal) + a.transpose() * costate;
        if k >= 1 {
            costate += constraint_gradient(k);
        }
    }
    assert!(worst < 1e-5, "stationarity residual {worst:e}");
    for k in 0..=T {
        for r in 0..4 {
            let (lambda, g) = (s.multipliers_at(k)[r], s.constraint_values_at(k)[r]);
            assert!(lambda >= 0.0, "λ[{k}][{r}] = {lambda}");
            assert!(
                (lambda * g).abs() < 1e-7,
                "λ·g at knot {k} row {r}: {lambda} · {g}"
            );
        }
    }
}

#[test]
fn constraints_are_active_at_the_start_at_the_end_and_never() {
    let s = solve_ddp([0.0; NX]);
    let active = |k: usize, r: usize| s.multipliers_at(k)[r] > 1e-6;
    // vx ≤ 0.4 holds the mass back early on, px ≤ 0.6 and py ≤ 0.3 hold it at the end, and
    // vx ≥ −0.4 never binds.
    let vx_knots: Vec<usize> = (1..=T).filter(|&k| active(k, 2)).collect();
    assert!(
        !vx_knots.is_empty() && vx_knots[0] < 10,
        "vx ≤ 0.4 active at {vx_knots:?}"
    );
    assert!(
        active(T, 0) && active(T, 1),
        "px, py limits active at the end"
    );
    assert!(
        !active(1, 0) && !active(1, 1),
        "px, py limits inactive at the start"
    );
    assert!((1..=T).all(|k| !active(k, 3)), "vx ≥ −0.4 never active");
    assert!((s.x[T][0] - 0.6).abs() < 1e-6 && (s.x[T][1] - 0.3).abs() < 1e-6);

    // A limit that never binds changes nothing: the bench problem without state rows and
    // with a far-away range equals the box-only QP.
    let loose = Problem::new(
        point_mass_dynamics(POINT_MASS_DT),
        point_mass_problem(T).cost().clone(),
        T,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([2.0, 2.0])))
    .with_constraint(
        "far range",
        Knots::States,
        LinearRows::state_range(0, -10.0, 10.0),
    );
    let mut solver = Solver::new(loose, Options::default()).unwrap();
    let loose = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    let qp = solve_qp([0.0; NX], false);
    assert!(loose.converged());
    assert!(
        relative(loose.cost, qp.cost) < 1e-7,
        "{} vs {}",
        loose.cost,
        qp.cost
    );
    assert!(loose.multipliers.iter().all(|l| *l == 0.0));
    assert_eq!(loose.max_violation, 0.0);
}

#[test]
fn an_infeasible_start_is_a_clear_error_and_keeps_the_last_trajectory() {
    // vx(0) = 1 m/s: with |ax| ≤ 2 m/s², vx(1) ≥ 0.9 m/s > 0.4 m/s.
    let mut solver = Solver::new(point_mass_problem(T), Options::default()).unwrap();
    let error = solver
        .solve(&SVector::from([0.0, 0.0, 1.0, 0.0]), WarmStart::Zeros)
        .unwrap_err();
    match &error {
        SolveError::Infeasible {
            constraint,
            knot,
            row,
            max_violation,
            ..
        } => {
            assert_eq!(constraint, "state limits");
            assert_eq!((*knot, *row), (1, 2), "{error}");
            // The least violation possible at knot 1 is 0.9 − 0.4 = 0.5 m/s.
            assert!((max_violation - 0.5).abs() < 1e-3, "{error}");
        }
        other => panic!("expected Infeasible, got {other}"),
    }
    assert!(error.to_string().contains("state limits"));
    let s = solver.solution();
    assert!(s.x.iter().flatten().all(|v| v.is_finite()));
    assert!((s.x[1][2] - 0.9).abs() < 1e-3, "vx(1) = {}", s.x[1][2]);
    assert!((s.max_violation - 0.5).abs() < 1e-3);
}

#[test]
fn mpc_shifts_the_multipliers_with_the_trajectory() {
    let mut mpc = sinew::ddp::Mpc::new(point_mass_problem(T), Options::default(), 3).unwrap();
    let before = mpc.initialize(0.0, &SVector::zeros()).unwrap().clone();
    // One knot later from the predicted state: the early knots keep their multipliers, one
    // knot earlier (vx ≤ 0.4 binds on knots 5…27 from the start).
    mpc.update(POINT_MASS_DT, &before.x[1]).unwrap();
    let after = mpc.solution();
    let largest = before
        .multipliers
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 1..20 {
        let (old, new) = (before.multipliers_at(k + 1)[2], after.multipliers_at(k)[2]);
        assert!(
            (old - new).abs() < 1e-3 * largest,
            "vx multiplier at knot {k}: {new} after the shift, {old} before"
        );
    }
    assert!(after.max_violation < 1e-6, "{:e}", after.max_violation);
}
