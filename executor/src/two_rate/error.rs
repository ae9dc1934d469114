//! Why a two-rate set-up or run failed.

use sinew_ddp::ProblemError;

use crate::{EstimatorError, ExecutorError, LimitsError};

/// Why a two-rate set-up or run failed; each variant names the cause.
#[derive(Debug, thiserror::Error)]
pub enum TwoRateError {
    /// A state limit is not a finite value > 0.
    #[error("{option} {value}: must be a finite value > 0")]
    Limit {
        /// The command-line option that sets it.
        option: &'static str,
        /// The value given.
        value: f64,
    },
    /// The MPC's problem or options are invalid.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The feedback law's limits are invalid.
    #[error(transparent)]
    FeedbackLimits(#[from] LimitsError),
    /// The Kalman filter could not be built.
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
    /// The executor refused its configuration or failed during the run.
    #[error(transparent)]
    Executor(#[from] ExecutorError),
    /// No pair of pressures holds the McKibben link at this angle (rad).
    #[error("no holding pressures at {angle} rad")]
    NoHoldingPressures {
        /// The angle asked for (rad).
        angle: f64,
    },
}
