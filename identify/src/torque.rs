//! Online estimation of the external joint torque τ_ext (paper Fig. 7): from the two encoders
//! through the spring model, from the motor current through the full model, and both fused by
//! a Kalman filter that learns the bias of the first from the second.
//!
//! Sign: τ_ext is the torque the load applies to the joint (eq. 1b); a mass m at lever l
//! hanging from q applies τ_ext = −m·g·l·sin q, and at rest the spring holds it: τ_s = −τ_ext.
//! Both model-based estimators use the model's own equations (any effects), so an estimator
//! with the true model is exact on noise-free data.

use nalgebra::{Matrix2, SVector, Vector2};
use sinew_actuators::ScrewCableSea;
use sinew_dynamics::ContinuousDynamics;

use crate::noise::Gaussian;
use crate::sensors::SensorModel;

/// What the drive measures at one instant (SI units); velocities and accelerations are
/// smoothed estimates (0 in a static state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TorqueMeasurement {
    /// Motor current i (A).
    pub current: f64,
    /// Motor encoder angle θm (rad).
    pub theta_m: f64,
    /// Joint encoder angle q (rad).
    pub q: f64,
    /// θ̇m (rad/s).
    pub motor_velocity: f64,
    /// q̇ (rad/s).
    pub joint_velocity: f64,
    /// θ̈m (rad/s²).
    pub motor_acceleration: f64,
    /// q̈ (rad/s²).
    pub joint_acceleration: f64,
}

/// The model's accelerations (θ̈m, q̈) at a measurement with τ_ext = 0 (rad/s²).
fn model_accelerations(model: &ScrewCableSea, m: &TorqueMeasurement) -> (f64, f64) {
    let mut unloaded = *model;
    unloaded.external_torque = 0.0;
    let x = SVector::from([m.theta_m, m.motor_velocity, m.q, m.joint_velocity]);
    let xdot: SVector<f64, 4> = unloaded.derivative(&x, &SVector::from([m.current]));
    (xdot[1], xdot[3])
}

/// τ_ext from the encoders: the joint equation (1b) solved for τ_ext,
/// τ̂ = J_L·(q̈ − q̈_model(τ_ext = 0)), i.e. J_L q̈ + d_L q̇ − τ_s(θm/R − q) (N·m). Precise
/// (encoder resolution × k) but biased by any error of the spring model, of the encoder zero,
/// or unmodelled joint friction.
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_identify::torque::{spring_torque_estimate, TorqueMeasurement};
///
/// let sea = ScrewCableSea::paper();
/// // At rest with the cable deflected by 0.01 rad the spring holds τ_ext = −5.88 N·m.
/// let m = TorqueMeasurement { theta_m: 96.1 * 0.21, q: 0.2, ..Default::default() };
/// assert!((spring_torque_estimate(&sea, &m) + 5.88).abs() < 1e-9);
/// ```
pub fn spring_torque_estimate(model: &ScrewCableSea, m: &TorqueMeasurement) -> f64 {
    let (_, joint_acceleration) = model_accelerations(model, m);
    model.parameters.load_inertia * (m.joint_acceleration - joint_acceleration)
}

/// τ_ext from the current: the motor equation (1a) gives the spring torque from the current,
/// τ_s = τ_s(δ) + R·J_M·(θ̈m_model − θ̈m) (the encoder-based τ_s(δ) cancels out of it), and
/// the joint equation turns it into τ_ext (N·m). Unbiased where the friction model is right,
/// but carries the current noise amplified by R·μK_T.
pub fn current_torque_estimate(model: &ScrewCableSea, m: &TorqueMeasurement) -> f64 {
    let p = &model.parameters;
    let (motor_acceleration, joint_acceleration) = model_accelerations(model, m);
    let spring_from_encoders = model.spring_torque(model.spring_deflection(m.theta_m, m.q));
    let spring_from_current = spring_from_encoders
        + p.reduction * p.motor_inertia * (motor_acceleration - m.motor_acceleration);
    // Joint equation with the current-based spring torque in place of the encoders' one.
    p.load_inertia * (m.joint_acceleration - joint_acceleration) + spring_from_encoders
        - spring_from_current
}

/// Noise settings of the [`FusedTorqueEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FusionNoise {
    /// Standard deviation of the encoder (spring) estimate's noise (N·m).
    pub spring: f64,
    /// Standard deviation of the current estimate's noise (N·m).
    pub current: f64,
    /// Random-walk intensity of the true torque (N·m/√s): how fast τ_ext may change.
    pub torque_rate: f64,
    /// Random-walk intensity of the spring estimate's bias (N·m/√s): how fast the bias may
    /// change (with the load, the deflection sign, the temperature).
    pub bias_rate: f64,
}

/// The two estimates fused by a Kalman filter on x = [τ_ext, b] (N·m), b the bias of the
/// spring estimate: z_spring = τ_ext + b + v_s, z_current = τ_ext + v_c, both states random
/// walks. High frequencies come from the precise encoders, the level from the unbiased
/// current. Allocation-free, fixed size.
///
/// ```
/// use sinew_identify::torque::{FusedTorqueEstimator, FusionNoise};
///
/// let noise = FusionNoise { spring: 0.01, current: 0.3, torque_rate: 20.0, bias_rate: 0.5 };
/// let mut kf = FusedTorqueEstimator::new(noise, 1e-3);
/// // A spring estimate 0.4 N·m high, a noisy-free current one: the bias is learned.
/// for _ in 0..5000 {
///     kf.update(2.4, 2.0);
/// }
/// assert!((kf.torque() - 2.0).abs() < 1e-3);
/// assert!((kf.bias() - 0.4).abs() < 1e-3);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FusedTorqueEstimator {
    state: Vector2<f64>,
    covariance: Matrix2<f64>,
    process: Matrix2<f64>,
    noise: FusionNoise,
    initialised: bool,
}

impl FusedTorqueEstimator {
    /// A filter for samples every `dt` s.
    pub fn new(noise: FusionNoise, dt: f64) -> Self {
        Self {
            state: Vector2::zeros(),
            covariance: Matrix2::zeros(),
            process: Matrix2::from_diagonal(&Vector2::new(
                noise.torque_rate.powi(2) * dt,
                noise.bias_rate.powi(2) * dt,
            )),
            noise,
            initialised: false,
        }
    }

    /// One step with the spring and current estimates (N·m); returns the fused τ_ext (N·m).
    pub fn update(&mut self, spring: f64, current: f64) -> f64 {
        if !self.initialised {
            // Start from the current estimate with its uncertainty; bias unknown (1 N·m).
            self.state = Vector2::new(current, spring - current);
            self.covariance = Matrix2::from_diagonal(&Vector2::new(
                self.noise.current.powi(2),
                self.noise.current.powi(2) + 1.0,
            ));
            self.initialised = true;
        }
        // Predict: both random walks.
        self.covariance += self.process;
        // Sequential scalar updates, z = h·x + v.
        self.correct(Vector2::new(1.0, 1.0), spring, self.noise.spring.powi(2));
        self.correct(Vector2::new(1.0, 0.0), current, self.noise.current.powi(2));
        self.state[0]
    }

    fn correct(&mut self, h: Vector2<f64>, z: f64, variance: f64) {
        let ph = self.covariance * h;
        let innovation_variance = h.dot(&ph) + variance;
        let gain = ph / innovation_variance;
        self.state += gain * (z - h.dot(&self.state));
        // Joseph form keeps the covariance symmetric positive semi-definite.
        let a = Matrix2::identity() - gain * h.transpose();
        self.covariance = a * self.covariance * a.transpose() + gain * gain.transpose() * variance;
    }

    /// The fused τ_ext (N·m).
    pub fn torque(&self) -> f64 {
        self.state[0]
    }

    /// The estimated bias of the spring estimate (N·m).
    pub fn bias(&self) -> f64 {
        self.state[1]
    }
}

/// One static load point of a Fig. 7 experiment: a known mass held still at a joint angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticLoad {
    /// Joint angle q (rad).
    pub q: f64,
    /// τ_ext (N·m), −m·g·l·sin q.
    pub external_torque: f64,
}

/// How the drive's measurements are made noisy and biased in [`static_load_measurements`]:
/// the bench's sensors and a mounting error of the joint encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticLoadSensors {
    /// Encoder resolutions and current noise (the bench's [`SensorModel`]).
    pub sensors: SensorModel,
    /// Zero offset of the joint encoder (rad): a mounting error, a bias of the spring estimate.
    pub joint_encoder_offset: f64,
}

/// The measurements at `samples` instants of each static load, made on the `truth` model: the
/// exact static equilibrium (spring torque = −τ_ext, solved by Newton on the truth's spring
/// with its effects; current from eq. 1a at rest), then quantised, offset and noisy. Returns
/// (true τ_ext, measurement) pairs.
pub fn static_load_measurements(
    truth: &ScrewCableSea,
    loads: &[StaticLoad],
    samples: usize,
    drive: &StaticLoadSensors,
    seed: u64,
) -> Vec<(f64, TorqueMeasurement)> {
    let p = &truth.parameters;
    let mut noise = Gaussian::new(seed);
    let sensors = &drive.sensors;
    let mut out = Vec::with_capacity(loads.len() * samples);
    for load in loads {
        // τ_s(δ) = −τ_ext, Newton from the linear spring's deflection.
        let target = -load.external_torque;
        let mut deflection = target / p.stiffness;
        for _ in 0..50 {
            let h = 1e-9;
            let f = truth.spring_torque(deflection) - target;
            let slope = (truth.spring_torque(deflection + h) - truth.spring_torque(deflection - h))
                / (2.0 * h);
            deflection -= f / slope;
        }
        let theta_m = (load.q + deflection) * p.reduction;
        // At rest, eq. (1a): μK_T i = τ_s/R (smoothed dry friction vanishes at zero speed).
        let current =
            truth.spring_torque(deflection) / (p.reduction * p.efficiency * p.torque_constant);
        for _ in 0..samples {
            out.push((
                load.external_torque,
                TorqueMeasurement {
                    current: sensors.current(current, &mut noise),
                    theta_m: sensors.motor_angle(theta_m),
                    q: sensors.joint_angle(load.q + drive.joint_encoder_offset),
                    ..TorqueMeasurement::default()
                },
            ));
        }
    }
    out
}
