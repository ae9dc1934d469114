//! The closed-loop claims on the paper's actuator, with the examples' own set-up
//! (`sinew::executor::two_rate`: MPC at 1 kHz on 100 knots, board feedback at 5 kHz, Kalman filter, the
//! simulated plant at 20 kHz with quantised encoders and current noise):
//! - the ideal plant reaches a 0.5 rad step with at most 2 % overshoot and under 1 mrad of
//!   steady-state error;
//! - on a plant whose parameters are biased by up to ±50 % (seeded), feedforward + feedback has
//!   a lower integrated tracking error than feedforward alone and than feedback alone (Fig. 8).

use sinew::actuators::{tasks, ScrewCableSea};
use sinew::executor::two_rate;
use sinew::executor::{PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;

const STEP: f64 = 0.5; // rad
const STEP_TIME: f64 = 0.05; // s
const DURATION: f64 = 0.8; // s
const SEED: u64 = 7;

fn step_run(plant: ScrewCableSea, terms: PolicyTerms) -> two_rate::StepMetrics {
    let nominal = ScrewCableSea::paper();
    let mut linear = nominal;
    linear.parameters.coulomb_friction = 0.0; // the filter's linear model: friction as noise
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
    let (mut time, mut q) = (Vec::new(), Vec::new());
    let stats = two_rate::run_two_rate(
        nominal,
        estimator,
        SimBackend::new(plant, sim),
        tasks::position(&nominal, reference),
        p.current_limit,
        terms,
        DURATION,
        |sample, backend| {
            time.push(sample.time);
            q.push(backend.true_state()[2]);
        },
    )
    .unwrap();
    assert_eq!(stats.mpc_errors, 0);
    two_rate::step_metrics(&time, &q, STEP, STEP_TIME)
}

#[test]
fn the_ideal_plant_reaches_the_step_without_overshoot_or_offset() {
    let m = step_run(ScrewCableSea::paper(), PolicyTerms::BOTH);
    assert!(m.overshoot_pct <= 2.0, "overshoot {} %", m.overshoot_pct);
    assert!(
        m.steady_state_error < 1e-3,
        "steady-state error {} rad",
        m.steady_state_error
    );
    assert!(m.settling_time_s.is_some_and(|t| t < 0.6));
}

#[test]
fn on_a_biased_plant_feedforward_plus_feedback_beats_either_alone() {
    let nominal = ScrewCableSea::paper();
    let biased = two_rate::biased_screw_cable(&nominal, &mut two_rate::Bias::new(SEED, 0.5));
    let iae = |feedforward, feedback| {
        step_run(
            biased,
            PolicyTerms {
                feedforward,
                feedback,
            },
        )
        .integrated_abs_error
    };
    let (both, ff, fb) = (iae(true, true), iae(true, false), iae(false, true));
    assert!(
        both < ff && both < fb,
        "IAE ff+fb {both}, ff {ff}, fb {fb} rad·s"
    );
}
