//! The generic fit on a model written here, not in the library: a voltage-driven DC motor
//! with an inertia load and a gravity arm, continuous in time and integrated by RK4 inside
//! `step`. Simulated logs with irregular sampling are made by the model itself; the fit must
//! recover every parameter from a start 30 % off.

use std::path::PathBuf;

use nalgebra::SVector;
use sinew_dynamics::Scalar;
use sinew_identify::generic_fit::{evaluate_model, fit_model, simulate, GenericFitOptions};
use sinew_identify::model::{
    rk4, ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec,
};
use sinew_identify::named_log::SignalLog;

/// x = [q (rad), v (rad/s)], u = [voltage (V)]; θ = [k (N·m/V), J (kg·m²), b (N·m·s/rad),
/// m·g·l (N·m)]; per-log constant: a payload inertia (kg·m²).
struct MotorArm;

const fn info(name: &'static str, unit: &'static str, lower: f64, upper: f64) -> ParameterInfo {
    ParameterInfo {
        name,
        unit,
        lower,
        upper,
        start: 1.0,
        sign: Sign::Positive,
        effect: "nominal",
    }
}

impl Parametric<2, 1> for MotorArm {
    fn name(&self) -> &str {
        "motor-arm"
    }
    fn parameters(&self) -> Vec<ParameterInfo> {
        vec![
            info("gain", "N·m/V", 0.01, 10.0),
            info("inertia", "kg·m²", 1e-4, 1.0),
            info("damping", "N·m·s/rad", 1e-4, 1.0),
            info("gravity", "N·m", 0.0, 10.0),
        ]
    }
    fn signals(&self) -> &[SignalSpec] {
        &[
            SignalSpec {
                name: "voltage",
                default_column: "voltage",
                role: SignalRole::Input,
                unit: "V",
            },
            SignalSpec {
                name: "q",
                default_column: "q",
                role: SignalRole::Output,
                unit: "rad",
            },
        ]
    }
    fn constants(&self) -> &[ConstantSpec] {
        &[ConstantSpec {
            key: "payload",
            unit: "kg·m²",
            description: "payload inertia",
        }]
    }
    fn initial_state(&self, _c: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 2> {
        SVector::from([y0[0], 0.0])
    }
    fn step<S: Scalar>(
        &self,
        theta: &[S],
        constants: &[f64],
        x: &SVector<S, 2>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 2> {
        let inertia = theta[1] + constants[0];
        let f = |x: &SVector<S, 2>| {
            let torque = theta[0] * u[0] - theta[2] * x[1] - theta[3] * x[0].sin();
            SVector::from([x[1], torque / inertia])
        };
        // Two RK4 sub-steps per sampling interval.
        let half = rk4(f, x, 0.5 * dt);
        rk4(f, &half, 0.5 * dt)
    }
    fn output<S: Scalar>(&self, x: &SVector<S, 2>) -> SVector<S, 1> {
        SVector::from([x[0]])
    }
}

const TRUTH: [f64; 4] = [0.8, 0.02, 0.05, 0.6];

/// A log made by the model itself with the true parameters: irregular steps (3–6 ms), a
/// multisine voltage, its own payload.
fn simulated(payload: f64, phase: f64) -> SignalLog {
    let n = 1200;
    let mut t = vec![0.0];
    for k in 1..n {
        t.push(t[k - 1] + 0.003 + 0.003 * ((k as f64 * 0.7).sin() * 0.5 + 0.5));
    }
    let u: Vec<Vec<f64>> = t
        .iter()
        .map(|&t| {
            vec![
                0.3 * (2.0 * t + phase).sin()
                    + 0.15 * (7.0 * t).sin()
                    + if (t * 0.5).fract() < 0.5 { 0.1 } else { -0.1 },
            ]
        })
        .collect();
    let mut log = SignalLog {
        file: PathBuf::from(format!("simulated_{payload}.csv")),
        t,
        u,
        y: vec![vec![0.1]; n],
        constants: vec![payload],
    };
    let y = simulate(&MotorArm, &TRUTH, &log).unwrap();
    log.y = y.iter().map(|y| vec![y[0]]).collect();
    log
}

#[test]
fn a_model_written_elsewhere_is_identified_from_several_logs_within_2_percent() {
    let logs = vec![simulated(0.0, 0.0), simulated(0.03, 1.0)];
    let start: Vec<f64> = TRUTH.iter().map(|v| v * 1.3).collect();
    let fit = fit_model(&MotorArm, &logs, &start, &GenericFitOptions::default()).unwrap();
    for (p, truth) in fit.parameters.iter().zip(TRUTH) {
        let error = (p.value - truth).abs() / truth;
        assert!(
            error < 0.02,
            "{}: {} vs {truth} ({:.2} %), {} iterations",
            p.info.name,
            p.value,
            100.0 * error,
            fit.iterations
        );
    }
    // A held-out log with another payload is predicted.
    let held_out = simulated(0.06, 2.0);
    let score = evaluate_model(&MotorArm, &fit.theta(), &[held_out]).unwrap();
    assert!(score[0].mae < 1e-4, "{score:?}");
}

#[test]
fn a_wrong_parameter_count_or_a_start_out_of_bounds_is_an_error() {
    let logs = vec![simulated(0.0, 0.0)];
    let e = fit_model(&MotorArm, &logs, &[1.0, 1.0], &GenericFitOptions::default()).unwrap_err();
    assert!(e.to_string().contains("2 parameter values"), "{e}");
    let e = fit_model(
        &MotorArm,
        &logs,
        &[100.0, 0.02, 0.05, 0.6],
        &GenericFitOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("`gain` = 100"), "{e}");
    let e = fit_model(&MotorArm, &[], &TRUTH, &GenericFitOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no log"), "{e}");
}

#[test]
fn a_log_that_does_not_fit_the_model_is_an_error_naming_file_and_sample() {
    let good = simulated(0.0, 0.0);
    let check = |log: SignalLog, wanted: &str| {
        let e = evaluate_model(&MotorArm, &TRUTH, &[log])
            .unwrap_err()
            .to_string();
        assert!(e.contains("simulated_0.csv") && e.contains(wanted), "{e}");
        println!("{e}");
    };
    let mut log = good.clone();
    log.u[7] = vec![0.1, 0.2];
    check(log, "sample 7");
    let mut log = good.clone();
    log.y[3][0] = f64::NAN;
    check(log, "`q` = NaN");
    let mut log = good.clone();
    log.t[5] = log.t[4];
    check(log, "sample 5");
    let mut log = good.clone();
    log.constants.clear();
    check(log, "payload");
    let mut log = good.clone();
    log.y.pop();
    check(log, "output samples");
    let mut log = good;
    log.t.truncate(1);
    log.u.truncate(1);
    log.y.truncate(1);
    check(log, "1 samples");
    // The parameter count of a simulation is checked too.
    let e = simulate(&MotorArm, &[1.0], &simulated(0.0, 0.0)).unwrap_err();
    assert!(e.to_string().contains("1 parameter values"), "{e}");
}
