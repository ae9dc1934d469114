//! One sensor model for identification and deployment: the executor's simulator, set up with
//! the sensors of a bench ([`SensorModel::sim_config`]), makes readings whose resolution and
//! current noise the log-based estimators recover. The simulator is not the bench's (RK4 at
//! 20 kHz through `SimBackend`, its own noise generator), so the estimators are checked on
//! readings they did not make, against the counts and noise the simulator was given.

use nalgebra::SVector;
use sinew_actuators::ScrewCableSea;
use sinew_executor::{Backend, MeasurementModel, Rounding, SimBackend, SimConfig};
use sinew_identify::{
    current_noise_from_samples, encoder_counts_from_steps, quantise, SensorModel, BENCH_ROUNDING,
};

/// θm, q (rad) and the applied current (A) read at 1 kHz for 3 s under a slow sinusoidal
/// current command (A), from `config`'s simulator.
fn readings(config: SimConfig) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut sim = SimBackend::new(ScrewCableSea::paper(), config);
    let (mut theta_m, mut q, mut current) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let command = 0.4 * (std::f64::consts::TAU * 0.5 * t).sin();
        sim.write_command(&SVector::from([command])).unwrap();
        sim.advance_to(t + 1e-3).unwrap();
        let reading = sim.read().unwrap();
        theta_m.push(reading.outputs[0]);
        q.push(reading.outputs[1]);
        current.push(reading.applied[0] - command);
    }
    (theta_m, q, current)
}

#[test]
fn the_deployment_simulator_set_up_from_a_bench_reads_with_its_resolution_and_noise() {
    let bench = SensorModel {
        motor_encoder_counts: 1 << 14,
        joint_encoder_counts: 1 << 16,
        current_noise: 0.02,
    };
    let config = bench.sim_config(SimConfig::default());
    assert_eq!(config.encoder_rounding, BENCH_ROUNDING);
    assert_eq!(config.rate_hz, SimConfig::default().rate_hz);
    let (theta_m, q, current) = readings(config);
    // Every reading sits on the bench's grid, rounded as the bench rounds.
    for &a in &theta_m {
        assert_eq!(a, quantise(a, 1 << 14));
    }
    assert_eq!(encoder_counts_from_steps(&theta_m), 1 << 14);
    assert_eq!(encoder_counts_from_steps(&q), 1 << 16);
    let sigma = current_noise_from_samples(&current);
    assert!((sigma / 0.02 - 1.0).abs() < 0.05, "σ = {sigma} A");
}

#[test]
fn the_executors_default_encoders_are_found_from_their_readings_too() {
    // Rounding down (the simulator's default) leaves the same steps: the estimators do not
    // depend on which rule made the log.
    let config = SimConfig::default();
    assert_eq!(config.encoder_rounding, Rounding::Floor);
    let (theta_m, q, _) = readings(config);
    assert_eq!(
        encoder_counts_from_steps(&theta_m),
        config.motor_encoder_counts
    );
    assert_eq!(encoder_counts_from_steps(&q), config.joint_encoder_counts);
}

#[test]
fn the_bench_encoders_as_the_executors_sensor_give_the_filter_the_quantisation_variance() {
    let bench = SensorModel {
        motor_encoder_counts: 4096,
        joint_encoder_counts: 1 << 18,
        current_noise: 0.0,
    };
    let encoders = bench.encoders();
    let step = encoders.resolution();
    assert_eq!(step[0], std::f64::consts::TAU / 4096.0);
    assert_eq!(encoders.rounding(), BENCH_ROUNDING);
    // A uniform rounding error over one step has variance s²/12.
    let r = encoders.covariance();
    assert!((r[(0, 0)] - step[0] * step[0] / 12.0).abs() < 1e-18);
    assert!((r[(1, 1)] - step[1] * step[1] / 12.0).abs() < 1e-22);
    let x = SVector::from([0.3, 1.0, 0.01, -2.0]);
    assert_eq!(encoders.output(&x), SVector::from([0.3, 0.01]));
}
