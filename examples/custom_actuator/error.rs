//! Why the example failed.

use sinew::executor::{BackendError, EstimatorError, ExecutorError, LimitsError};
use sinew::identify::generic_diagnose::ModelDiagnoseError;
use sinew::identify::generic_fit::GenericFitError;
use sinew::prelude::{ProblemError, SolveError};
use sinew_cli::report::ReportError;

/// What failed, and where.
#[derive(Debug, thiserror::Error)]
pub enum CustomActuatorError {
    /// `--duration` leaves no time after the step for the figures.
    #[error("--duration {value} s must be finite and over {minimum} s (twice the step time)")]
    Duration {
        /// The value given (s).
        value: f64,
        /// The shortest accepted (s).
        minimum: f64,
    },
    /// The DDP problem or the MPC built on it is invalid.
    #[error("the position-step problem: {0}")]
    Problem(#[from] ProblemError),
    /// The DDP solve failed.
    #[error("the position-step solve: {0}")]
    Solve(#[from] SolveError),
    /// The feedback law's current limit is invalid.
    #[error("the feedback law's current limit: {0}")]
    Limits(#[from] LimitsError),
    /// The encoders or the extended Kalman filter are invalid.
    #[error("the joint's sensors or filter: {0}")]
    Estimator(#[from] EstimatorError),
    /// A two-rate run failed.
    #[error("the two-rate run: {0}")]
    Executor(#[from] ExecutorError),
    /// The simulated identification bench failed while recording log `log` (0–5).
    #[error("the simulated bench, log {log}: {source}")]
    Bench {
        /// Which of the bench logs.
        log: usize,
        /// What the simulator said.
        source: BackendError,
    },
    /// The generic fit of the joint's parameters failed.
    #[error("identifying the joint: {0}")]
    Fit(#[from] GenericFitError),
    /// The discrepancy workflow on the joint failed.
    #[error("diagnosing the joint: {0}")]
    Diagnose(#[from] ModelDiagnoseError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}
