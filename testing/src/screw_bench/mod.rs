//! An independent simulator of the screw-nut-cable identification bench, written apart from
//! Sinew's own models (docs/independent_bench.md): two masses and a cable, dry friction as
//! stick–slip (the torque that would stop the body, clipped to the friction budget), one of
//! nine hidden effects at sizes up to 2.5× the Coulomb level, semi-implicit Euler at 200 kHz,
//! a PID bench controller at 1 kHz, 14-bit motor and 16-bit joint encoders, current noise.
//! It writes the CSV the `sinew` CLI reads (`t,current,theta_m,q,tau_ext`). Deterministic for
//! a seed.
//!
//! ```
//! use sinew_testing::screw_bench::{simulate, BenchCase, HiddenEffect};
//!
//! let case = BenchCase { duration: 0.5, ..BenchCase::new(HiddenEffect::None, 1) };
//! let log = simulate(&case);
//! assert_eq!(log.t.len(), 500);
//! assert!(log.to_csv().starts_with("# independent"));
//! ```

mod effect;
mod parameters;
mod plant;
mod signals;

pub use effect::HiddenEffect;
pub use parameters::PlantParameters;
pub use plant::{stick_slip_friction, Plant, PlantState};
pub use signals::{Multisine, Normal};

/// Encoder and current-sensor specification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Motor encoder resolution (bits per motor revolution).
    pub motor_bits: u32,
    /// Joint encoder resolution (bits per joint revolution).
    pub joint_bits: u32,
    /// Standard deviation of the current measurement (A).
    pub current_noise: f64,
}

/// One simulated bench run.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchCase {
    /// The plant's parameters.
    pub parameters: PlantParameters,
    /// The hidden effect.
    pub effect: HiddenEffect,
    /// Log length (s).
    pub duration: f64,
    /// Log and controller rate (Hz).
    pub sample_rate: f64,
    /// Plant steps per log sample.
    pub substeps: usize,
    /// Sensors.
    pub sensors: Sensors,
    /// Seed of the excitation phases and the sensor noise.
    pub seed: u64,
}

impl BenchCase {
    /// The plant of the sweep: the screw-cable bench with parameters away from any preset
    /// (J_M 1.55e-5 kg·m², J_L 7.6e-4 kg·m², k 640 N·m/rad, R 96.1, d_M 2.6e-3 N·m·s/rad,
    /// d_L 0.31 N·m·s/rad, C_f 0.09 N·m, μK_T 0.05 N·m/A, 10 A).
    pub fn truth() -> PlantParameters {
        PlantParameters::sweep_truth()
    }

    /// 30 s at 1 kHz, 200 plant steps per sample, 14/16-bit encoders, 0.03 A current noise.
    /// Symplectic Euler is first order: its damping acts on the velocity of half a step
    /// before, which at 20 steps per sample (d_L/J_L·h/2 ≈ 1 %) made the log's load look 2 %
    /// lighter than its J_L to a fit; at 200 the bias is 0.2 %.
    pub fn new(effect: HiddenEffect, seed: u64) -> Self {
        Self {
            parameters: Self::truth(),
            effect,
            duration: 30.0,
            sample_rate: 1000.0,
            substeps: 200,
            sensors: Sensors {
                motor_bits: 14,
                joint_bits: 16,
                current_noise: 0.03,
            },
            seed,
        }
    }
}

/// A simulated log, column by column (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRecord {
    /// t (s).
    pub t: Vec<f64>,
    /// Measured current command (A).
    pub current: Vec<f64>,
    /// Motor encoder (rad).
    pub theta_m: Vec<f64>,
    /// Joint encoder (rad).
    pub q: Vec<f64>,
    /// Known external torque (N·m).
    pub tau_ext: Vec<f64>,
    /// What made it.
    pub description: String,
}

impl BenchRecord {
    /// The CSV text `t,current,theta_m,q,tau_ext` with a `#` comment line first; numbers
    /// exact to the f64 round trip.
    pub fn to_csv(&self) -> String {
        let mut out = format!("# independent screw-cable bench: {}\n", self.description);
        out.push_str("t,current,theta_m,q,tau_ext\n");
        for k in 0..self.t.len() {
            out.push_str(&format!(
                "{:?},{:?},{:?},{:?},{:?}\n",
                self.t[k], self.current[k], self.theta_m[k], self.q[k], self.tau_ext[k]
            ));
        }
        out
    }
}

/// Rounds to the nearest of `2^bits` counts per revolution.
pub fn encoder_reading(angle: f64, bits: u32) -> f64 {
    let step = std::f64::consts::TAU / (1u64 << bits) as f64;
    (angle / step).round() * step
}

/// Runs the bench: a PID on the joint encoder follows a reference of slow ramps (±0.25 rad/s
/// between ±0.1 rad) plus a 0.1–3 Hz multisine, while a known 2–300 Hz multisine torque of
/// 1.2 N·m peak acts on the joint (it excites the load mode).
pub fn simulate(case: &BenchCase) -> BenchRecord {
    let p = case.parameters;
    let samples = (case.duration * case.sample_rate).round() as usize;
    let dt = 1.0 / case.sample_rate;
    let h = dt / case.substeps.max(1) as f64;
    let mut noise = Normal::new(case.seed);
    let slow = Multisine::new(
        0.1,
        3.0,
        7,
        0.08,
        case.seed.wrapping_mul(31).wrapping_add(5),
    );
    let load = Multisine::new(
        2.0,
        300.0,
        24,
        1.2,
        case.seed.wrapping_mul(17).wrapping_add(3),
    );
    let mut plant = Plant::new(p, case.effect);
    // PID on e = q_ref − q (A/rad, A/(rad·s), A·s/rad); the rate from a first-order filtered
    // difference of the encoder (time constant 3 ms).
    let (kp, ki, kd, filter) = (25.0, 50.0, 0.25, 3e-3);
    let (mut integral, mut rate, mut last_error) = (0.0, 0.0, 0.0);
    let mut record = BenchRecord {
        t: Vec::with_capacity(samples),
        current: Vec::with_capacity(samples),
        theta_m: Vec::with_capacity(samples),
        q: Vec::with_capacity(samples),
        tau_ext: Vec::with_capacity(samples),
        description: format!(
            "effect = {}, seed = {}, {:.0} Hz, {} plant steps per sample, {}-bit motor / \
             {}-bit joint encoders, current noise {} A",
            case.effect.name(),
            case.seed,
            case.sample_rate,
            case.substeps,
            case.sensors.motor_bits,
            case.sensors.joint_bits,
            case.sensors.current_noise
        ),
    };
    for k in 0..samples {
        let t = k as f64 * dt;
        let s = plant.state;
        let theta_m = encoder_reading(s.motor_angle, case.sensors.motor_bits);
        let q = encoder_reading(s.joint_angle, case.sensors.joint_bits);
        let reference = ramps(t) + slow.value(t);
        let error = reference - q;
        if k > 0 {
            let alpha = dt / (filter + dt);
            rate += alpha * ((error - last_error) / dt - rate);
        }
        last_error = error;
        let raw = kp * error + ki * integral + kd * rate;
        let command = raw.clamp(-p.current_limit, p.current_limit);
        if command == raw {
            integral += error * dt;
        }
        let external = load.value(t);
        record.t.push(t);
        record
            .current
            .push(command + case.sensors.current_noise * noise.sample());
        record.theta_m.push(theta_m);
        record.q.push(q);
        record.tau_ext.push(external);
        for _ in 0..case.substeps.max(1) {
            plant.step(command, external, h);
        }
    }
    record
}

/// Triangle wave: ±0.1 rad at ±0.25 rad/s, starting at 0 (rad).
fn ramps(t: f64) -> f64 {
    let (amplitude, speed) = (0.1, 0.25);
    let period = 4.0 * amplitude / speed;
    let phase = (t / period).fract();
    let x = 4.0 * phase;
    amplitude
        * if x < 1.0 {
            x
        } else if x < 3.0 {
            2.0 - x
        } else {
            x - 4.0
        }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_readings_are_whole_counts() {
        let step = std::f64::consts::TAU / 16384.0;
        let reading = encoder_reading(0.123456, 14);
        let counts = reading / step;
        assert!((counts - counts.round()).abs() < 1e-9);
        assert!((reading - 0.123456).abs() <= 0.5 * step);
    }

    #[test]
    fn the_log_is_deterministic_and_depends_on_the_seed() {
        let short = |seed| BenchCase {
            duration: 1.0,
            ..BenchCase::new(HiddenEffect::None, seed)
        };
        let a = simulate(&short(3));
        assert_eq!(a, simulate(&short(3)));
        assert_ne!(a.current, simulate(&short(4)).current);
    }

    #[test]
    fn the_joint_follows_the_reference_and_reverses() {
        let log = simulate(&BenchCase {
            duration: 4.0,
            ..BenchCase::new(HiddenEffect::None, 1)
        });
        let peak = log.q.iter().fold(0.0f64, |m, q| m.max(q.abs()));
        assert!(peak > 0.08 && peak < 0.4, "peak {peak}");
        // The motor reverses (stick–slip happens there) at least three times.
        let steps: Vec<f64> = log
            .theta_m
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d != 0.0)
            .collect();
        let reversals = steps.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
        assert!(reversals >= 3, "{reversals}");
    }
}
