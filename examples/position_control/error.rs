//! Why the example failed.

use sinew::can::two_rate::{TwoRateOnError, MIT_MODEL};
use sinew::executor::two_rate::TwoRateError;
use sinew::executor::EstimatorError;
use sinew_cli::report::ReportError;

/// What failed, and where.
#[derive(Debug, thiserror::Error)]
pub enum PositionControlError {
    /// `--backend mit-udp:…` (or `mit:…`) with an actuator the motor does not simulate.
    #[error("--backend mit drives --actuator stiff-sea only (the simulated motor model {MIT_MODEL}), not --actuator {actuator}")]
    MitActuator {
        /// The `--actuator` given.
        actuator: &'static str,
    },
    /// `--actuator mckibben` with a CAN backend.
    #[error("--actuator mckibben with --backend can: the CAN protocol carries the two-mass actuators only (one current)")]
    CanMckibben,
    /// State limits with the MIT backend, which runs no constrained MPC.
    #[error("--deflection-limit / --speed-limit are not available with --backend mit-udp")]
    MitStateLimits,
    /// The board's Kalman filter of a two-mass SEA could not be built.
    #[error("the Kalman filter: {0}")]
    Estimator(#[from] EstimatorError),
    /// A simulated two-rate run (or the McKibben pair's rest state) failed.
    #[error("the two-rate run: {0}")]
    TwoRate(#[from] TwoRateError),
    /// A run behind a CAN or MIT backend failed.
    #[error("the two-rate run on --backend: {0}")]
    Backend(#[from] TwoRateOnError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}
