//! Parameters recovered from logs simulated with known parameters: 20 % away from
//! the `paper` preset, noise and quantisation on, the paper's PID bench with a known τ_ext.

use sinew_actuators::{ScrewCableParameter, ScrewCableSea};
use sinew_identify::{default_free_parameters, fit, simulate_bench, BenchConfig, FitOptions};

/// The paper preset with every free parameter moved ±20 % (alternating).
fn start_from(truth: &ScrewCableSea, free: &[ScrewCableParameter]) -> ScrewCableSea {
    let mut start = *truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 { 1.2 } else { 0.8 };
        start
            .set_parameter(p, truth.parameter(p).unwrap() * factor)
            .unwrap();
    }
    start
}

fn log(truth: &ScrewCableSea, seed: u64) -> sinew_identify::BenchLog {
    let config = BenchConfig {
        duration: 4.0,
        seed,
        ..BenchConfig::default()
    };
    assert!(config.current_noise > 0.0 && config.motor_encoder_counts > 0);
    simulate_bench(truth, &config).unwrap()
}

#[test]
fn every_identifiable_parameter_is_recovered_within_5_percent_with_consistent_errors() {
    let truth = ScrewCableSea::paper();
    let free = default_free_parameters(&truth);
    assert_eq!(
        free.len(),
        7,
        "J_M, J_L, k, d_M, d_L, C_f, K_T (R and μ fixed)"
    );
    let start = start_from(&truth, &free);
    let result = fit(&start, &log(&truth, 7), &free, &FitOptions::default()).unwrap();
    let report = &result.report;
    assert!(report.converged, "{:?}", report.warnings);
    for estimate in report.parameters.iter().filter(|e| e.free) {
        let p = ScrewCableParameter::from_name(estimate.name).unwrap();
        let true_value = truth.parameter(p).unwrap();
        let error = estimate.value - true_value;
        assert!(
            error.abs() < 0.05 * true_value.abs(),
            "{}: {} vs truth {true_value} ({:+.2} %)",
            estimate.name,
            estimate.value,
            100.0 * error / true_value
        );
        // The standard error is consistent with the actual error: the error lies within
        // 4 σ, and σ is not a uselessly wide bound (at most 5× the 5 % tolerance / 4).
        assert!(
            error.abs() < 4.0 * estimate.standard_error,
            "{}: error {error:.3e} vs standard error {:.3e}",
            estimate.name,
            estimate.standard_error
        );
        assert!(estimate.relative_standard_error < 0.0125 * 5.0);
    }
    // The fixed ones stay, held-out errors sit at the level of the training errors.
    assert_eq!(
        result.model.parameters.reduction,
        truth.parameters.reduction
    );
    assert!(report.heldout.samples > 0);
    assert!(report.heldout.rmse.q < 2.0 * report.training.rmse.q);
    assert!(report.heldout.rmse.theta_m < 2.0 * report.training.rmse.theta_m);
    // Training error at the noise floor of this bench: the joint-encoder quantum
    // 2π/2^18 = 2.4e-5 rad, and a fraction of a motor-encoder count per θm.
    assert!(report.training.rmse.q < 2.4e-5, "{:?}", report.training);
}

#[test]
fn efficiency_and_torque_constant_are_not_both_fitted_their_product_is() {
    let truth = ScrewCableSea::paper();
    let mut free = default_free_parameters(&truth);
    free.push(ScrewCableParameter::Efficiency);
    let start = start_from(&truth, &free);
    let result = fit(&start, &log(&truth, 8), &free, &FitOptions::default()).unwrap();
    let report = &result.report;
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("μ·K_T") && w.contains("cannot both be fitted")),
        "{:?}",
        report.warnings
    );
    assert!(!report.free_parameters.contains(&"efficiency"));
    assert_eq!(
        result.model.parameters.efficiency,
        start.parameters.efficiency
    );
    let true_gain = truth.parameters.efficiency * truth.parameters.torque_constant;
    let gain = report.motor_torque_gain;
    assert!(
        (gain.value - true_gain).abs() < 0.05 * true_gain,
        "{gain:?} vs {true_gain}"
    );
    assert!((gain.value - true_gain).abs() < 4.0 * gain.standard_error);
}
