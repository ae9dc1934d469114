//! The examples' state limits hold on the true plant in closed loop: the paper's two-rate MPC
//! (`sinew::executor::two_rate`: 100 knots at 1 kHz, board feedback at 5 kHz, Kalman filter, the simulated
//! plant at 20 kHz with quantised encoders and current noise) with a spring-deflection and a
//! motor-speed limit as path constraints keeps the plant's true |θm/R − q| and |ωm| within the
//! limits (the MPC tightens them by `LIMIT_MARGIN`, see `docs/constraints.md`), while the same
//! run without limits exceeds both by more than 20 %.

use sinew::actuators::{tasks, ScrewCableSea};
use sinew::executor::two_rate;
use sinew::executor::{PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;

const STEP: f64 = 0.5; // rad
const STEP_TIME: f64 = 0.05; // s
const DURATION: f64 = 0.4; // s
const SEED: u64 = 7;
const DEFLECTION_LIMIT: f64 = 5e-4; // rad
const SPEED_LIMIT: f64 = 80.0; // rad/s

/// (max |θm/R − q| (rad), max |ωm| (rad/s)) of the true plant over a step run.
fn peaks(limits: two_rate::StateLimits) -> (f64, f64) {
    let nominal = ScrewCableSea::paper();
    let mut linear = nominal;
    linear.parameters.coulomb_friction = 0.0;
    let sim = SimConfig {
        seed: SEED,
        ..SimConfig::default()
    };
    let p = nominal.parameters;
    let estimator = two_rate::estimator(linear, p.reduction, p.stiffness, &sim).unwrap();
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([STEP]),
        step_knot: (STEP_TIME / two_rate::MPC_DT).round() as usize,
    };
    let (mut deflection, mut speed) = (0.0_f64, 0.0_f64);
    let stats = two_rate::run_two_rate_limited(
        nominal,
        estimator,
        SimBackend::new(nominal, sim),
        tasks::position(&nominal, reference),
        p.current_limit,
        PolicyTerms::BOTH,
        DURATION,
        limits,
        |_, backend| {
            let x = backend.true_state();
            deflection = deflection.max((x[0] / p.reduction - x[2]).abs());
            speed = speed.max(x[1].abs());
        },
    )
    .unwrap();
    assert_eq!(stats.mpc_errors, 0);
    (deflection, speed)
}

#[test]
fn deflection_and_motor_speed_limits_hold_on_the_true_plant() {
    let reduction = ScrewCableSea::paper().parameters.reduction;
    let (free_deflection, free_speed) = peaks(two_rate::StateLimits {
        reduction,
        ..two_rate::StateLimits::default()
    });
    let (deflection, speed) = peaks(two_rate::StateLimits {
        reduction,
        deflection_rad: Some(DEFLECTION_LIMIT),
        motor_speed_rad_s: Some(SPEED_LIMIT),
    });
    eprintln!(
        "free {free_deflection:e} rad {free_speed} rad/s; limited {deflection:e} rad {speed} rad/s"
    );
    assert!(free_deflection > 1.2 * DEFLECTION_LIMIT && free_speed > 1.2 * SPEED_LIMIT);
    assert!(
        deflection <= DEFLECTION_LIMIT,
        "deflection {deflection} rad"
    );
    assert!(speed <= SPEED_LIMIT, "motor speed {speed} rad/s");
}
