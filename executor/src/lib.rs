//! # sinew-executor
//!
//! Two-rate deployment (DESIGN "Two-rate deployment", REFERENCE §7): the host runs the MPC at
//! ~1 kHz and publishes a [`Policy`] (knots of u*, x*, K); the motor board evaluates it at
//! ~5 kHz with a [`FeedbackLaw`], i* = u*(t) + K(t)(x̂ − x*(t)), on the state x̂ of a two-mass
//! Kalman [`Estimator`] fed by the motor and joint encoders.
//!
//! This is the board's code: `no_std` (build with `default-features = false`), no allocation,
//! fixed-size nalgebra matrices, errors as values, and a [`FeedbackLaw::command`] that never
//! panics and always returns a finite current within the limits. The `std` feature (default)
//! adds the host-side [`Estimator::from_continuous`] and the host-side executor: [`Executor`]
//! is generic over the state and input sizes (NX, NU) and a [`StateEstimator`] that reads the
//! [`Backend`]'s sample type — the two-mass [`Estimator`] on a [`SimBackend`] (4 states, 1
//! current), or the [`McKibbenEstimator`] on a [`McKibbenSim`] (the antagonistic McKibben
//! pair: 4 states, 2 pressure references).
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
//! current = command.current[0];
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
mod policy;
#[cfg(feature = "std")]
mod realtime;
#[cfg(feature = "std")]
mod sim;

#[cfg(feature = "std")]
pub use backend::{Backend, BackendError, Measurement, StateEstimator};
pub use estimator::{Estimator, EstimatorError, ModelMatrix, TwoMassFilter};
#[cfg(feature = "std")]
pub use executor::{
    ComputeDelay, Executor, ExecutorConfig, ExecutorError, PolicyTerms, RunStats, Sample,
};
pub use feedback::{Command, CommandMode, FeedbackLaw, LimitsError, SafeMode, SequenceError};
pub use kalman::{KalmanFilter, LinearTransition, TransitionModel};
#[cfg(feature = "std")]
pub use linearized::Linearized;
#[cfg(feature = "std")]
pub use mckibben::{
    holding_pressures, McKibbenEstimator, McKibbenNoise, McKibbenSim, McKibbenSimConfig,
    PneumaticModel, PressureMeasurement,
};
pub use measurement::{two_mass_encoders, LinearSensor, MeasurementModel, MIN_VARIANCE};
pub use policy::{KnotQuantity, Policy, PolicyError};
#[cfg(feature = "std")]
pub use realtime::RealtimeStats;
#[cfg(feature = "std")]
pub use sim::{sim_estimator, ExternalTorqueInput, SimBackend, SimConfig};
