//! The errors of a generic fit or evaluation.

use std::path::PathBuf;

/// Why a generic fit or evaluation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenericFitError {
    /// No log was given.
    #[error("no log to fit or evaluate")]
    NoLogs,
    /// The simulation left the finite numbers.
    #[error("{file}: the simulation diverged at t = {t} s")]
    Diverged {
        /// The log.
        file: PathBuf,
        /// Time of the first non-finite state (s).
        t: f64,
    },
    /// A parameter vector of the wrong length.
    #[error("{found} parameter values for a model with {expected} parameters")]
    ParameterCount {
        /// The model's count.
        expected: usize,
        /// The count given.
        found: usize,
    },
    /// A start value outside its bounds or not finite.
    #[error("parameter `{name}` = {value} {unit} is outside its bounds [{lower}, {upper}]")]
    OutOfBounds {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: String,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A log that does not fit the model: the wrong number of inputs, outputs or constants
    /// at a sample, too few samples, time not increasing, or a value that is not finite.
    #[error("{file}: {reason}")]
    BadLog {
        /// The log.
        file: PathBuf,
        /// What is wrong, naming the sample (index and time) and the signal.
        reason: String,
    },
}
