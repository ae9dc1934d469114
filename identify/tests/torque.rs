//! Online torque estimation (paper Fig. 7) on static load points: each estimator against the
//! known τ_ext of hanging masses, on data where the spring estimate is biased and the current
//! one noisy.

use sinew_actuators::effects::AsymmetricStiffness;
use sinew_actuators::{Effects, ScrewCableSea};
use sinew_identify::torque::{
    current_torque_estimate, spring_torque_estimate, static_load_measurements,
    FusedTorqueEstimator, FusionNoise, StaticLoad, StaticLoadSensors,
};
use sinew_identify::SensorModel;

fn loads() -> Vec<StaticLoad> {
    let mut loads = Vec::new();
    for (i, mass) in [0.5, 1.0, 2.0, 4.0].into_iter().enumerate() {
        for q in [-0.6, 0.3, 0.9] {
            let q: f64 = q + 0.05 * i as f64;
            loads.push(StaticLoad {
                q,
                external_torque: -mass * 9.81 * 0.3 * q.sin(),
            });
        }
    }
    loads
}

/// Exact on exact data: with the true model and ideal sensors both estimators give τ_ext.
#[test]
fn both_estimators_are_exact_with_the_true_model_and_ideal_sensors() {
    let truth = ScrewCableSea::paper()
        .with_effects(Effects {
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: 100.0,
            }),
            ..Effects::default()
        })
        .unwrap();
    let ideal = StaticLoadSensors {
        sensors: SensorModel {
            motor_encoder_counts: u32::MAX,
            joint_encoder_counts: u32::MAX,
            current_noise: 0.0,
        },
        joint_encoder_offset: 0.0,
    };
    for (tau, m) in static_load_measurements(&truth, &loads(), 1, &ideal, 1) {
        assert!((spring_torque_estimate(&truth, &m) - tau).abs() < 1e-4 * tau.abs().max(1.0));
        assert!((current_torque_estimate(&truth, &m) - tau).abs() < 1e-4 * tau.abs().max(1.0));
    }
}

#[test]
fn the_fused_estimate_beats_both_on_noisy_biased_data() {
    // The truth: cables of different stiffness (the paper's §4.1 defect) and a joint encoder
    // mounted 0.5 mrad off; the estimators know only the nominal model.
    let nominal = ScrewCableSea::paper();
    let truth = nominal
        .with_effects(Effects {
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: 0.2 * nominal.parameters.stiffness,
            }),
            ..Effects::default()
        })
        .unwrap();
    let sensors = StaticLoadSensors {
        sensors: SensorModel {
            motor_encoder_counts: 1 << 16,
            joint_encoder_counts: 1 << 18,
            current_noise: 0.05,
        },
        joint_encoder_offset: 5e-4,
    };
    let samples = 2000; // 2 s per point at 1 kHz
    let data = static_load_measurements(&truth, &loads(), samples, &sensors, 3);
    let noise = FusionNoise {
        spring: 0.005,
        current: 0.25,
        torque_rate: 20.0,
        bias_rate: 1.0,
    };
    let mut fused = FusedTorqueEstimator::new(noise, 1e-3);
    let (mut spring_sq, mut current_sq, mut fused_sq, mut count) = (0.0, 0.0, 0.0, 0);
    for (k, (tau, m)) in data.iter().enumerate() {
        let spring = spring_torque_estimate(&nominal, m);
        let current = current_torque_estimate(&nominal, m);
        let estimate = fused.update(spring, current);
        // Static measurements: the last three quarters of each point.
        if k % samples >= samples / 4 {
            spring_sq += (spring - tau).powi(2);
            current_sq += (current - tau).powi(2);
            fused_sq += (estimate - tau).powi(2);
            count += 1;
        }
    }
    let rmse = |sq: f64| (sq / count as f64).sqrt();
    let (spring, current, fused) = (rmse(spring_sq), rmse(current_sq), rmse(fused_sq));
    // The two single estimators err as the data say: a bias of k·offset (0.29 N·m) plus the
    // asymmetry; the current one by R·μK_T·σ_i = 0.23 N·m of noise.
    let current_noise = 96.1 * 0.78 * 60.3e-3 * 0.05;
    assert!(
        (current - current_noise).abs() < 0.1 * current_noise,
        "current {current}"
    );
    assert!(spring > 0.29, "spring {spring}");
    assert!(
        fused < 0.5 * spring.min(current),
        "fused {fused}, spring {spring}, current {current}"
    );
}
