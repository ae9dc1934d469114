//! The generic simulator backend: a disturbance input acts as the same torque written into the
//! model, the samples are its sensor model's (quantised down to the step, noise only where
//! declared), and input limits clamp what is applied.

use nalgebra::SVector;
use sinew_actuators::{McKibbenPair, ScrewCableSea};
use sinew_executor::{mckibben_sim, Backend, McKibbenSimConfig, SimBackend, SimConfig};

#[test]
fn a_disturbance_input_acts_as_the_torque_in_the_model() {
    let config = SimConfig {
        current_noise_std: 0.0,
        ..SimConfig::default()
    };
    let mut loaded = ScrewCableSea::paper();
    loaded.external_torque = 1.5;
    let mut truth = SimBackend::new(loaded, config);
    let mut disturbed =
        SimBackend::new(ScrewCableSea::paper(), config).with_disturbance(|_t| SVector::from([1.5]));
    let mut free = SimBackend::new(ScrewCableSea::paper(), config);
    for sim in [&mut truth, &mut disturbed, &mut free] {
        sim.write_command(&SVector::from([0.2])).unwrap();
        sim.advance_to(0.1).unwrap();
    }
    let difference = (truth.true_state() - disturbed.true_state()).norm();
    assert!(difference < 1e-12, "{difference:e}");
    // And the torque did something.
    assert!((truth.true_state() - free.true_state()).norm() > 1e-3);
}

#[test]
fn samples_follow_the_sensor_model_and_limits_clamp_the_inputs() {
    let pair = McKibbenPair::preset();
    let config = McKibbenSimConfig::default();
    let x0 = SVector::from([1.234567, 0.0, 0.1e6, 0.3e6]);
    let mut sim = mckibben_sim(pair, config).with_state(x0);
    let step = std::f64::consts::TAU / config.joint_encoder_counts as f64;
    let reading = sim.read().unwrap();
    // The encoder rounds down to its step; the pressures carry their 1 kPa noise.
    assert_eq!(reading.outputs[0], (x0[0] / step).floor() * step);
    assert!(reading.outputs[0] <= x0[0] && x0[0] - reading.outputs[0] < step);
    assert!(reading.outputs[1] != x0[2] && (reading.outputs[1] - x0[2]).abs() < 6e3);
    // References beyond [0, P_max] are clamped; a NaN one is refused.
    let limit = pair.pressure_limit();
    sim.write_command(&SVector::from([-1e5, 2.0 * limit]))
        .unwrap();
    assert_eq!(sim.applied(), &SVector::from([0.0, limit]));
    assert!(sim.write_command(&SVector::from([f64::NAN, 0.0])).is_err());
}
