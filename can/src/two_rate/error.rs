//! Why a two-rate run on a chosen backend failed.

use sinew_executor::two_rate::TwoRateError;
use sinew_executor::{BackendError, EstimatorError};

use crate::mit::ModelTableError;
use crate::TransportError;

/// Why a two-rate run on a chosen backend failed; each variant names the cause.
#[derive(Debug, thiserror::Error)]
pub enum TwoRateOnError {
    /// A `--backend` value that is none of the known forms.
    #[error(
        "`{given}`: expected sim, can-udp:HOST:PORT, can:IFACE, mit-udp:HOST:PORT or mit:IFACE"
    )]
    UnknownBackend {
        /// The value given.
        given: String,
    },
    /// [`run_two_rate_on`](super::run_two_rate_on) was given an MIT motor, which needs the
    /// torque constant: [`run_two_rate_mit`](super::run_two_rate_mit) runs it.
    #[error("an MIT motor runs through run_two_rate_mit (it needs K_T)")]
    MitNeedsDesign,
    /// The set-up or the run failed.
    #[error(transparent)]
    TwoRate(#[from] TwoRateError),
    /// The host's Kalman filter could not be built.
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
    /// The transport could not be opened, or its log created.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The backend could not connect.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The MIT motor model is not in the table.
    #[error(transparent)]
    MitModel(#[from] ModelTableError),
}
