//! Sinew reaches the optima that crocoddyl 3.2.1 (and CasADi/fatrop) reach on the same problems
//! (`shared/anchors/results.md`; reference solutions copied to `tests/data/`).

use sinew::prelude::*;
use sinew_cli::benchmarks::{actuator_problem, lqr_problem, unicycle_problem, UNICYCLE_X0};

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn solve_unicycle(horizon: usize, boxed: bool, mode: Mode) -> Solution<3, 2> {
    let options = Options {
        mode,
        ..Options::default()
    };
    let mut solver = Solver::new(unicycle_problem(horizon, boxed), options).unwrap();
    solver
        .solve(&SVector::from(UNICYCLE_X0), WarmStart::Zeros)
        .unwrap()
        .clone()
}

#[test]
fn unicycle_t20_matches_crocoddyl() {
    for mode in [Mode::IterativeLqr, Mode::FullDdp] {
        let s = solve_unicycle(20, false, mode);
        assert!(s.converged());
        assert!(relative(s.cost, 249.5608979) < 1e-6, "{mode:?}: {}", s.cost);
        // crocoddyl's max |u| = 9.419
        assert!((s.max_abs_control() - 9.419).abs() < 1e-3);
    }
}

#[test]
fn unicycle_t100_matches_crocoddyl() {
    for mode in [Mode::IterativeLqr, Mode::FullDdp] {
        let s = solve_unicycle(100, false, mode);
        assert!(s.converged());
        assert!(relative(s.cost, 250.03932) < 1e-6, "{mode:?}: {}", s.cost);
    }
}

#[test]
fn boxed_unicycle_t20_matches_crocoddyl() {
    for mode in [Mode::IterativeLqr, Mode::FullDdp] {
        let s = solve_unicycle(20, true, mode);
        assert!(s.converged());
        assert!(relative(s.cost, 827.2740498) < 1e-6, "{mode:?}: {}", s.cost);
        assert!(s.max_abs_control() <= 1.0);
    }
}

#[test]
fn boxed_unicycle_t100_reaches_crocoddyls_best_optimum_with_full_ddp() {
    // crocoddyl BoxFDDP at th_stop = 1e-9 ends at 892.4861782 after 388 iterations.
    let s = solve_unicycle(100, true, Mode::FullDdp);
    assert!(s.converged());
    assert!(relative(s.cost, 892.4861782) < 1e-6, "{}", s.cost);
    assert!(s.iterations < 100, "{} iterations", s.iterations);
}

#[test]
fn default_lqr_matches_crocoddyl() {
    let mut solver = Solver::new(lqr_problem(100), Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged());
    assert!((s.cost - -51.0).abs() < 1e-9, "{}", s.cost);
}

#[test]
fn random_lqr_matches_crocoddyl() {
    // crocoddyl's ActionModelLQR.Random(4, 1) matrices, T = 100: cost 38.72902264.
    let data: serde_json::Value =
        serde_json::from_str(include_str!("data/lqr_random_4x1.json")).unwrap();
    let matrix = |name: &str| -> SMatrix<f64, 4, 4> {
        SMatrix::from_fn(|i, j| data[name][i][j].as_f64().unwrap())
    };
    let vector = |name: &str| -> SVector<f64, 4> {
        SVector::from_fn(|i, _| data[name][i].as_f64().unwrap())
    };
    let scalar = |name: &str| {
        data[name][0]
            .as_f64()
            .unwrap_or_else(|| data[name][0][0].as_f64().unwrap())
    };
    let dynamics = LinearDynamics::new(
        matrix("A"),
        SMatrix::<f64, 4, 1>::from_fn(|i, _| {
            data["B"][i]
                .as_f64()
                .unwrap_or_else(|| data["B"][i][0].as_f64().unwrap())
        }),
        vector("f"),
    );
    let cost = QuadraticCost::new(matrix("Q"), SMatrix::from_element(scalar("R")))
        .with_cross(SMatrix::<f64, 4, 1>::from_fn(|i, _| {
            data["N"][i]
                .as_f64()
                .unwrap_or_else(|| data["N"][i][0].as_f64().unwrap())
        }))
        .with_linear(vector("q"), SVector::from([scalar("r")]))
        .with_terminal(matrix("Q"), vector("q"));
    let mut solver = Solver::new(Problem::new(dynamics, cost, 100), Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged());
    assert!(relative(s.cost, 38.72902264) < 1e-8, "{}", s.cost);
}

#[test]
fn actuator_b_matches_crocoddyl_cost_and_trajectory() {
    let mut solver = Solver::new(actuator_problem(1000, false), Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged());
    assert!(relative(s.cost, 4483.7712558) < 1e-7, "{}", s.cost);

    let reference: serde_json::Value =
        serde_json::from_str(include_str!("data/actuator_B_BoxFDDP_solution.json")).unwrap();
    let us = reference["us"].as_array().unwrap();
    let xs = reference["xs"].as_array().unwrap();
    let mut du: f64 = 0.0;
    let mut dq: f64 = 0.0;
    for k in 0..1000 {
        du = du.max((s.u[k][0] - us[k].as_f64().unwrap()).abs());
        dq = dq.max((s.x[k][2] - xs[k][2].as_f64().unwrap()).abs());
    }
    // Solvers agree to a few mA (crocoddyl vs IPOPT: 3.2 mA) and far better in q.
    assert!(du < 1e-2, "max |Δu| = {du} A");
    assert!(dq < 1e-5, "max |Δq| = {dq} rad");
    // Saturated on knots 0–388 then leaving the bound.
    assert!(s.u[..388].iter().all(|u| u[0] == 10.0));
    assert!(s.u[400][0] < 9.0);
}

#[test]
fn actuator_c_reaches_the_best_known_optimum() {
    // fatrop / IPOPT: 891539.8059; crocoddyl BoxFDDP at 1e-9: 891539.8127.
    let mut solver = Solver::new(actuator_problem(1000, true), Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged());
    assert!(relative(s.cost, 891539.805917) < 1e-6, "{}", s.cost);
}
