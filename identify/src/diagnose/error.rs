//! The ways the workflow fails.

use crate::fit::FitError;

/// A failure of the workflow.
#[derive(Debug, thiserror::Error)]
pub enum DiagnoseError {
    /// The nominal fit failed.
    #[error("nominal fit: {0}")]
    Fit(#[from] FitError),
    /// An option is out of range.
    #[error("diagnose option `{option}` = {value}: {reason}")]
    BadOption {
        /// The option.
        option: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// The log has no held-out window.
    #[error("{file}: no held-out window (log too short for the hold-out split)")]
    NoHeldout {
        /// The log.
        file: String,
    },
}
