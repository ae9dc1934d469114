//! # sinew-executor
//!
//! Two-rate deployment (docs/design.md, "Two-rate deployment", docs/reference.md §7): the host runs the MPC at
//! ~1 kHz and publishes a [`Policy`] (knots of u*, x*, K); the motor board evaluates it at
//! ~5 kHz with a [`FeedbackLaw`], i* = u*(t) + K(t)(x̂ − x*(t)), on the state x̂ of a
//! [`KalmanFilter`] (linear or extended, on any model and any [`MeasurementModel`]; the
//! two-mass [`Estimator`] on the motor and joint encoders is one).
//!
//! This is the board's code: `no_std` (build with `default-features = false`), no allocation,
//! fixed-size nalgebra matrices, errors as values, and a [`FeedbackLaw::command`] that never
//! panics and always returns a finite current within the limits. The `std` feature (default)
//! adds the host side: [`Estimator::from_continuous`], [`Linearized`] (any discrete
//! `Dynamics` as an extended Kalman filter's model), the [`SimBackend`] for any
//! `ContinuousDynamics` read through a [`LinearSensor`] (noise, quantisation) with
//! disturbances as explicit inputs ([`DisturbanceInputs`]), and the [`Executor`], generic over
//! the state and input sizes (NX, NU) and a [`StateEstimator`] that reads the [`Backend`]'s
//! sample type — a [`KalmanFilter`] on a [`SimBackend`] with the same sensor model (the
//! two-mass [`Estimator`], 4 states and 1 current), or the [`McKibbenEstimator`] (the
//! generic extended filter on the antagonistic McKibben pair: 4 states, 2 pressure
//! references) on a [`McKibbenSim`].
//!
//! ```
//! use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector4};
//! use sinew_executor::{CommandMode, Estimator, FeedbackLaw, Policy, SafeMode};
//!
//! let dt = 2e-4; // 5 kHz
//! let a = Matrix4::new(1.0, dt, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 0.0, 1.0);
//! let b = Vector4::new(0.0, 100.0 * dt, 0.0, 0.0);
//! let mut estimator = Estimator::new(a, b, Matrix4::identity() * 1e-6, Matrix2::identity() * 1e-8).unwrap();
//! let mut law: FeedbackLaw<4, 1, 32> =
//!     FeedbackLaw::symmetric(SVector::from([1.0]), SafeMode::motor_velocity_damping(0.01)).unwrap();
//!
//! // The host publishes: hold θm at 0 with a PD gain, 32 knots of 1 ms from t = 0.
//! let k = [SMatrix::<f64, 1, 4>::from_row_slice(&[-5.0, -0.05, 0.0, 0.0]); 32];
//! let policy = Policy::from_slices(0.0, 1e-3, 1, &[SVector::zeros(); 32], &[SVector::zeros(); 32], &k).unwrap();
//! law.set_policy(policy).unwrap();
//!
//! // One board tick: estimate with the last current, then command.
//! let mut current = 0.0;
//! let x_hat = *estimator.update([0.01, 0.0], current);
//! let command = law.command(dt, &x_hat);
//! current = command.input[0];
//! assert_eq!(command.mode, CommandMode::Tracking);
//! assert!(current < 0.0 && current >= -1.0);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
mod backend;
#[cfg(feature = "std")]
mod discretize;
mod estimator;
#[cfg(feature = "std")]
mod executor;
mod feedback;
#[cfg(feature = "std")]
mod handoff;
mod kalman;
#[cfg(feature = "std")]
mod linearized;
#[cfg(feature = "std")]
mod mckibben;
mod measurement;
mod model_check;
mod policy;
#[cfg(feature = "std")]
mod realtime;
#[cfg(feature = "std")]
mod sim;
#[cfg(feature = "std")]
pub mod two_rate;

#[cfg(feature = "std")]
pub use backend::{Backend, BackendError, SensorReading, StateEstimator};
pub use estimator::{Estimator, TwoMassFilter};
#[cfg(feature = "std")]
pub use executor::{
    ComputeDelay, Executor, ExecutorConfig, ExecutorError, PolicyTerms, RunStats, Sample,
};
pub use feedback::{Command, CommandMode, FeedbackLaw, LimitsError, SafeMode, SequenceError};
pub use kalman::{KalmanFilter, LinearTransition, TransitionModel};
#[cfg(feature = "std")]
pub use linearized::{Linearized, ModelFilter};
#[cfg(feature = "std")]
pub use mckibben::{
    holding_pressures, mckibben_sim, JointDisturbance, McKibbenEstimator, McKibbenFilter,
    McKibbenNoise, McKibbenSim, McKibbenSimConfig, PneumaticModel,
};
pub use measurement::{
    encoder_step, two_mass_encoders, LinearSensor, MeasurementModel, Rounding, MIN_VARIANCE,
};
pub use model_check::{EstimatorError, ModelMatrix};
pub use policy::{KnotQuantity, Policy, PolicyError};
#[cfg(feature = "std")]
pub use realtime::RealtimeStats;
#[cfg(feature = "std")]
pub use sim::{
    quantise, sim_estimator, DisturbanceInputs, ExternalTorqueInput, SimBackend, SimConfig,
    SimSettings, SimSetup, TwoMassSim,
};
