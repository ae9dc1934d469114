//! The bench's sensors, one model for every place that makes or judges a log: encoders that
//! round an angle to the nearest count and a current sensor with white Gaussian noise. The
//! synthetic bench ([`simulate_bench`](crate::simulate_bench)) measures through it and the
//! noise floor of the discrepancy workflow re-measures synthetic logs through it, with the
//! resolution and noise estimated from the log itself when not given
//! ([`SensorModel::estimate`]).
//!
//! The quantisation is the deployment simulator's own ([`sinew_executor::Rounding`],
//! [`sinew_executor::encoder_step`]): [`SensorModel::encoders`] is the encoders as the
//! executor's [`LinearSensor`], and [`SensorModel::sim_config`] sets the executor's two-mass
//! simulator up with the sensors a log was made with, so that a controller is tried in
//! simulation against the resolution and noise of the bench that made the data.

use serde::Serialize;
use sinew_executor::{encoder_step, two_mass_encoders, LinearSensor, Rounding, SimConfig};

use crate::log::BenchLog;
use crate::noise::Gaussian;

/// Encoder resolutions and current noise of a bench.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SensorModel {
    /// Motor encoder counts per motor revolution (0: not quantised).
    pub motor_encoder_counts: u32,
    /// Joint encoder counts per joint revolution (0: not quantised).
    pub joint_encoder_counts: u32,
    /// Standard deviation of the current measurement (A), white.
    pub current_noise: f64,
}

/// The rounding of the bench's encoders: a reading centred on its count.
pub const BENCH_ROUNDING: Rounding = Rounding::Nearest;

/// A log's angle reading rounded to the nearest of `counts` per revolution (0: exact).
pub fn quantise(angle: f64, counts: u32) -> f64 {
    BENCH_ROUNDING.apply(angle, encoder_step(counts))
}

impl SensorModel {
    /// θm as the motor encoder reads it (rad).
    pub fn motor_angle(&self, angle: f64) -> f64 {
        quantise(angle, self.motor_encoder_counts)
    }

    /// q as the joint encoder reads it (rad).
    pub fn joint_angle(&self, angle: f64) -> f64 {
        quantise(angle, self.joint_encoder_counts)
    }

    /// A current reading (A): `current` plus one noise sample.
    pub fn current(&self, current: f64, noise: &mut Gaussian) -> f64 {
        current + self.current_noise * noise.sample()
    }

    /// The two encoders [θm, q] (rad) of x = [θm, θ̇m, q, q̇] as the executor's sensor model:
    /// the same steps and rounding, R = diag(s²/12) for the Kalman filter.
    ///
    /// ```
    /// use sinew_executor::MeasurementModel;
    /// use sinew_identify::{quantise, SensorModel};
    ///
    /// let sensors = SensorModel { motor_encoder_counts: 1 << 14, joint_encoder_counts: 1 << 16, current_noise: 0.0 };
    /// let encoders = sensors.encoders();
    /// let step = encoders.resolution();
    /// assert_eq!(encoders.rounding().apply(0.1234, step[0]), quantise(0.1234, 1 << 14));
    /// assert_eq!(encoders.rounding().apply(0.1234, step[1]), quantise(0.1234, 1 << 16));
    /// ```
    pub fn encoders(&self) -> LinearSensor<4, 2> {
        LinearSensor::new(
            two_mass_encoders(),
            nalgebra::SVector::zeros(),
            nalgebra::SVector::from([
                encoder_step(self.motor_encoder_counts),
                encoder_step(self.joint_encoder_counts),
            ]),
        )
        .expect("encoder steps are finite and ≥ 0")
        .with_rounding(BENCH_ROUNDING)
    }

    /// `base` with these encoders (counts and rounding) and this current noise as the noise
    /// of the applied current: the deployment simulator of the two-mass actuators
    /// ([`sinew_executor::SimBackend`]) with the sensors of the bench that made a log. The
    /// bench's noise is on the current *reading*; in closed loop the simulator puts it on the
    /// current applied, which the encoders then see through the plant.
    pub fn sim_config(&self, base: SimConfig) -> SimConfig {
        SimConfig {
            motor_encoder_counts: self.motor_encoder_counts,
            joint_encoder_counts: self.joint_encoder_counts,
            encoder_rounding: BENCH_ROUNDING,
            current_noise_std: self.current_noise,
            ..base
        }
    }

    /// The sensors that made `log`: each encoder's counts from the steps of its column
    /// ([`encoder_counts_from_steps`]), the current noise from the column's second
    /// differences ([`current_noise_from_samples`]).
    ///
    /// ```
    /// use sinew_identify::{simulate_bench, BenchConfig, SensorModel};
    /// use sinew_actuators::ScrewCableSea;
    ///
    /// let config = BenchConfig { duration: 3.0, motor_encoder_counts: 1 << 14, ..Default::default() };
    /// let log = simulate_bench(&ScrewCableSea::paper(), &config).unwrap();
    /// let sensors = SensorModel::estimate(&log);
    /// assert_eq!(sensors.motor_encoder_counts, 1 << 14);
    /// assert_eq!(sensors.joint_encoder_counts, 1 << 18);
    /// // The current noise estimate is biased upwards by the controller's own current steps,
    /// // which second differences cannot tell from noise: it is an upper bound of the order.
    /// assert!(sensors.current_noise >= config.current_noise * 0.9);
    /// ```
    pub fn estimate(log: &BenchLog) -> Self {
        Self {
            motor_encoder_counts: encoder_counts_from_steps(&log.theta_m),
            joint_encoder_counts: encoder_counts_from_steps(&log.q),
            current_noise: current_noise_from_samples(&log.current),
        }
    }
}

/// Fewer nonzero steps than this: too little motion to tell a resolution (not quantised).
const MIN_STEPS: usize = 20;

/// The counts per revolution of an encoder from its readings: the smallest nonzero step
/// between samples is one count when every other step is a whole multiple of it (within 2 %
/// of a count, for 98 % of the steps); the count is then refined as the mean step per count.
/// 0 when the readings are not quantised that way (e.g. already filtered or exact).
pub fn encoder_counts_from_steps(readings: &[f64]) -> u32 {
    let steps: Vec<f64> = readings
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 1e-12)
        .collect();
    if steps.len() < MIN_STEPS {
        return 0;
    }
    let smallest = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let (mut whole, mut total, mut counts) = (0usize, 0.0, 0.0);
    for &d in &steps {
        let n = (d / smallest).round();
        if n > 0.0 && (d / smallest - n).abs() < 0.02 {
            whole += 1;
            total += d;
            counts += n;
        }
    }
    if (whole as f64) < 0.98 * steps.len() as f64 {
        return 0;
    }
    let count = total / counts;
    let per_revolution = (std::f64::consts::TAU / count).round();
    if per_revolution >= 1.0 && per_revolution < u32::MAX as f64 {
        per_revolution as u32
    } else {
        0
    }
}

/// The standard deviation of white noise on a smooth signal (unit of the samples): the
/// second difference y_{k+1} − 2y_k + y_{k−1} of white noise has variance 6σ², that of a
/// signal slow against the sample rate nearly none; the scale is the median absolute
/// deviation (robust to the command's occasional jumps), σ = 1.4826·MAD/√6.
pub fn current_noise_from_samples(samples: &[f64]) -> f64 {
    let mut second: Vec<f64> = samples
        .windows(3)
        .map(|w| w[2] - 2.0 * w[1] + w[0])
        .collect();
    if second.is_empty() {
        return 0.0;
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let centre = median(&mut second);
    let mut deviations: Vec<f64> = second.iter().map(|d| (d - centre).abs()).collect();
    1.4826 * median(&mut deviations) / 6f64.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_of_a_quantised_sine_are_found_exactly() {
        for counts in [1u32 << 12, 1 << 14, 1 << 16, 10_000] {
            let readings: Vec<f64> = (0..5000)
                .map(|k| quantise(0.3 * (k as f64 * 2e-3).sin(), counts))
                .collect();
            assert_eq!(encoder_counts_from_steps(&readings), counts);
        }
    }

    #[test]
    fn an_unquantised_signal_has_no_count() {
        let readings: Vec<f64> = (0..5000).map(|k| 0.3 * (k as f64 * 2e-3).sin()).collect();
        assert_eq!(encoder_counts_from_steps(&readings), 0);
        assert_eq!(encoder_counts_from_steps(&[0.0; 100]), 0);
    }

    #[test]
    fn the_noise_of_a_noisy_slow_signal_is_recovered() {
        let mut noise = Gaussian::new(3);
        let samples: Vec<f64> = (0..20_000)
            .map(|k| 2.0 * (k as f64 * 1e-3).sin() + 0.05 * noise.sample())
            .collect();
        let sigma = current_noise_from_samples(&samples);
        assert!((sigma / 0.05 - 1.0).abs() < 0.03, "{sigma}");
    }
}
