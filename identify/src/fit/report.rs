//! What a fit gives: the fitted model and its report (estimates, uncertainties, errors,
//! warnings), as written to `report.json`.

use serde::Serialize;
use sinew_actuators::{ScrewCableParameter, ScrewCableSea};

use super::options::FitOptions;
use crate::evaluation::{Evaluation, Signals};

/// One parameter in a [`FitReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterEstimate {
    /// Its name ([`ScrewCableParameter::name`]).
    pub name: &'static str,
    /// Its SI unit.
    pub unit: &'static str,
    /// The start value.
    pub initial: f64,
    /// The fitted (or fixed) value.
    pub value: f64,
    /// True when fitted, false when held at its start value.
    pub free: bool,
    /// Standard error (unit of the parameter; 0 for a fixed one).
    pub standard_error: f64,
    /// Standard error / |value| (–).
    pub relative_standard_error: f64,
}

/// μ·K_T, the identifiable product, with its standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MotorTorqueGain {
    /// μ·K_T (N·m/A).
    pub value: f64,
    /// Its standard error (N·m/A).
    pub standard_error: f64,
}

/// The result of a fit, as written to `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// `screw-cable`.
    pub model: &'static str,
    /// The dry-friction law of the simulations (`smooth` or `stick_slip`).
    pub friction_law: &'static str,
    /// The switched-on effects.
    pub effects: Vec<&'static str>,
    /// Every parameter of the model (free and fixed).
    pub parameters: Vec<ParameterEstimate>,
    /// The names of the fitted parameters, in the order of `correlation`.
    pub free_parameters: Vec<&'static str>,
    /// Number of fitted parameters p.
    pub parameter_count: usize,
    /// Correlation matrix of the fitted parameters (–).
    pub correlation: Vec<Vec<f64>>,
    /// μ·K_T.
    pub motor_torque_gain: MotorTorqueGain,
    /// On the training windows.
    pub training: Evaluation,
    /// On the held-out windows (zero samples when none are held out).
    pub heldout: Evaluation,
    /// The noise scales σ weighting the signals (rad): the training RMSE of the first pass.
    pub signal_weights: Signals,
    /// Lag-1 autocorrelation of the training residuals (–), for effective-N corrections
    /// (docs/reference.md §5). The standard errors do not assume white residuals: they come from the
    /// cluster-robust (sandwich) covariance over the training windows.
    pub residual_autocorrelation: f64,
    /// Condition number of the correlation matrix of the estimates (–).
    pub condition_number: f64,
    /// RK4 steps per sample used.
    pub substeps: usize,
    /// Levenberg–Marquardt iterations (both passes).
    pub iterations: usize,
    /// True when the last pass met the tolerance before the iteration limit.
    pub converged: bool,
    /// Identifiability and convergence warnings, in words.
    pub warnings: Vec<String>,
    /// Training and held-out window counts.
    pub windows: (usize, usize),
    /// The options used.
    pub options: FitOptions,
}

/// A fitted model and its report.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The model with the fitted parameters (effects and structure as given).
    pub model: ScrewCableSea,
    /// Estimates, uncertainties, errors, warnings.
    pub report: FitReport,
}

/// Every parameter of `model` (free and fixed) with its start value in `initial` and its
/// standard error (`standard_errors` in the order of `free`; 0 for a fixed one).
pub(crate) fn parameter_estimates(
    initial: &ScrewCableSea,
    model: &ScrewCableSea,
    free: &[ScrewCableParameter],
    standard_errors: &[f64],
) -> Vec<ParameterEstimate> {
    model
        .available_parameters()
        .into_iter()
        .map(|q| {
            let value = model.parameter(q).unwrap_or(0.0);
            let index = free.iter().position(|&f| f == q);
            let standard_error = index.map_or(0.0, |i| standard_errors[i]);
            ParameterEstimate {
                name: q.name(),
                unit: q.unit(),
                initial: initial.parameter(q).unwrap_or(0.0),
                value,
                free: index.is_some(),
                standard_error,
                relative_standard_error: if value != 0.0 {
                    standard_error / value.abs()
                } else {
                    0.0
                },
            }
        })
        .collect()
}
