//! The one error type of the `sinew` binary and its exit codes.

use std::process::ExitCode;

use sinew::actuators::ParameterError;
use sinew::can::mit::{MitMotorError, MitNodeError, ModelTableError};
use sinew::can::node::NodeError;
use sinew::can::TransportError;
use sinew::executor::{EstimatorError, LimitsError};
use sinew::identify::model::UnknownModelError;
use sinew::identify::{BenchError as BenchLogError, LogError};

use crate::benchmarks::BenchError;
use crate::diagnose::DiagnoseRunError;
use crate::identify::IdentifyError;
use crate::report::ReportError;
use crate::servo::ServoRunError;

/// Why a `sinew` command failed. `main` prints it as `sinew COMMAND: CAUSE` on stderr and
/// exits with [`CliError::exit_code`]:
///
/// | code | meaning |
/// |---|---|
/// | 0 | success |
/// | 1 | the run failed: a solver, a fit, the simulated bench, a transport, writing an output |
/// | 2 | the command line is wrong: an unknown name, a value out of range (clap's own usage errors exit with 2 as well) |
/// | 3 | an input file is unreadable or invalid: a log, a parameter file |
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A command-line value is not acceptable (exit code 2); the text names the option.
    #[error("{0}")]
    Usage(String),
    /// A `--model` name is unknown (exit code 2).
    #[error(transparent)]
    UnknownModel(#[from] UnknownModelError),
    /// `--mit-model` is not in the motor table (exit code 2).
    #[error(transparent)]
    MitModel(#[from] ModelTableError),
    /// A parameter file is unreadable or invalid (exit code 3).
    #[error(transparent)]
    Parameters(#[from] ParameterError),
    /// A bench log is unreadable or invalid (exit code 3).
    #[error(transparent)]
    Log(#[from] LogError),
    /// A log could not be written (exit code 1).
    #[error("writing the log: {0}")]
    WriteLog(#[source] LogError),
    /// `sinew bench` failed (exit code 1).
    #[error(transparent)]
    Bench(#[from] BenchError),
    /// `sinew simulate`'s bench simulation failed (exit code 1).
    #[error(transparent)]
    SimulatedBench(#[from] BenchLogError),
    /// `sinew identify` failed (exit code 3 for its input, 1 otherwise).
    #[error(transparent)]
    Identify(#[from] IdentifyError),
    /// `sinew diagnose` failed (exit code 1).
    #[error(transparent)]
    Diagnose(#[from] DiagnoseRunError),
    /// `sinew evaluate` or `sinew diagnose --model servo-pendulum` failed (exit code 3 for
    /// their input, 1 otherwise).
    #[error(transparent)]
    Servo(#[from] ServoRunError),
    /// An output could not be written (exit code 1).
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A transport could not be opened or failed (exit code 1).
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The virtual board failed (exit code 1).
    #[error(transparent)]
    Node(#[from] NodeError),
    /// The virtual MIT motor failed (exit code 1).
    #[error(transparent)]
    MitNode(#[from] MitNodeError),
    /// The virtual MIT motor's configuration is invalid (exit code 1).
    #[error(transparent)]
    MitMotor(#[from] MitMotorError),
    /// The board's Kalman filter could not be built (exit code 1).
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
    /// The board's current limits are invalid (exit code 1).
    #[error(transparent)]
    Limits(#[from] LimitsError),
}

impl CliError {
    /// The process exit status of this error (see the table of [`CliError`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) | Self::UnknownModel(_) | Self::MitModel(_) => 2,
            Self::Parameters(_)
            | Self::Log(_)
            | Self::Identify(IdentifyError::Log(_) | IdentifyError::Parameter(_))
            | Self::Servo(ServoRunError::Log(_) | ServoRunError::Params(_)) => 3,
            Self::Identify(IdentifyError::UnknownParameter { .. }) => 2,
            _ => 1,
        }
    }
}

impl From<CliError> for ExitCode {
    fn from(e: CliError) -> Self {
        ExitCode::from(e.exit_code())
    }
}
