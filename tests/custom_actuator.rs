//! The user-written model of `examples/custom_actuator` through the generic deployment
//! parts: its extended Kalman filter, built from the model alone, converges to the simulated
//! true state, and two-rate MPC with feedforward and feedback beats either term alone on the
//! biased plant.

#[path = "../examples/custom_actuator/main.rs"]
#[allow(dead_code)]
mod custom;

use custom::deployment::{self, FEEDBACK_DT};
use custom::identification;
use custom::joint::HarmonicDriveJoint;
use sinew::executor::{Backend, PolicyTerms, StateEstimator};
use sinew::prelude::*;

#[test]
fn the_filter_built_from_the_model_converges_to_the_true_state() {
    // The nominal plant under a current multisine, sampled by its quantised encoders with
    // current noise; the filter starts 0.1 rad and 5 rad/s off on the motor.
    let joint = HarmonicDriveJoint::preset();
    let mut sim = deployment::plant(joint, 5).unwrap();
    let mut filter = deployment::filter(joint).unwrap();
    filter
        .reset(SVector::from([0.1, 5.0, 0.0, 0.0]), SMatrix::identity())
        .unwrap();
    let mut last = SVector::zeros();
    let (mut velocity_sq, mut difference_sq, mut angle_sq, mut n) = (0.0, 0.0, 0.0, 0);
    let mut previous: Option<f64> = None;
    for k in 0..10_000 {
        let t = k as f64 * FEEDBACK_DT;
        let reading = sim.read().unwrap();
        let estimate = StateEstimator::update(&mut filter, &reading, &last);
        let truth = *sim.true_state();
        if k >= 5_000 {
            velocity_sq += (estimate[3] - truth[3]).powi(2);
            angle_sq += (estimate[2] - truth[2]).powi(2);
            if let Some(q) = previous {
                difference_sq += ((reading.outputs[1] - q) / FEEDBACK_DT - truth[3]).powi(2);
            }
            n += 1;
        }
        previous = Some(reading.outputs[1]);
        let current = 1.0 * (std::f64::consts::TAU * 2.0 * t).sin()
            + 0.5 * (std::f64::consts::TAU * 11.0 * t).sin();
        last = SVector::from([current]);
        sim.write_command(&last).unwrap();
        sim.advance_to(t + FEEDBACK_DT).unwrap();
    }
    let velocity_rms = (velocity_sq / n as f64).sqrt();
    let difference_rms = (difference_sq / n as f64).sqrt();
    let angle_rms = (angle_sq / n as f64).sqrt();
    println!(
        "custom joint EKF, last second: link velocity RMS {velocity_rms:.2e} rad/s (encoder difference {difference_rms:.2e}), link angle RMS {angle_rms:.2e} rad"
    );
    // The encoder rounds down, so the estimate sits up to one step (3.8e-4 rad) below the
    // truth; the velocity is several times better than differencing that encoder (the filter's
    // process noise is sized for a 40 % biased plant, not for this exact one).
    let step = sinew::executor::encoder_step(1 << 14);
    assert!(angle_rms < step, "{angle_rms:e}");
    assert!(
        velocity_rms < 0.2 * difference_rms,
        "{velocity_rms:e} vs {difference_rms:e}"
    );
}

#[test]
fn feedforward_and_feedback_beat_either_alone_on_the_biased_plant() {
    let joint = HarmonicDriveJoint::preset();
    let iae = |terms: PolicyTerms| {
        let (trace, stats) = deployment::deploy(joint, joint.biased(), 0.5, terms, 0.6, 1).unwrap();
        assert_eq!(stats.mpc_errors, 0);
        deployment::step_figures(&trace, 0.5).2
    };
    let ff = iae(PolicyTerms {
        feedforward: true,
        feedback: false,
    });
    let fb = iae(PolicyTerms {
        feedforward: false,
        feedback: true,
    });
    let both = iae(PolicyTerms::BOTH);
    println!("custom joint, biased plant, IAE (rad·s): ff {ff:.4}, fb {fb:.4}, ff+fb {both:.4}");
    assert!(both < ff && both < fb, "ff {ff}, fb {fb}, ff+fb {both}");
}

#[test]
fn the_user_model_is_identified_through_the_generic_fit_within_2_percent() {
    // Bench logs of the biased joint (a 4096-count motor encoder, a 2^17-count joint encoder, 2 mA current noise); K_T and N from its
    // datasheet; the fit from 20 % off, alternately above and below.
    let nominal = HarmonicDriveJoint::preset();
    let real = nominal.biased();
    let logs = identification::bench_logs(real).unwrap();
    let datasheet = real.with_identified(nominal.identified());
    let start: Vec<f64> = real
        .identified()
        .iter()
        .enumerate()
        .map(|(i, v)| v * if i % 2 == 0 { 1.2 } else { 0.8 })
        .collect();
    let fit = identification::identify(datasheet, &logs, &start).unwrap();
    for (p, truth) in fit.parameters.iter().zip(real.identified()) {
        let error = (p.value - truth) / truth;
        println!(
            "custom joint {}: {:.5e} vs {truth:.5e} {} ({:+.3} %)",
            p.info.name,
            p.value,
            p.info.unit,
            100.0 * error
        );
    }
    for (p, truth) in fit.parameters.iter().zip(real.identified()) {
        let error = (p.value - truth) / truth;
        assert!(
            error.abs() < 0.02,
            "{}: {} vs {truth}, {} iterations",
            p.info.name,
            p.value,
            fit.iterations
        );
    }
}

/// The biased joint with a flexspline that hardens, τ = k·δ + k₃·δ³: the "real" plant of the
/// diagnosis, written here as a physical cubic, independently of the effect library's
/// parameterisation.
#[derive(Clone, Copy)]
struct HardeningJoint {
    joint: HarmonicDriveJoint,
    cubic: f64,
}

impl ContinuousDynamics<4, 1> for HardeningJoint {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let p = self.joint.identified().map(S::from);
        self.joint
            .equations_with(&p, x, u[0], |d| d * d * d * self.cubic)
    }
}

/// The biased joint with a flexspline of stiffness k_neg for negative deflection (k above).
#[derive(Clone, Copy)]
struct AsymmetricJoint {
    joint: HarmonicDriveJoint,
    negative_stiffness: f64,
}

impl ContinuousDynamics<4, 1> for AsymmetricJoint {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let mut p = self.joint.identified().map(S::from);
        let deflection = x[0] * (1.0 / 100.0) - x[2]; // N = 100
        if deflection.re() < 0.0 {
            p[2] = S::from(self.negative_stiffness);
        }
        self.joint.equations(&p, x, u[0])
    }
}

/// Identifies `logs` from the datasheet joint (fit from the nominal values), then diagnoses
/// from the identified joint.
fn identify_then_diagnose(
    logs: &[sinew::identify::named_log::SignalLog],
) -> sinew::identify::generic_diagnose::ModelDiagnosis<custom::discrepancy::DiagnosedJoint> {
    let nominal = HarmonicDriveJoint::preset();
    let real = nominal.biased();
    let datasheet = real.with_identified(nominal.identified());
    let fit = identification::identify(datasheet, logs, &nominal.identified()).unwrap();
    let p: [f64; 6] = fit.theta().try_into().unwrap();
    let started = std::time::Instant::now();
    let d = custom::discrepancy::diagnose(datasheet.with_identified(p), logs).unwrap();
    println!(
        "custom joint diagnosis ({:.1} s): {:?} {:?}; held-out MAE nominal {:.3e}, final {:.3e}, floors {:.3e} + {:.3e} rad",
        started.elapsed().as_secs_f64(),
        d.verdict,
        d.effects,
        d.nominal_heldout_mae_rad,
        d.final_heldout_mae_rad,
        d.quantisation_floor_rad,
        d.input_noise_floor_rad
    );
    for c in &d.candidates {
        println!("  {c:?}");
    }
    d
}

#[test]
fn the_user_model_is_diagnosed_through_the_generic_workflow() {
    use sinew::identify::effects::EffectKind;
    use sinew::identify::generic_diagnose::ModelVerdict;
    use sinew::identify::model::Parametric;
    let real = HarmonicDriveJoint::preset().biased();
    // No missing effect: the logs of the joint the model describes.
    let null = identify_then_diagnose(&identification::bench_logs(real).unwrap());
    assert_eq!(null.verdict, ModelVerdict::NoMissingEffect);
    // A flexspline 30 % stiffer at 1 mrad of deflection.
    let cubic = 0.3 * 2000.0 * 0.7 / 1e-6;
    let hardening = HardeningJoint { joint: real, cubic };
    let logs = identification::bench_logs_of(hardening, 100.0).unwrap();
    let d = identify_then_diagnose(&logs);
    assert_eq!(d.verdict, ModelVerdict::EffectsFound);
    assert_eq!(d.effects.first(), Some(&EffectKind::HardeningSpring));
    let fitted = d
        .final_model
        .model
        .cubic_stiffness(&d.final_model.theta)
        .unwrap();
    println!("k3 fitted {fitted:.4e} vs {cubic:.4e} N·m/rad³");
    assert!((fitted - cubic).abs() < 0.1 * cubic, "{fitted} vs {cubic}");
    // With the effect the held-out error is that of the exact model on the null logs.
    assert!(d.final_heldout_mae_rad < 1.1 * null.nominal_heldout_mae_rad);
    // Stiffer by 40 % when the flexspline is wound back.
    let k = real.identified()[2];
    let asymmetric = AsymmetricJoint {
        joint: real,
        negative_stiffness: 1.4 * k,
    };
    let logs = identification::bench_logs_of(asymmetric, 100.0).unwrap();
    let d = identify_then_diagnose(&logs);
    assert_eq!(d.verdict, ModelVerdict::EffectsFound);
    assert_eq!(d.effects.first(), Some(&EffectKind::AsymmetricStiffness));
    let infos = d.final_model.model.parameters();
    let at = infos
        .iter()
        .position(|p| p.name == "negative_stiffness_change")
        .unwrap();
    let change = d.final_model.theta[at];
    println!("negative stiffness change fitted {change:.4} vs 0.4");
    assert!((change - 0.4).abs() < 0.04, "{change}");
    assert!(d.final_heldout_mae_rad < 1.1 * null.nominal_heldout_mae_rad);
}
