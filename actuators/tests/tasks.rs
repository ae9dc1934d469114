//! The task costs: analytic derivatives against central finite differences (exact for these
//! quadratics), and DDP position and torque control of the screw-cable actuator reaching the
//! references, as the physics says it can.

use nalgebra::SVector;
use sinew_actuators::{load_reference_csv, tasks, ReferenceError, ScrewCableSea};
use sinew_costs::{Cost, CostDerivatives, Reference, StepReference, TerminalDerivatives};
use sinew_ddp::{ControlBounds, Options, Problem, Solver, WarmStart};
use sinew_dynamics::{Discretized, Rk4};

fn central_gradient(f: impl Fn(&SVector<f64, 4>) -> f64, x: &SVector<f64, 4>) -> SVector<f64, 4> {
    SVector::from_fn(|i, _| {
        let h = 1e-3;
        let (mut p, mut m) = (*x, *x);
        p[i] += h;
        m[i] -= h;
        (f(&p) - f(&m)) / (2.0 * h)
    })
}

#[test]
fn task_derivatives_equal_finite_differences() {
    let sea = ScrewCableSea::paper();
    let step = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([2.0]),
        step_knot: 5,
    };
    let x = SVector::from([12.0, 30.0, 0.1, -0.4]);
    let u = SVector::from([3.0]);
    for task in [tasks::position(&sea, step), tasks::torque(&sea, step)] {
        for k in [0, 7] {
            let mut d = CostDerivatives::default();
            task.running_derivatives(k, &x, &u, &mut d);
            assert!((d.value - task.running(k, &x, &u)).abs() < 1e-9);
            let g = central_gradient(|x| task.running(k, x, &u), &x);
            assert!(
                (d.l_x - g).amax() < 1e-6 * g.amax().max(1.0),
                "{} vs {}",
                d.l_x,
                g
            );
            let hessian_column = central_gradient(
                |x| {
                    let mut dd = CostDerivatives::default();
                    task.running_derivatives(k, x, &u, &mut dd);
                    dd.l_x[2]
                },
                &x,
            );
            assert!(
                (d.l_xx.row(2).transpose() - hessian_column).amax() < 1e-6 * d.l_xx.amax().max(1.0)
            );
            let du = (task.running(k, &x, &(u + SVector::from([1e-3])))
                - task.running(k, &x, &(u - SVector::from([1e-3]))))
                / 2e-3;
            assert!((d.l_u[0] - du).abs() < 1e-6 * du.abs().max(1.0));
        }
        for k in [4, 20] {
            let mut t = TerminalDerivatives::default();
            task.terminal_derivatives(k, &x, &mut t);
            let g = central_gradient(|x| task.terminal(k, x), &x);
            assert!((t.l_x - g).amax() < 1e-6 * g.amax().max(1.0));
            assert!((t.value - task.terminal(k, &x)).abs() < 1e-9);
        }
    }
}

/// RK4 at 1 ms with 4 sub-steps: the smooth friction's slope C_f·c/J_M = 7246 /s needs
/// h < 2.8/7246 s for RK4 stability (docs/reference.md §1: the bench mode is stiff at 1 ms).
fn plant(sea: ScrewCableSea) -> Discretized<ScrewCableSea, Rk4> {
    Discretized::new(sea, Rk4, 1e-3).with_substeps(4)
}

#[test]
fn position_control_reaches_a_step_within_the_motor_speed_limit() {
    let sea = ScrewCableSea::paper();
    // Top joint speed at 10 A: (μK_T·10 − C_f)/d_M / R = 1.28 rad/s, so 0.5 rad takes ≥ 0.39 s.
    let horizon = 600;
    let problem = Problem::new(
        plant(sea),
        tasks::position(&sea, SVector::from([0.5])),
        horizon,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([sea
        .parameters
        .current_limit])));
    let mut solver = Solver::new(problem, Options::default()).unwrap();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);
    let end = s.x[horizon];
    assert!((end[2] - 0.5).abs() < 5e-3, "q_T = {}", end[2]);
    assert!(end[3].abs() < 0.05, "q̇_T = {}", end[3]);
    assert!(s.max_abs_control() <= 10.0);
    // The step is fast: the current saturates at the start.
    assert_eq!(s.u[0][0], 10.0);
    // Not reachable faster than the speed limit allows.
    let q_at_0_3_s = s.x[300][2];
    assert!(q_at_0_3_s < 1.28 * 0.3 + 1e-3, "q(0.3 s) = {q_at_0_3_s}");
}

#[test]
fn torque_control_holds_a_spring_torque_against_a_hanging_load() {
    // romeo_code has no Coulomb friction: with the paper's C_f = 0.1 N·m > τ_s/R the screw
    // itself holds the load (creeping through the smooth sign) and the optimum needs no current.
    let mut sea = ScrewCableSea::romeo_code();
    sea.external_torque = -2.0; // N·m, a hanging mass pulling the joint down
    let horizon = 300;
    let reference = SVector::from([2.0]);
    let problem = Problem::new(plant(sea), tasks::torque(&sea, reference), horizon).with_bounds(
        ControlBounds::symmetric(SVector::from([sea.parameters.current_limit])),
    );
    let mut solver = Solver::new(problem, Options::default()).unwrap();
    // Start at rest with the load resting on a stop: no spring torque yet.
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
    assert!(s.converged(), "{:?}", s.status);
    let end = s.x[horizon];
    let spring = sea.spring_torque(sea.spring_deflection(end[0], end[2]));
    assert!((spring - 2.0).abs() < 0.02, "τ_s(T) = {spring} N·m");
    // At equilibrium the current balances the spring through the reduction (eq. 1a at rest,
    // friction vanishing with the smooth sign at zero speed): i = τ_s / (R μ K_T).
    let p = &sea.parameters;
    let holding = 2.0 / (p.reduction * p.efficiency * p.torque_constant);
    // (Read mid-horizon: the last knots save effort because their effect comes after T.)
    let i = s.u[200][0];
    assert!(
        (i - holding).abs() < 0.05 * holding,
        "i = {i} A vs {holding} A"
    );
}

#[test]
fn csv_references_interpolate_and_report_bad_lines() {
    let dir = std::env::temp_dir().join(format!("sinew-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("ref.csv");
    std::fs::write(
        &good,
        "# a ramp\nt,q_ref,other\n0.0,0.0,9\n0.010,1.0,9\n0.020,1.0,9\n",
    )
    .unwrap();
    let r = load_reference_csv(&good, "q_ref", 0.0025).unwrap();
    assert_eq!(r.samples.len(), 9);
    assert!((r.at(1)[0] - 0.25).abs() < 1e-12);
    assert!((r.at(4)[0] - 1.0).abs() < 1e-12);
    assert!((r.at(100)[0] - 1.0).abs() < 1e-12); // holds the last value

    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,q_ref\n0.0,0.0\n0.1,abc\n").unwrap();
    let err = load_reference_csv(&bad, "q_ref", 0.01).unwrap_err();
    assert!(
        matches!(err, ReferenceError::BadNumber { line: 3, ref column, .. } if column == "q_ref")
    );
    assert!(
        err.to_string().contains("bad.csv")
            && err.to_string().contains("line 3")
            && err.to_string().contains("abc")
    );

    std::fs::write(&bad, "t,q_ref\n0.0,0.0\n0.0,1.0\n").unwrap();
    assert!(matches!(
        load_reference_csv(&bad, "q_ref", 0.01),
        Err(ReferenceError::NonIncreasingTime { line: 3, .. })
    ));
    assert!(matches!(
        load_reference_csv(&good, "tau_ref", 0.01),
        Err(ReferenceError::MissingColumn { line: 2, .. })
    ));
    std::fs::write(&bad, "t,q_ref\n0.0,NaN\n0.1,1.0\n").unwrap();
    assert!(matches!(
        load_reference_csv(&bad, "q_ref", 0.01),
        Err(ReferenceError::BadNumber { line: 2, .. })
    ));
    std::fs::write(&bad, "t,q_ref\n0.0,1.0\n").unwrap();
    assert!(matches!(
        load_reference_csv(&bad, "q_ref", 0.01),
        Err(ReferenceError::TooShort { found: 1, .. })
    ));
    assert!(matches!(
        load_reference_csv(dir.join("missing.csv"), "q_ref", 0.01),
        Err(ReferenceError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn tasks_read_the_reference_at_the_absolute_knot_they_are_given() {
    // Truth: the same task on the constant reference the step holds at that knot, running
    // and terminal, on both sides of the step (knot 30).
    let sea = ScrewCableSea::paper();
    let (before, after) = (SVector::from([0.0]), SVector::from([1.0]));
    let step = StepReference {
        before,
        after,
        step_knot: 30,
    };
    let x = SVector::from([5.0, 1.0, 0.2, 0.1]);
    let u = SVector::from([1.0]);
    for make in [
        tasks::position::<StepReference<1>>,
        tasks::torque::<StepReference<1>>,
    ] {
        let task = make(&sea, step);
        let constant = |value| StepReference {
            before: value,
            after: value,
            step_knot: 0,
        };
        let (held_before, held_after) = (make(&sea, constant(before)), make(&sea, constant(after)));
        for k in [0, 29, 30, 45] {
            let held = if k < 30 { &held_before } else { &held_after };
            assert_eq!(task.running(k, &x, &u), held.running(k, &x, &u), "knot {k}");
            assert_eq!(task.terminal(k, &x), held.terminal(k, &x), "knot {k}");
        }
        assert_ne!(task.terminal(29, &x), task.terminal(30, &x));
    }
}

#[test]
fn mckibben_torque_task_gradient_is_the_chain_rule_through_the_muscle_forces() {
    use sinew_actuators::{tasks::McKibbenTorqueTracking, McKibbenPair};
    let pair = McKibbenPair::preset();
    let task = McKibbenTorqueTracking::new(pair, SVector::from([3.0]));
    let (x, u) = (
        SVector::from([1.7, 0.3, 0.26e6, 0.12e6]),
        SVector::from([0.3e6, 0.1e6]),
    );
    let mut d = CostDerivatives::default();
    task.running_derivatives(0, &x, &u, &mut d);
    // Independent truth: l = w(τ − 3)² + Σ w_u u², ∂τ/∂P₁ = F₁/P₁·R, ∂τ/∂P₂ = −F₂/P₂·R (the
    // force is linear in the pressure), ∂τ/∂θ by a central difference of joint_torque.
    let (e1, e2) = pair.contractions(x[0]);
    let r = pair.parameters().pulley_radius;
    let error = pair.joint_torque(&x) - 3.0;
    let w = task.weights.tracking;
    let h = 1e-6;
    let dtau_dtheta = (pair.joint_torque(&SVector::from([x[0] + h, x[1], x[2], x[3]]))
        - pair.joint_torque(&SVector::from([x[0] - h, x[1], x[2], x[3]])))
        / (2.0 * h);
    let expected = SVector::from([
        2.0 * w * error * dtau_dtheta,
        0.0,
        2.0 * w * error * pair.muscle_force(x[2], e1) / x[2] * r,
        -2.0 * w * error * pair.muscle_force(x[3], e2) / x[3] * r,
    ]);
    for i in 0..4 {
        let scale = expected[i].abs().max(1e-12);
        assert!(
            (d.l_x[i] - expected[i]).abs() / scale < 1e-6,
            "l_x[{i}] = {} vs {}",
            d.l_x[i],
            expected[i]
        );
    }
    assert!((d.l_u[0] - 2.0 * task.weights.effort[0] * u[0]).abs() < 1e-15);
    assert!((d.value - (w * error * error + 1e-12 * (u[0] * u[0] + u[1] * u[1]))).abs() < 1e-9);
}
