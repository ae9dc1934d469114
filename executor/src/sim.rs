//! The simulator backend: the plant integrated at a high rate (RK4) from its own parameter set,
//! with encoder quantisation, current noise and an external torque input.

use std::f64::consts::TAU;

use nalgebra::SVector;
use sinew_actuators::{McKibbenPair, ScrewCableSea, StiffSea};
use sinew_dynamics::{
    ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, Integrator, Linearization, Rk4,
};

use crate::backend::{Backend, BackendError, Measurement};
use crate::{Estimator, EstimatorError};

/// A plant model whose external joint torque can be set (N·m).
pub trait ExternalTorqueInput {
    /// Sets the external joint torque τ_ext (N·m).
    fn set_external_torque(&mut self, torque: f64);
}

impl ExternalTorqueInput for ScrewCableSea {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

impl ExternalTorqueInput for McKibbenPair {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

impl ExternalTorqueInput for StiffSea {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

/// Settings of [`SimBackend`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    /// Integration rate of the plant (Hz), 20 kHz by default.
    pub rate_hz: f64,
    /// Motor encoder resolution (counts per revolution); 0 = no quantisation.
    pub motor_encoder_counts: u32,
    /// Joint encoder resolution (counts per revolution); 0 = no quantisation.
    pub joint_encoder_counts: u32,
    /// Standard deviation of the current actually applied around the command (A).
    pub current_noise_std: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for SimConfig {
    /// 20 kHz, 4096-count motor encoder (12 bit), 2^19-count joint encoder, 10 mA current noise.
    fn default() -> Self {
        Self {
            rate_hz: 20_000.0,
            motor_encoder_counts: 4096,
            joint_encoder_counts: 1 << 19,
            current_noise_std: 0.01,
            seed: 1,
        }
    }
}

/// A simulated actuator: the "real" plant of a simulation, integrated with RK4 at
/// [`SimConfig::rate_hz`] from its own (possibly biased) parameters.
pub struct SimBackend<M> {
    plant: M,
    config: SimConfig,
    state: SVector<f64, 4>,
    time: f64,
    applied: f64,
    rng: u64,
    external_torque: Option<Box<dyn Fn(f64) -> f64 + Send>>,
}

impl<M: ContinuousDynamics<4, 1> + ExternalTorqueInput> SimBackend<M> {
    /// A simulator of `plant` starting at rest at x0 = 0, t = 0.
    pub fn new(plant: M, config: SimConfig) -> Self {
        Self {
            plant,
            config,
            state: SVector::zeros(),
            time: 0.0,
            applied: 0.0,
            rng: config.seed.max(1),
            external_torque: None,
        }
    }

    /// Starts from state x0 (the plant's state units).
    pub fn with_state(mut self, x0: SVector<f64, 4>) -> Self {
        self.state = x0;
        self
    }

    /// An external joint torque profile τ_ext(t) (N·m, t in s).
    pub fn with_external_torque(mut self, profile: impl Fn(f64) -> f64 + Send + 'static) -> Self {
        self.external_torque = Some(Box::new(profile));
        self
    }

    /// The true plant state (for evaluation; a controller must use [`Backend::read`]).
    pub fn true_state(&self) -> &SVector<f64, 4> {
        &self.state
    }

    /// The plant model.
    pub fn plant(&self) -> &M {
        &self.plant
    }

    /// Gaussian noise (see [`gaussian`]).
    fn gaussian(&mut self) -> f64 {
        gaussian(&mut self.rng)
    }
}

/// The board's Kalman filter for a [`SimBackend`] plant, sampled at `rate_hz` (Hz): the
/// linearisation at rest of `linear_model` (the caller removes its Coulomb friction, which
/// then enters as process noise), a random acceleration of intensity 10⁴ (rad/s²)²·s on the
/// motor and 10² on the joint, encoder variances step²/12 from the quantisation of `sim`, and
/// the spring (`reduction` R (–), `stiffness` k (N·m/rad)) for the torque estimate.
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_executor::{sim_estimator, SimConfig};
///
/// let mut linear = ScrewCableSea::paper();
/// linear.parameters.coulomb_friction = 0.0;
/// let p = linear.parameters;
/// let estimator = sim_estimator(linear, p.reduction, p.stiffness, &SimConfig::default(), 5000.0).unwrap();
/// assert_eq!(estimator.spring(), Some((p.reduction, p.stiffness)));
/// ```
pub fn sim_estimator<M: ContinuousDynamics<4, 1>>(
    linear_model: M,
    reduction: f64,
    stiffness: f64,
    sim: &SimConfig,
    rate_hz: f64,
) -> Result<Estimator, EstimatorError> {
    // Continuous A_c, B_c by AD: an explicit-Euler step of 1 s is x + ẋ.
    let mut lin = Linearization::default();
    Discretized::new(linear_model, ExplicitEuler, 1.0).linearize(
        &SVector::zeros(),
        &SVector::zeros(),
        &mut lin,
    );
    let variance = |counts: u32| {
        if counts == 0 {
            // An unquantised encoder still gets a tiny variance: R must be positive definite.
            1e-12
        } else {
            (TAU / counts as f64).powi(2) / 12.0
        }
    };
    Estimator::from_continuous(
        lin.f_x - nalgebra::SMatrix::<f64, 4, 4>::identity(),
        lin.f_u.column(0).into_owned(),
        1.0 / rate_hz,
        nalgebra::SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        nalgebra::SMatrix::from_diagonal(&SVector::from([
            variance(sim.motor_encoder_counts),
            variance(sim.joint_encoder_counts),
        ])),
    )?
    .with_spring(reduction, stiffness)
}

/// Gaussian noise by Box–Muller on a xorshift64* stream (deterministic per seed).
pub(crate) fn gaussian(rng: &mut u64) -> f64 {
    let mut uniform = || {
        *rng ^= *rng >> 12;
        *rng ^= *rng << 25;
        *rng ^= *rng >> 27;
        ((rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (u1, u2) = (uniform(), uniform());
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

pub(crate) fn quantise(angle: f64, counts: u32) -> f64 {
    if counts == 0 {
        return angle;
    }
    let step = TAU / counts as f64;
    (angle / step).floor() * step
}

impl<M: ContinuousDynamics<4, 1> + ExternalTorqueInput> Backend for SimBackend<M> {
    type Measurement = Measurement;

    fn read(&mut self) -> Result<Measurement, BackendError> {
        Ok(Measurement {
            time: self.time,
            motor_angle: quantise(self.state[0], self.config.motor_encoder_counts),
            joint_angle: quantise(self.state[2], self.config.joint_encoder_counts),
            current: self.applied,
        })
    }

    fn write_command(&mut self, command: &SVector<f64, 1>) -> Result<(), BackendError> {
        let current = command[0];
        if !current.is_finite() {
            return Err(BackendError::BadCommand { value: current });
        }
        self.applied = current + self.config.current_noise_std * self.gaussian();
        Ok(())
    }

    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        let h = 1.0 / self.config.rate_hz;
        let u = SVector::from([self.applied]);
        while self.time + 0.5 * h < t {
            if let Some(profile) = &self.external_torque {
                let tau = profile(self.time);
                self.plant.set_external_torque(tau);
            }
            self.state = Rk4.integrate(&self.plant, &self.state, &u, h);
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
