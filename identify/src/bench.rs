//! Synthetic bench logs: the paper's identification bench (a low-gain PID on q following an
//! excitation reference, optional known external torque), with encoder quantisation and
//! current noise, integrated finely with RK4 and sampled at the log rate.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use sinew_actuators::ScrewCableSea;
use thiserror::Error;

use crate::excitation::Excitation;
use crate::log::{BenchLog, MIN_SAMPLES};
use crate::noise::Gaussian;
use crate::sensors::SensorModel;
use crate::stepping::{parameter_values, step};

/// The bench's joint position controller: i = k_p·e + k_i·∫e + k_d·ė on e = q_ref − q_meas,
/// the derivative filtered with time constant `derivative_filter`, the output clamped to the
/// model's current limit (the integral stops while clamped).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pid {
    /// k_p (A/rad).
    pub proportional: f64,
    /// k_i (A/(rad·s)).
    pub integral: f64,
    /// k_d (A·s/rad).
    pub derivative: f64,
    /// Time constant of the derivative's first-order filter (s), > 0.
    pub derivative_filter: f64,
}

/// How a synthetic bench log is made (see [`simulate_bench`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchConfig {
    /// Log length (s).
    pub duration: f64,
    /// Sample rate of the log and of the PID (Hz).
    pub sample_rate: f64,
    /// RK4 steps per sample for the "true" plant (≥ 1).
    pub substeps: usize,
    /// The joint position reference q_ref(t) (rad).
    pub reference: Excitation,
    /// A known external joint torque τ_ext(t) (N·m), logged as `tau_ext`; `None`: no load and
    /// no column.
    pub external_torque: Option<Excitation>,
    /// The bench controller.
    pub pid: Pid,
    /// Motor encoder counts per motor revolution (0: no quantisation).
    pub motor_encoder_counts: u32,
    /// Joint encoder counts per joint revolution (0: no quantisation).
    pub joint_encoder_counts: u32,
    /// Standard deviation of the current measurement noise (A), white, Gaussian.
    pub current_noise: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for BenchConfig {
    /// 10 s at 1 kHz; reference: a 0.05–4 Hz chirp of 0.15 rad plus speed plateaus at
    /// ±0.1/0.3 rad/s; τ_ext: a 1 N·m multisine from 2 to 300 Hz (excites the load mode,
    /// ≈ 130 Hz for the paper preset); 16-bit motor encoder, 18-bit joint encoder; 0.02 A
    /// current noise.
    fn default() -> Self {
        Self {
            duration: 10.0,
            sample_rate: 1000.0,
            substeps: 8,
            reference: Excitation::Sum(vec![
                Excitation::Chirp {
                    amplitude: 0.15,
                    start_frequency: 0.05,
                    end_frequency: 4.0,
                    duration: 10.0,
                },
                Excitation::SpeedPlateaus {
                    speeds: vec![0.1, 0.3],
                    plateau: 0.5,
                },
            ]),
            external_torque: Some(Excitation::Multisine {
                amplitude: 1.0,
                frequencies: Excitation::log_frequencies(2.0, 300.0, 24),
            }),
            pid: Pid {
                proportional: 30.0,
                integral: 60.0,
                derivative: 0.3,
                derivative_filter: 2e-3,
            },
            motor_encoder_counts: 1 << 16,
            joint_encoder_counts: 1 << 18,
            current_noise: 0.02,
            seed: 1,
        }
    }
}

/// A bench configuration that cannot be simulated, or a simulation that diverged.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BenchError {
    /// A setting is out of range.
    #[error("bench setting `{field}` = {value}: {reason}")]
    Invalid {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// The state became non-finite.
    #[error("the simulated bench diverged at t = {t} s (state {state})")]
    Diverged {
        /// Time (s).
        t: f64,
        /// The state, as text.
        state: String,
    },
}

impl BenchConfig {
    /// The sensors of this bench.
    pub fn sensors(&self) -> SensorModel {
        SensorModel {
            motor_encoder_counts: self.motor_encoder_counts,
            joint_encoder_counts: self.joint_encoder_counts,
            current_noise: self.current_noise,
        }
    }

    fn validate(&self) -> Result<usize, BenchError> {
        let invalid = |field, value, reason| {
            Err(BenchError::Invalid {
                field,
                value,
                reason,
            })
        };
        if !(self.sample_rate.is_finite() && self.sample_rate > 0.0) {
            return invalid("sample_rate", self.sample_rate, "must be finite and > 0 Hz");
        }
        let samples = (self.duration * self.sample_rate).round();
        if !(samples.is_finite() && samples >= MIN_SAMPLES as f64) {
            return invalid(
                "duration",
                self.duration,
                "must give at least 20 samples at the sample rate",
            );
        }
        if self.substeps == 0 {
            return invalid("substeps", 0.0, "must be ≥ 1");
        }
        if !(self.current_noise.is_finite() && self.current_noise >= 0.0) {
            return invalid(
                "current_noise",
                self.current_noise,
                "must be finite and ≥ 0 A",
            );
        }
        if !(self.pid.derivative_filter.is_finite() && self.pid.derivative_filter > 0.0) {
            return invalid(
                "pid.derivative_filter",
                self.pid.derivative_filter,
                "must be finite and > 0 s",
            );
        }
        Ok(samples as usize)
    }
}

/// Simulates the bench on `model` (any effects; the 5-state form with `current_lag`; dry
/// friction by the model's [`FrictionLaw`](sinew_actuators::FrictionLaw)): the log
/// holds the commanded current plus measurement noise, the quantised encoder angles and, if
/// configured, τ_ext. Deterministic for a given seed.
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_identify::{simulate_bench, BenchConfig};
///
/// let config = BenchConfig { duration: 0.5, ..BenchConfig::default() };
/// let log = simulate_bench(&ScrewCableSea::paper(), &config).unwrap();
/// assert_eq!(log.len(), 500);
/// assert!(log.q.iter().any(|q| q.abs() > 1e-3)); // the reference moved the joint
/// ```
pub fn simulate_bench(model: &ScrewCableSea, config: &BenchConfig) -> Result<BenchLog, BenchError> {
    let samples = config.validate()?;
    if model.state_dimension() == 5 {
        run::<5>(model, config, samples)
    } else {
        run::<4>(model, config, samples)
    }
}

fn run<const NX: usize>(
    model: &ScrewCableSea,
    config: &BenchConfig,
    samples: usize,
) -> Result<BenchLog, BenchError> {
    let dt = 1.0 / config.sample_rate;
    let h = dt / config.substeps as f64;
    let limit = model.parameters.current_limit;
    let mut noise = Gaussian::new(config.seed);
    let sensors = config.sensors();
    let mut plant = *model;
    let values = parameter_values(model);
    let mut x = SVector::<f64, NX>::zeros();
    let (mut integral, mut filtered_rate, mut previous_error) = (0.0, 0.0, None::<f64>);
    let mut log = BenchLog {
        t: Vec::with_capacity(samples),
        current: Vec::with_capacity(samples),
        theta_m: Vec::with_capacity(samples),
        q: Vec::with_capacity(samples),
        tau_ext: config
            .external_torque
            .as_ref()
            .map(|_| Vec::with_capacity(samples)),
        source: "<simulated>".into(),
    };
    let reference = config.reference.sample(dt, samples);
    let external = config
        .external_torque
        .as_ref()
        .map(|e| e.sample(dt, samples));
    for k in 0..samples {
        let t = k as f64 * dt;
        // The joint encoder reads q; the motor encoder θm (its count is per motor revolution).
        let theta_m = sensors.motor_angle(x[0]);
        let q = sensors.joint_angle(x[2]);
        let error = reference[k] - q;
        // Filtered derivative: ḋ = (ė − d)/T_f, ė by backward difference.
        let raw_rate = previous_error.map_or(0.0, |e| (error - e) / dt);
        previous_error = Some(error);
        let alpha = dt / (config.pid.derivative_filter + dt);
        filtered_rate += alpha * (raw_rate - filtered_rate);
        let pid = &config.pid;
        let unclamped =
            pid.proportional * error + pid.integral * integral + pid.derivative * filtered_rate;
        let command = unclamped.clamp(-limit, limit);
        if command == unclamped {
            integral += error * dt;
        }
        let tau = external.as_ref().map_or(0.0, |e| e[k]);
        log.t.push(t);
        log.current.push(sensors.current(command, &mut noise));
        log.theta_m.push(theta_m);
        log.q.push(q);
        if let Some(column) = &mut log.tau_ext {
            column.push(tau);
        }
        plant.external_torque = tau;
        for _ in 0..config.substeps {
            x = step(&plant, &values, &x, command, h);
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(BenchError::Diverged {
                t: t + dt,
                state: format!("{:?}", x.as_slice()),
            });
        }
    }
    Ok(log)
}
