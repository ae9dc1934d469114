//! The augmented-Lagrangian DDP against CasADi + IPOPT (exact Hessian, tol 1e-10) on the same
//! transcriptions (`bench-compare/ipopt_reference.py` wrote the reference data): actuator B with
//! a spring-deflection limit, and the unicycle with a nonlinear control-norm limit.

use sinew::prelude::*;
use sinew_cli::benchmarks::{actuator_b_deflection_problem, unicycle_problem, UNICYCLE_X0};

fn reference(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn actuator_b_with_a_deflection_limit_matches_ipopt() {
    let data = reference(include_str!(
        "../bench-compare/reference/actuator_b_deflection_ipopt.json"
    ));
    let limit = data["deflection_limit_rad"].as_f64().unwrap();
    let horizon = data["horizon"].as_u64().unwrap() as usize;
    let mut solver = Solver::new(
        actuator_b_deflection_problem(horizon, limit),
        Options::default(),
    )
    .unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    let optimum = data["cost"].as_f64().unwrap();
    assert!(s.converged(), "{:?}", s.status);
    assert!(
        relative(s.cost, optimum) < 1e-6,
        "Sinew {} vs IPOPT {optimum}",
        s.cost
    );
    assert!(
        s.max_violation <= 1e-6,
        "violation {:e} rad",
        s.max_violation
    );
    let peak =
        s.x.iter()
            .skip(1)
            .map(|x| (x[0] / 96.1 - x[2]).abs())
            .fold(0.0, f64::max);
    assert!(
        peak <= limit + 1e-6 && peak > limit - 1e-6,
        "peak deflection {peak}"
    );
    let xs = data["x"].as_array().unwrap();
    let dq = (0..=horizon)
        .map(|k| (s.x[k][2] - xs[k][2].as_f64().unwrap()).abs())
        .fold(0.0, f64::max);
    assert!(dq < 1e-5, "max |Δq| = {dq} rad");
}

/// ‖u‖² ≤ 4 on every knot (nonlinear, through AD).
#[derive(Debug)]
struct ControlNorm(f64);

impl ConstraintFunction<3, 2, 1> for ControlNorm {
    fn value<S: Scalar>(&self, _x: &SVector<S, 3>, u: &SVector<S, 2>) -> SVector<S, 1> {
        SVector::from([u[0] * u[0] + u[1] * u[1] - self.0 * self.0])
    }
}

#[test]
fn unicycle_with_a_nonlinear_control_norm_limit_matches_ipopt() {
    let data = reference(include_str!(
        "../bench-compare/reference/unicycle_control_norm_ipopt.json"
    ));
    let horizon = data["horizon"].as_u64().unwrap() as usize;
    let limit = data["control_norm_limit"].as_f64().unwrap();
    for mode in [Mode::IterativeLqr, Mode::FullDdp] {
        let problem = unicycle_problem(horizon, false).with_constraint(
            "control norm",
            Knots::Controls,
            Nonlinear::new(ControlNorm(limit), ConstraintKind::Inequality),
        );
        let options = Options {
            mode,
            ..Options::default()
        };
        let mut solver = Solver::new(problem, options).unwrap();
        let s = solver
            .solve(&SVector::from(UNICYCLE_X0), WarmStart::Zeros)
            .unwrap();
        let optimum = data["cost"].as_f64().unwrap();
        assert!(s.converged(), "{mode:?}: {:?}", s.status);
        assert!(
            relative(s.cost, optimum) < 1e-6,
            "{mode:?}: Sinew {} vs IPOPT {optimum}",
            s.cost
        );
        assert!(s.max_violation <= 1e-6);
        let us = data["u"].as_array().unwrap();
        for (k, u) in us.iter().enumerate() {
            for i in 0..2 {
                let d = (s.u[k][i] - u[i].as_f64().unwrap()).abs();
                assert!(d < 1e-4, "{mode:?}: u[{k}][{i}] differs by {d}");
            }
        }
    }
}
