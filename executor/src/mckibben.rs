//! The antagonistic McKibben pair on the executor (host side): a simulator backend that
//! measures the joint angle (quantised encoder) and both muscle pressures (noisy sensors), and
//! a model-based estimator of x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)] from those samples.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Matrix3, SVector, Vector3};
use sinew_actuators::McKibbenPair;
use sinew_dynamics::{ContinuousDynamics, Integrator, Rk4};

use crate::backend::{Backend, BackendError, StateEstimator};
use crate::sim::{gaussian, quantise};

/// A model the McKibben simulator and estimator run: pressure-driven dynamics of
/// x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)], u = [P₁_ref, P₂_ref] (Pa) built on a
/// [`McKibbenPair`] — the pair itself, or the pair with a load or an environment added to
/// its joint (e.g. an environment spring for torque control).
pub trait PneumaticModel: ContinuousDynamics<4, 2> {
    /// The muscle pair: pressure bound, lags, link inertia and friction.
    fn pair(&self) -> &McKibbenPair;
}

impl PneumaticModel for McKibbenPair {
    fn pair(&self) -> &McKibbenPair {
        self
    }
}

/// One sample of the McKibben pair's sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureMeasurement {
    /// Time of the sample (s).
    pub time: f64,
    /// Joint encoder θ (rad).
    pub joint_angle: f64,
    /// Gauge pressure sensors [P₁, P₂] (Pa) of agonist and antagonist.
    pub pressures: [f64; 2],
}

/// Settings of [`McKibbenSim`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenSimConfig {
    /// Integration rate of the plant (Hz), 20 kHz by default.
    pub rate_hz: f64,
    /// Joint encoder resolution (counts per revolution); 0 = no quantisation.
    pub joint_encoder_counts: u32,
    /// Standard deviation of each pressure sensor's white noise (Pa).
    pub pressure_noise_std: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for McKibbenSimConfig {
    /// 20 kHz, a 2^14-count (14-bit) joint encoder, 1 kPa pressure noise (0.25 % of the
    /// 0.4 MPa full scale).
    fn default() -> Self {
        Self {
            rate_hz: 20_000.0,
            joint_encoder_counts: 1 << 14,
            pressure_noise_std: 1e3,
            seed: 1,
        }
    }
}

/// A simulated McKibben pair: the "real" plant, integrated with RK4 at
/// [`McKibbenSimConfig::rate_hz`] from its own (possibly biased) parameters. The pressure
/// references are applied as commanded after clamping to [0, P_max] of the plant (a regulator
/// cannot do more); a non-finite reference is refused.
pub struct McKibbenSim<M = McKibbenPair> {
    plant: M,
    config: McKibbenSimConfig,
    state: SVector<f64, 4>,
    time: f64,
    applied: SVector<f64, 2>,
    rng: u64,
}

impl<M: PneumaticModel> McKibbenSim<M> {
    /// A simulator of `plant` starting at x0 = 0 (hanging, vented), t = 0.
    pub fn new(plant: M, config: McKibbenSimConfig) -> Self {
        Self {
            plant,
            config,
            state: SVector::zeros(),
            time: 0.0,
            applied: SVector::zeros(),
            rng: config.seed.max(1),
        }
    }

    /// Starts from state x0 = [θ, θ̇, P₁, P₂]; the applied references start at [P₁, P₂].
    pub fn with_state(mut self, x0: SVector<f64, 4>) -> Self {
        self.state = x0;
        self.applied = SVector::from([x0[2], x0[3]]);
        self
    }

    /// The true plant state (for evaluation; a controller must use [`Backend::read`]).
    pub fn true_state(&self) -> &SVector<f64, 4> {
        &self.state
    }

    /// The pressure references the plant is driven with (Pa).
    pub fn applied(&self) -> &SVector<f64, 2> {
        &self.applied
    }

    /// The plant model.
    pub fn plant(&self) -> &M {
        &self.plant
    }
}

impl<M: PneumaticModel> Backend<2> for McKibbenSim<M> {
    type Measurement = PressureMeasurement;

    fn read(&mut self) -> Result<PressureMeasurement, BackendError> {
        let noise = self.config.pressure_noise_std;
        let p1 = self.state[2] + noise * gaussian(&mut self.rng);
        let p2 = self.state[3] + noise * gaussian(&mut self.rng);
        Ok(PressureMeasurement {
            time: self.time,
            joint_angle: quantise(self.state[0], self.config.joint_encoder_counts),
            pressures: [p1, p2],
        })
    }

    fn write_command(&mut self, command: &SVector<f64, 2>) -> Result<(), BackendError> {
        if let Some(value) = command.iter().find(|v| !v.is_finite()) {
            return Err(BackendError::BadCommand { value: *value });
        }
        let limit = self.plant.pair().pressure_limit();
        self.applied = command.map(|p| p.clamp(0.0, limit));
        Ok(())
    }

    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        let h = 1.0 / self.config.rate_hz;
        while self.time + 0.5 * h < t {
            self.state = Rk4.integrate(&self.plant, &self.state, &self.applied, h);
            self.time += h;
            if !self.state.iter().all(|v| v.is_finite()) {
                return Err(BackendError::PlantDiverged { time: self.time });
            }
        }
        self.time = self.time.max(t);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }
}

/// The pressures [P₁, P₂] (Pa) that hold the pair of `pair` at rest at `angle` (rad) against
/// gravity with mean pressure `mean_pressure` (Pa): P₁,₂ = P̄ ± Δ/2, Δ by bisection, both
/// within [0, P_max]. `None` if no such Δ exists.
pub fn holding_pressures(pair: &McKibbenPair, angle: f64, mean_pressure: f64) -> Option<[f64; 2]> {
    let limit = pair.pressure_limit();
    let net = |delta: f64| {
        let x = SVector::from([
            angle,
            0.0,
            mean_pressure + 0.5 * delta,
            mean_pressure - 0.5 * delta,
        ]);
        pair.joint_torque(&x) - pair.gravity_torque(angle)
    };
    // Both pressures within [0, P_max].
    let reach = 2.0 * mean_pressure.min(limit - mean_pressure);
    if reach.is_nan() || reach < 0.0 {
        return None;
    }
    let (mut lo, mut hi) = (-reach, reach);
    if net(lo) > 0.0 || net(hi) < 0.0 {
        return None;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if net(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let delta = 0.5 * (lo + hi);
    Some([mean_pressure + 0.5 * delta, mean_pressure - 0.5 * delta])
}

/// Noise model of [`McKibbenEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenNoise {
    /// Joint encoder variance (rad²), e.g. step²/12 of the quantisation.
    pub angle_variance: f64,
    /// Pressure sensor variance (Pa²).
    pub pressure_variance: f64,
    /// Intensity of the white acceleration the model misses ((rad/s²)²·s): torque model
    /// errors, biased parameters.
    pub acceleration_intensity: f64,
    /// Intensity of the white pressure rate the lag model misses (Pa²/s): biased time
    /// constants.
    pub pressure_rate_intensity: f64,
    /// Intensity of the random walk of the joint disturbance torque d ((N·m)²/s): the
    /// estimator tracks a slowly varying torque the model misses (a biased force scale or
    /// gravity), which an MPC fed with it cancels (offset-free tracking). 0 turns the
    /// disturbance state off (d ≡ 0).
    pub disturbance_rate_intensity: f64,
}

impl McKibbenNoise {
    /// The sensor variances of `sim` (encoder step²/12, pressure noise²) with model-error
    /// intensities 10 (rad/s²)²·s and 1e9 Pa²/s (a time constant off by 50 % misses up to
    /// ~1.5 MPa/s). The acceleration intensity trades noise for lag: on the exact model and the
    /// default sensors, 1, 10, 100 and 1000 (rad/s²)²·s give velocity RMS errors of 0.02, 0.05,
    /// 0.11 and 0.26 rad/s on a 1.5 Hz swing, against 0.78 rad/s for the finite difference of
    /// the encoder.
    pub fn for_sim(sim: &McKibbenSimConfig) -> Self {
        let step = if sim.joint_encoder_counts == 0 {
            1e-6
        } else {
            TAU / sim.joint_encoder_counts as f64
        };
        Self {
            angle_variance: step * step / 12.0,
            pressure_variance: sim.pressure_noise_std.powi(2).max(1.0),
            acceleration_intensity: 10.0,
            pressure_rate_intensity: 1e9,
            disturbance_rate_intensity: 0.0,
        }
    }

    /// The same with a disturbance torque state of intensity 10 (N·m)²/s (on the default
    /// sensors an unmodelled 1.5 N·m is found to within 0.1 N·m in 0.3 s).
    pub fn with_disturbance(mut self) -> Self {
        self.disturbance_rate_intensity = 10.0;
        self
    }
}

/// A model-based estimator of the McKibben pair's state x = [θ, θ̇, P₁, P₂] from the joint
/// encoder and the two pressure sensors, sampled every `dt`:
///
/// - each pressure: a scalar Kalman filter on the first-order lag Ṗᵢ = (uᵢ − Pᵢ)/τᵢ of the
///   model, predicted with the last reference uᵢ (exact exponential step) and corrected with
///   its sensor; model errors enter as a white pressure rate;
/// - the joint: a Kalman filter on [θ, θ̇, d], predicted with the model's acceleration at the
///   estimate plus d/I (Tondu–Lopez torques of the estimated pressures, friction, gravity: an
///   extended Kalman filter whose Jacobian ∂θ̈/∂θ is taken by a central difference), corrected
///   with the encoder; model errors enter as a white acceleration, and the disturbance torque d
///   (N·m) as a random walk ([`McKibbenNoise::disturbance_rate_intensity`]; off by default).
///
/// The joint and pressure filters are decoupled (the pressures are measured directly), so the
/// estimator needs no 4 × 4 covariance. A non-finite sample is skipped (predict only) and
/// counted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenEstimator<M = McKibbenPair> {
    model: M,
    dt: f64,
    noise: McKibbenNoise,
    x: SVector<f64, 4>,
    /// Joint disturbance torque estimate d (N·m).
    disturbance: f64,
    /// Covariance of [θ, θ̇, d].
    joint_covariance: Matrix3<f64>,
    pressure_covariance: [f64; 2],
    rejected_measurements: u64,
}

impl<M: PneumaticModel> McKibbenEstimator<M> {
    /// An estimator of `model` sampled every `dt` (s, > 0) with the noise model `noise`,
    /// starting at x = 0 with vague variances (1 rad², 1 (rad/s)², (P_max)²).
    pub fn new(model: M, dt: f64, noise: McKibbenNoise) -> Self {
        let vague = model.pair().pressure_limit().powi(2);
        Self {
            model,
            dt,
            noise,
            x: SVector::zeros(),
            disturbance: 0.0,
            joint_covariance: Self::joint_prior(&noise, 1.0, 1.0),
            pressure_covariance: [vague, vague],
            rejected_measurements: 0,
        }
    }

    /// Restarts from `x0` with small variances (encoder variance on θ, 1e-4 (rad/s)² on θ̇,
    /// the sensor variance on the pressures).
    pub fn reset(&mut self, x0: SVector<f64, 4>) {
        self.x = x0;
        self.disturbance = 0.0;
        self.joint_covariance = Self::joint_prior(&self.noise, self.noise.angle_variance, 1e-4);
        self.pressure_covariance = [self.noise.pressure_variance; 2];
    }

    /// The estimate x̂ = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)].
    pub fn state(&self) -> &SVector<f64, 4> {
        &self.x
    }

    /// The covariance of [θ, θ̇] (rad², rad²/s, (rad/s)²).
    pub fn joint_covariance(&self) -> Matrix2<f64> {
        self.joint_covariance.fixed_view::<2, 2>(0, 0).into_owned()
    }

    /// The joint disturbance torque estimate d (N·m): 0 unless the noise model has a
    /// disturbance state.
    pub fn disturbance_torque(&self) -> f64 {
        self.disturbance
    }

    /// Prior covariance of [θ, θ̇, d]: d starts known to be 0 without a disturbance state, and
    /// with a 1 N·m standard deviation with one.
    fn joint_prior(noise: &McKibbenNoise, angle: f64, velocity: f64) -> Matrix3<f64> {
        let disturbance = if noise.disturbance_rate_intensity > 0.0 {
            1.0
        } else {
            0.0
        };
        Matrix3::from_diagonal(&Vector3::new(angle, velocity, disturbance))
    }

    /// Samples skipped because a value was not finite (–).
    pub fn rejected_measurements(&self) -> u64 {
        self.rejected_measurements
    }

    fn acceleration(&self, angle: f64) -> f64 {
        let x = SVector::from([angle, self.x[1], self.x[2], self.x[3]]);
        self.model.derivative(&x, &SVector::zeros())[1]
    }

    /// One step: predict with the references `u` = [P₁_ref, P₂_ref] (Pa) applied since the
    /// previous sample, correct with `m`. Returns x̂.
    pub fn step(&mut self, m: &PressureMeasurement, u: &SVector<f64, 2>) -> SVector<f64, 4> {
        let dt = self.dt;
        let p = self.model.pair().parameters();
        let inertia = self.model.pair().link_inertia();
        // Joint prediction on the model acceleration at the previous estimate, plus d/I.
        let h = 1e-4;
        let accel = self.acceleration(self.x[0]) + self.disturbance / inertia;
        let stiffness =
            (self.acceleration(self.x[0] + h) - self.acceleration(self.x[0] - h)) / (2.0 * h);
        let damping = -p.viscous_friction / inertia;
        #[rustfmt::skip]
        let f = Matrix3::new(
            1.0, dt, 0.0,
            stiffness * dt, 1.0 + damping * dt, dt / inertia,
            0.0, 0.0, 1.0,
        );
        self.x[0] += dt * self.x[1] + 0.5 * dt * dt * accel;
        self.x[1] += dt * accel;
        let q = self.noise.acceleration_intensity;
        let mut q_joint = Matrix3::zeros();
        q_joint
            .fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&(Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * q));
        q_joint[(2, 2)] = self.noise.disturbance_rate_intensity * dt;
        self.joint_covariance = f * self.joint_covariance * f.transpose() + q_joint;
        // Pressure prediction: exact step of the lag with the reference held.
        for (i, tau) in [p.agonist_time_constant, p.antagonist_time_constant]
            .into_iter()
            .enumerate()
        {
            let decay = (-dt / tau).exp();
            let reference = if u[i].is_finite() {
                u[i]
            } else {
                self.x[2 + i]
            };
            self.x[2 + i] = reference + (self.x[2 + i] - reference) * decay;
            self.pressure_covariance[i] = decay * decay * self.pressure_covariance[i]
                + self.noise.pressure_rate_intensity * dt;
        }
        // Corrections.
        let mut rejected = false;
        if m.joint_angle.is_finite() {
            let pc = self.joint_covariance;
            let s = pc[(0, 0)] + self.noise.angle_variance;
            let gain = pc.column(0) / s;
            let innovation = m.joint_angle - self.x[0];
            self.x[0] += gain[0] * innovation;
            self.x[1] += gain[1] * innovation;
            self.disturbance += gain[2] * innovation;
            // Joseph form, H = [1, 0, 0].
            let mut i_kh = Matrix3::identity();
            i_kh.set_column(0, &(Vector3::new(1.0, 0.0, 0.0) - gain));
            let pc =
                i_kh * pc * i_kh.transpose() + gain * gain.transpose() * self.noise.angle_variance;
            self.joint_covariance = (pc + pc.transpose()) * 0.5;
        } else {
            rejected = true;
        }
        for i in 0..2 {
            if m.pressures[i].is_finite() {
                let pc = self.pressure_covariance[i];
                let gain = pc / (pc + self.noise.pressure_variance);
                self.x[2 + i] += gain * (m.pressures[i] - self.x[2 + i]);
                self.pressure_covariance[i] = (1.0 - gain) * pc;
            } else {
                rejected = true;
            }
        }
        if rejected {
            self.rejected_measurements += 1;
        }
        self.x
    }
}

impl<M: PneumaticModel> StateEstimator<4, 2> for McKibbenEstimator<M> {
    type Measurement = PressureMeasurement;

    fn update(
        &mut self,
        measurement: &PressureMeasurement,
        last_command: &SVector<f64, 2>,
    ) -> SVector<f64, 4> {
        self.step(measurement, last_command)
    }

    fn disturbance_torque(&self) -> Option<f64> {
        (self.noise.disturbance_rate_intensity > 0.0).then_some(self.disturbance)
    }
}
