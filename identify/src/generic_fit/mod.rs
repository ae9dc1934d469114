//! Fitting any [`Parametric`] model to named-column logs: output error over whole logs
//! simulated from their first sample, several logs at once with shared parameters and their
//! own constants, bounded Levenberg–Marquardt with Jacobians from dual numbers (one forward
//! pass per parameter), and scores (MAE, RMSE) on logs the fit did not see.

mod error;
mod simulate;

use nalgebra::{Const, DMatrix, DVector, U1};
use sinew_dynamics::num_dual::DualSVec64;

use crate::lm::{levenberg_marquardt, StepTolerance, Stopping};
use crate::model::{ParameterInfo, Parametric};
use crate::named_log::SignalLog;

pub use error::GenericFitError;
pub use simulate::{simulate, simulate_with};

/// Parameters per dual-number pass of the Jacobian.
const CHUNK: usize = 4;

/// The loss of the output error a fit minimises.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// Σ e²: least squares.
    Squared,
    /// Σ δ²(√(1 + (e/δ)²) − 1): quadratic below δ, ≈ δ·|e| above it, so the fit minimises
    /// the mean absolute error the logs are scored with, and a few large errors (a
    /// stick–slip event a few steps early) do not dominate. δ in output units.
    PseudoHuber {
        /// The threshold δ (output units, rad for angles).
        delta: f64,
    },
}

impl Loss {
    /// The residual r̃ with r̃² = 2ρ(e), and dr̃/de.
    fn transform(self, e: f64) -> (f64, f64) {
        match self {
            Loss::Squared => (e, 1.0),
            Loss::PseudoHuber { delta } => {
                let root = (1.0 + (e / delta).powi(2)).sqrt();
                let rho = delta * delta * (root - 1.0);
                let r = (2.0 * rho).sqrt().copysign(e);
                // ρ'(e) = e/√(1 + (e/δ)²); dr̃/de = ρ'/r̃, → 1 as e → 0.
                let slope = if r.abs() < 1e-300 {
                    1.0
                } else {
                    (e / root) / r
                };
                (r, slope)
            }
        }
    }
}

/// Options of [`fit_model`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenericFitOptions {
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Relative cost decrease below which the fit has converged.
    pub tolerance: f64,
    /// The loss of the output error.
    pub loss: Loss,
}

impl Default for GenericFitOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-6,
            loss: Loss::Squared,
        }
    }
}

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FittedParameter {
    /// Its description.
    pub info: ParameterInfo,
    /// The estimate.
    pub value: f64,
    /// Standard error from the Gauss–Newton covariance σ²(JᵀJ)⁻¹ (NaN if singular).
    pub standard_error: f64,
    /// True when the estimate sits on a bound.
    pub at_bound: bool,
}

/// The result of [`fit_model`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GenericFit {
    /// The estimates, in the model's order.
    pub parameters: Vec<FittedParameter>,
    /// ½‖r‖² at the estimate (rad²).
    pub cost: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Converged before the iteration limit.
    pub converged: bool,
    /// The training logs' scores at the estimate.
    pub training: Vec<LogScore>,
}

impl GenericFit {
    /// The parameter values, in the model's order.
    pub fn theta(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }
}

/// Simulated against measured outputs on one log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LogScore {
    /// The log's file name.
    pub file: String,
    /// Mean over samples and outputs of |y_sim − y_log| (output units, rad for angles).
    pub mae: f64,
    /// Root mean square of y_sim − y_log.
    pub rmse: f64,
    /// Samples scored.
    pub samples: usize,
}

fn check_theta<const NX: usize, const NY: usize>(
    model: &impl Parametric<NX, NY>,
    theta: &[f64],
) -> Result<Vec<ParameterInfo>, GenericFitError> {
    let infos = model.parameters();
    if infos.len() != theta.len() {
        return Err(GenericFitError::ParameterCount {
            expected: infos.len(),
            found: theta.len(),
        });
    }
    for (info, &value) in infos.iter().zip(theta) {
        if !(value >= info.lower && value <= info.upper) {
            return Err(GenericFitError::OutOfBounds {
                name: info.name.into(),
                value,
                unit: info.unit.into(),
                lower: info.lower,
                upper: info.upper,
            });
        }
    }
    Ok(infos)
}

/// Scores a model with parameters `theta` on each log (simulated from its first sample).
pub fn evaluate_model<M, const NX: usize, const NY: usize>(
    model: &M,
    theta: &[f64],
    logs: &[SignalLog],
) -> Result<Vec<LogScore>, GenericFitError>
where
    M: Parametric<NX, NY>,
{
    if logs.is_empty() {
        return Err(GenericFitError::NoLogs);
    }
    if theta.len() != model.parameters().len() {
        return Err(GenericFitError::ParameterCount {
            expected: model.parameters().len(),
            found: theta.len(),
        });
    }
    logs.iter()
        .map(|log| {
            let (mut abs, mut sq, mut n) = (0.0, 0.0, 0usize);
            simulate_with(model, theta, log, |k, y| {
                for (j, yj) in y.iter().enumerate() {
                    let e = yj - log.y[k][j];
                    abs += e.abs();
                    sq += e * e;
                    n += 1;
                }
            })?;
            Ok(LogScore {
                file: log.file_name(),
                mae: abs / n as f64,
                rmse: (sq / n as f64).sqrt(),
                samples: log.t.len(),
            })
        })
        .collect()
}

/// The mean of the logs' MAE.
pub fn mean_mae(scores: &[LogScore]) -> f64 {
    scores.iter().map(|s| s.mae).sum::<f64>() / scores.len().max(1) as f64
}

/// Output-error residuals of all logs (samples 1.., every output), and their Jacobian with
/// respect to θ when asked (one dual-number pass per parameter).
fn residuals<M, const NX: usize, const NY: usize>(
    model: &M,
    logs: &[SignalLog],
    loss: Loss,
    theta: &DVector<f64>,
    jacobian: Option<&mut DMatrix<f64>>,
) -> Result<DVector<f64>, GenericFitError>
where
    M: Parametric<NX, NY>,
{
    let rows: usize = logs.iter().map(|l| (l.t.len() - 1) * NY).sum();
    let mut r = DVector::zeros(rows);
    let mut slope = DVector::zeros(rows);
    let theta_f: Vec<f64> = theta.iter().copied().collect();
    let mut row = 0;
    for log in logs {
        simulate_with(model, &theta_f, log, |k, y| {
            if k > 0 {
                for j in 0..NY {
                    (r[row], slope[row]) = loss.transform(y[j] - log.y[k][j]);
                    row += 1;
                }
            }
        })?;
    }
    if let Some(jac) = jacobian {
        let p = theta.len();
        *jac = DMatrix::zeros(rows, p);
        // Chunks of CHUNK parameters per pass: the primal (sin, exp, …) is computed once per
        // chunk instead of once per parameter.
        type D = DualSVec64<CHUNK>;
        for chunk_start in (0..p).step_by(CHUNK) {
            let chunk_end = (chunk_start + CHUNK).min(p);
            let theta_d: Vec<D> = (0..p)
                .map(|i| {
                    let d = D::from_re(theta[i]);
                    if (chunk_start..chunk_end).contains(&i) {
                        d.derivative(i - chunk_start)
                    } else {
                        d
                    }
                })
                .collect();
            let mut row = 0;
            for log in logs {
                simulate_with(model, &theta_d, log, |k, y| {
                    if k > 0 {
                        for j in 0..NY {
                            let eps = y[j].eps.unwrap_generic(Const::<CHUNK>, U1);
                            for c in chunk_start..chunk_end {
                                jac[(row, c)] = slope[row] * eps[c - chunk_start];
                            }
                            row += 1;
                        }
                    }
                })?;
            }
        }
    }
    Ok(r)
}

/// Fits the parameters of `model` to all `logs` at once (shared parameters, each log with its
/// own constants), from `start` (in the model's order, inside the bounds).
///
/// See [`crate::servo::ServoPendulum`] for a worked example on real logs.
pub fn fit_model<M, const NX: usize, const NY: usize>(
    model: &M,
    logs: &[SignalLog],
    start: &[f64],
    options: &GenericFitOptions,
) -> Result<GenericFit, GenericFitError>
where
    M: Parametric<NX, NY>,
{
    if logs.is_empty() {
        return Err(GenericFitError::NoLogs);
    }
    let infos = check_theta(model, start)?;
    let bounds: Vec<(f64, f64)> = infos.iter().map(|i| (i.lower, i.upper)).collect();
    let pass = levenberg_marquardt(
        |theta, jac| residuals(model, logs, options.loss, theta, jac),
        DVector::from_column_slice(start),
        &bounds,
        &Stopping {
            max_iterations: options.max_iterations,
            tolerance: options.tolerance,
            step: StepTolerance::RelativeToBounds,
            stalls: 3,
            max_damping: 1e12,
        },
    )?;
    let mut jac = DMatrix::zeros(0, 0);
    let r = residuals(model, logs, options.loss, &pass.theta, Some(&mut jac))?;
    let dof = (r.len() as f64 - infos.len() as f64).max(1.0);
    let sigma2 = r.norm_squared() / dof;
    let covariance = jac.tr_mul(&jac).try_inverse();
    let theta: Vec<f64> = pass.theta.iter().copied().collect();
    let parameters = infos
        .iter()
        .enumerate()
        .map(|(i, info)| {
            let value = theta[i];
            let width = (info.upper - info.lower).abs();
            FittedParameter {
                info: *info,
                value,
                standard_error: covariance
                    .as_ref()
                    .map_or(f64::NAN, |c| (sigma2 * c[(i, i)]).max(0.0).sqrt()),
                at_bound: (value - info.lower).abs() <= 1e-9 * width
                    || (info.upper - value).abs() <= 1e-9 * width,
            }
        })
        .collect();
    Ok(GenericFit {
        parameters,
        cost: pass.cost,
        iterations: pass.iterations,
        converged: pass.converged,
        training: evaluate_model(model, &theta, logs)?,
    })
}
