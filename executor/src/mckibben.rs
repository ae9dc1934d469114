//! The antagonistic McKibben pair on the executor (host side), as instances of the generic
//! parts: the [`SimBackend`] with a joint encoder (quantised) and both muscle pressure sensors
//! (noisy), and the extended [`KalmanFilter`] on the pair's model for
//! x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)] (plus a joint disturbance torque).

use std::f64::consts::TAU;

use nalgebra::{Matrix2, SMatrix, SVector};
use sinew_actuators::McKibbenPair;
use sinew_dynamics::{ContinuousDynamics, Discretized, Linearization, Rk4, Scalar};

use crate::backend::{SensorReading, StateEstimator};
use crate::measurement::encoder_step;
use crate::{KalmanFilter, LinearSensor, Linearized, SimBackend, SimSettings};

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

/// Settings of the McKibben pair's simulator ([`mckibben_sim`]): a joint encoder and two
/// gauge pressure sensors.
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

impl McKibbenSimConfig {
    /// The sensors y = [θ (rad), P₁ (Pa), P₂ (Pa)] of x = [θ, θ̇, P₁, P₂]: the quantised
    /// encoder and the two noisy pressure sensors.
    pub fn sensor(&self) -> LinearSensor<4, 3> {
        #[rustfmt::skip]
        let h = SMatrix::<f64, 3, 4>::new(
            1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        );
        LinearSensor::new(
            h,
            SVector::from([0.0, self.pressure_noise_std, self.pressure_noise_std]),
            SVector::from([encoder_step(self.joint_encoder_counts), 0.0, 0.0]),
        )
        .expect("a finite, non-negative pressure noise")
    }

    /// The generic simulator settings for `pair`: the pressure references are clamped to
    /// [0, P_max] of the plant (a regulator cannot do more).
    pub fn settings(&self, pair: &McKibbenPair) -> SimSettings<4, 2, 3> {
        let limit = pair.pressure_limit();
        SimSettings {
            sensor: self.sensor(),
            rate_hz: self.rate_hz,
            input_noise_std: SVector::zeros(),
            input_limits: Some((SVector::zeros(), SVector::from([limit, limit]))),
            seed: self.seed,
        }
    }
}

/// The McKibben pair's simulator: a [`SimBackend`] with 4 states, 2 pressure references and
/// the 3 sensors of [`McKibbenSimConfig::sensor`].
pub type McKibbenSim<M = McKibbenPair> = SimBackend<M, 4, 2, 3>;

/// A simulated McKibben pair: the "real" plant `plant`, integrated with RK4 from its own
/// (possibly biased) parameters, with the settings of `config` and the references clamped to
/// [0, P_max].
pub fn mckibben_sim<M: PneumaticModel>(plant: M, config: McKibbenSimConfig) -> McKibbenSim<M> {
    let settings = config.settings(plant.pair());
    SimBackend::new(plant, settings)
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

/// The McKibben pair's model with a joint disturbance torque d (N·m) as a fifth state, a
/// random walk the filter estimates: x = [θ, θ̇, P₁, P₂, d], θ̈ gains d/I, ḋ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDisturbance<M>(pub M);

impl<M: PneumaticModel> ContinuousDynamics<5, 2> for JointDisturbance<M> {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 5>, u: &SVector<S, 2>) -> SVector<S, 5> {
        let pair = SVector::from([x[0], x[1], x[2], x[3]]);
        let f = self.0.derivative(&pair, u);
        let inertia = S::from(self.0.pair().link_inertia());
        SVector::from([f[0], f[1] + x[4] / inertia, f[2], f[3], S::from(0.0)])
    }

    /// The pair's analytic Jacobian (when it has one) bordered with the d column, so that the
    /// filter's RK4 step is linearised by the chain rule, without dual numbers.
    fn jacobian(
        &self,
        x: &SVector<f64, 5>,
        u: &SVector<f64, 2>,
        out: &mut Linearization<5, 2>,
    ) -> bool {
        let mut pair = Linearization::<4, 2>::default();
        if !self
            .0
            .jacobian(&SVector::from([x[0], x[1], x[2], x[3]]), u, &mut pair)
        {
            return false;
        }
        let inverse_inertia = 1.0 / self.0.pair().link_inertia();
        out.f = SVector::from([
            pair.f[0],
            pair.f[1] + x[4] * inverse_inertia,
            pair.f[2],
            pair.f[3],
            0.0,
        ]);
        out.f_x = SMatrix::zeros();
        out.f_x.fixed_view_mut::<4, 4>(0, 0).copy_from(&pair.f_x);
        out.f_x[(1, 4)] = inverse_inertia;
        out.f_u = SMatrix::zeros();
        out.f_u.fixed_view_mut::<4, 2>(0, 0).copy_from(&pair.f_u);
        true
    }
}

/// The filter of [`McKibbenEstimator`]: the generic extended Kalman filter on the RK4 step of
/// [`JointDisturbance`], measured by the encoder and both pressure sensors.
pub type McKibbenFilter<M> =
    KalmanFilter<Linearized<Discretized<JointDisturbance<M>, Rk4>>, LinearSensor<5, 3>, 5, 2, 3>;

/// The McKibben pair's state estimator x = [θ, θ̇, P₁, P₂] from the joint encoder and the two
/// pressure sensors, sampled every `dt`: an instance of the generic extended
/// [`KalmanFilter`] on the pair's own model (Tondu–Lopez torques, friction, gravity and the
/// pressure lags Ṗᵢ = (uᵢ − Pᵢ)/τᵢ; one RK4 step per sample, its Jacobian by AD), with a
/// joint disturbance torque d (N·m) as a fifth state ([`JointDisturbance`]). Model errors
/// enter as a white acceleration, a white pressure rate and, for d, a random walk
/// ([`McKibbenNoise::disturbance_rate_intensity`]; off by default, and then d stays 0). A
/// sample with a non-finite channel is skipped (predict only) and counted.
///
/// The update is decoupled ([`KalmanFilter::with_correction_blocks`]): each pressure is
/// corrected by its own sensor only, and the encoder corrects [θ, θ̇, d] only. The pressures
/// are measured directly, while the encoder sees them only through the Tondu–Lopez torque
/// model; on a plant whose force scale or lags are off, the coupled update would read the
/// persistent joint innovation as pressure error and pull the estimates away from the sensors
/// (on the biased position run, a 16 % larger steady-state error). [`McKibbenEstimator::coupled`]
/// is the fully coupled filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenEstimator<M = McKibbenPair> {
    filter: McKibbenFilter<M>,
    noise: McKibbenNoise,
}

impl<M: PneumaticModel> McKibbenEstimator<M> {
    /// An estimator of `model` sampled every `dt` (s, > 0) with the noise model `noise`,
    /// starting at x = 0 with vague variances (1 rad², 1 (rad/s)², (P_max)²); the decoupled
    /// update.
    pub fn new(model: M, dt: f64, noise: McKibbenNoise) -> Self {
        Self::build(model, dt, noise, true)
    }

    /// The same with the fully coupled update: the encoder's innovation also corrects the
    /// pressures, and the pressure sensors' the joint. Optimal on an exact model.
    pub fn coupled(model: M, dt: f64, noise: McKibbenNoise) -> Self {
        Self::build(model, dt, noise, false)
    }

    fn build(model: M, dt: f64, noise: McKibbenNoise, decoupled: bool) -> Self {
        let vague = model.pair().pressure_limit().powi(2);
        #[rustfmt::skip]
        let h = SMatrix::<f64, 3, 5>::new(
            1.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0, 0.0,
        );
        let r = SMatrix::from_diagonal(&SVector::from([
            noise.angle_variance,
            noise.pressure_variance,
            noise.pressure_variance,
        ]));
        let sensor = LinearSensor::new(h, SVector::zeros(), SVector::zeros())
            .and_then(|s| s.with_covariance(r))
            .expect("McKibbenNoise variances are positive");
        // White acceleration (the double integrator's Q), white pressure rates, d's random walk.
        let q_a = noise.acceleration_intensity;
        let mut q = SMatrix::<f64, 5, 5>::zeros();
        q[(0, 0)] = q_a * dt.powi(3) / 3.0;
        q[(0, 1)] = q_a * dt * dt / 2.0;
        q[(1, 0)] = q[(0, 1)];
        q[(1, 1)] = q_a * dt;
        q[(2, 2)] = noise.pressure_rate_intensity * dt;
        q[(3, 3)] = noise.pressure_rate_intensity * dt;
        q[(4, 4)] = noise.disturbance_rate_intensity * dt;
        let transition = Linearized(Discretized::new(JointDisturbance(model), Rk4, dt));
        let mut filter =
            KalmanFilter::new(transition, sensor, q).expect("McKibbenNoise intensities are ≥ 0");
        if decoupled {
            // States [θ, θ̇, P₁, P₂, d], channels [encoder, P₁ sensor, P₂ sensor].
            filter = filter
                .with_correction_blocks([0, 0, 1, 2, 0], [0, 1, 2])
                .expect("every channel's block holds a state");
        }
        filter
            .reset(SVector::zeros(), Self::prior(&noise, 1.0, 1.0, vague))
            .expect("a valid prior");
        Self { filter, noise }
    }

    /// Restarts from `x0` with small variances (encoder variance on θ, 1e-4 (rad/s)² on θ̇,
    /// the sensor variance on the pressures).
    pub fn reset(&mut self, x0: SVector<f64, 4>) {
        let noise = self.noise;
        let x = SVector::from([x0[0], x0[1], x0[2], x0[3], 0.0]);
        let prior = Self::prior(&noise, noise.angle_variance, 1e-4, noise.pressure_variance);
        self.filter.reset(x, prior).expect("a valid prior");
    }

    /// Prior covariance of [θ, θ̇, P₁, P₂, d]: d starts known to be 0 without a disturbance
    /// state, and with a 1 N·m standard deviation with one.
    fn prior(
        noise: &McKibbenNoise,
        angle: f64,
        velocity: f64,
        pressure: f64,
    ) -> SMatrix<f64, 5, 5> {
        let disturbance = if noise.disturbance_rate_intensity > 0.0 {
            1.0
        } else {
            0.0
        };
        SMatrix::from_diagonal(&SVector::from([
            angle,
            velocity,
            pressure,
            pressure,
            disturbance,
        ]))
    }

    /// The estimate x̂ = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)].
    pub fn state(&self) -> SVector<f64, 4> {
        self.filter.state().fixed_rows::<4>(0).into_owned()
    }

    /// The covariance of [θ, θ̇] (rad², rad²/s, (rad/s)²).
    pub fn joint_covariance(&self) -> Matrix2<f64> {
        self.filter
            .covariance()
            .fixed_view::<2, 2>(0, 0)
            .into_owned()
    }

    /// The joint disturbance torque estimate d (N·m): 0 unless the noise model has a
    /// disturbance state.
    pub fn disturbance_torque(&self) -> f64 {
        self.filter.state()[4]
    }

    /// The generic filter this estimator runs.
    pub fn filter(&self) -> &McKibbenFilter<M> {
        &self.filter
    }

    /// Samples skipped because a value was not finite (–).
    pub fn rejected_measurements(&self) -> u64 {
        self.filter.rejected_measurements()
    }
}

impl<M: PneumaticModel> StateEstimator<4, 2> for McKibbenEstimator<M> {
    type Measurement = SensorReading<3, 2>;
    /// The joint disturbance torque d (N·m).
    type Disturbance = SVector<f64, 1>;

    fn update(
        &mut self,
        measurement: &SensorReading<3, 2>,
        last_command: &SVector<f64, 2>,
    ) -> SVector<f64, 4> {
        self.filter.update(&measurement.outputs, last_command);
        self.state()
    }

    fn disturbance(&self) -> Option<SVector<f64, 1>> {
        (self.noise.disturbance_rate_intensity > 0.0)
            .then_some(SVector::from([self.filter.state()[4]]))
    }
}
