//! # sinew-identify
//!
//! Identification of the Sinew actuator models from bench logs (paper §4, Fig. 6 and 7;
//! docs/reference.md §1 and §5):
//!
//! - [`BenchLog`]: CSV logs in SI units with errors naming file, line and column;
//!   [`smoothed_derivative`] (Savitzky–Golay) for velocities;
//! - [`Excitation`]: chirp, Schroeder multisine, PRBS, speed plateaus;
//! - [`simulate_bench`]: synthetic logs from any [`ScrewCableSea`](sinew_actuators::ScrewCableSea)
//!   with any effects, under the paper's low-gain PID bench, with quantisation and noise;
//! - [`fit`]: output-error Levenberg–Marquardt over re-initialised [`Windows`], log-parameters,
//!   AD Jacobians, standard errors, correlations, identifiability warnings, held-out errors;
//! - [`diagnose`]: the discrepancy workflow — where model and log disagree, which effect of
//!   the library is missing, added and refitted while it pays, or `unexplained`;
//! - [`model`], [`named_log`], [`generic_fit`]: identification of any [`model::Parametric`]
//!   model (the built-in ones: screw-cable, stiff SEA, McKibben pair, servo-pendulum) from CSV
//!   logs with named columns and `# key = value` constants, several logs at once, scored on
//!   logs the fit did not see;
//! - [`generic_diagnose`], [`effects`]: the discrepancy workflow for any model that declares
//!   the balances of its equations effects may enter ([`generic_diagnose::Diagnosable`]), with
//!   one typed effect library; [`servo`]: the `servo-pendulum` model (a geared position servo
//!   with stick–slip friction) and its workflow on real logs;
//! - [`torque`]: online joint-torque estimation from the encoders, from the current, and both
//!   fused by a Kalman filter.
#![deny(missing_docs)]

mod bench;
mod diagnose;
pub mod effects;
mod evaluation;
mod excitation;
mod fit;
pub mod generic_diagnose;
pub mod generic_fit;
mod lm;
mod log;
pub mod model;
pub mod named_log;
mod noise;
mod parallel;
mod problem;
mod sensors;
pub mod servo;
mod smoothing;
mod stepping;
pub mod torque;
mod window_starts;
mod windows;

pub use bench::{simulate_bench, BenchConfig, BenchError, Pid};
pub use diagnose::{
    diagnose, Balance as EffectBalance, CandidateScore, ConditionBin, DiagnoseError,
    DiagnoseOptions, Diagnosis, EffectEvidence, FoundEffect, Localisation, Report, RevealingPlot,
    StepTiming, Verdict,
};
pub use excitation::{prbs_period, Excitation};
pub use fit::{
    default_free_parameters, evaluate, fit, predict, stable_substeps, stable_substeps_for_log,
    Evaluation, Fit, FitError, FitOptions, FitReport, MotorTorqueGain, ParameterEstimate, Signals,
};
pub use log::{BenchLog, LogError, MIN_SAMPLES};
pub use noise::Gaussian;
pub use sensors::{
    current_noise_from_samples, encoder_counts_from_steps, quantise, SensorModel, BENCH_ROUNDING,
};
pub use smoothing::smoothed_derivative;
pub use windows::{Window, WindowSet, WindowTrace, Windows};
