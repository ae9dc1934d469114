//! Offline identification (paper Fig. 6): output error over re-initialised windows,
//! Levenberg–Marquardt (Nielsen's damping schedule, Marquardt scaling) on transformed
//! parameters (logarithms of the positive ones), Jacobians from forward-mode AD sensitivities
//! through the integrator, covariance, standard errors, correlations and identifiability
//! warnings (docs/reference.md §5).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use sinew_actuators::{ParameterError, ScrewCableParameter, ScrewCableSea};

use crate::evaluation::{evaluation, lag1_autocorrelation};
pub use crate::evaluation::{Evaluation, Signals};
use crate::lm::{levenberg_marquardt, LmPass, StepTolerance, Stopping};
use crate::log::BenchLog;
use crate::problem::{Problem, Transform};
use crate::windows::{WindowSet, WindowTrace, Windows};

pub(crate) mod options;
mod substeps;

use options::check_options;
pub use options::{FitError, FitOptions};
pub use substeps::{stable_substeps, stable_substeps_for_log};

/// |correlation| above which a pair of estimates is flagged (docs/reference.md §5).
const CORRELATION_LIMIT: f64 = 0.95;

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

/// The parameters fitted by default: eq. (1) without R (a design value) and μ (only μ·K_T is
/// identifiable), plus every parameter of the switched-on effects.
pub fn default_free_parameters(model: &ScrewCableSea) -> Vec<ScrewCableParameter> {
    model
        .available_parameters()
        .into_iter()
        .filter(|p| {
            !matches!(
                p,
                ScrewCableParameter::Reduction | ScrewCableParameter::Efficiency
            )
        })
        .collect()
}

/// Fits the `free` parameters of `initial` (its effects and every other parameter kept) to a
/// bench log by output error over windows (see [`FitOptions`]).
///
/// μ and K_T appear only as their product: if both are free, the fit warns, holds μ at its
/// start value and fits K_T, and the report gives μ·K_T (`motor_torque_gain`).
///
/// ```
/// use sinew_actuators::{ScrewCableParameter, ScrewCableSea};
/// use sinew_identify::{fit, simulate_bench, BenchConfig, FitOptions};
///
/// // A 1 s synthetic bench log (a file: `BenchLog::from_csv_file("bench.csv")`).
/// let truth = ScrewCableSea::paper();
/// let log = simulate_bench(&truth, &BenchConfig { duration: 1.0, ..Default::default() }).unwrap();
/// // Start the stiffness and the load inertia 10 % off and fit them.
/// let mut start = truth;
/// start.parameters.stiffness *= 1.1;
/// start.parameters.load_inertia *= 0.9;
/// let free = [ScrewCableParameter::Stiffness, ScrewCableParameter::LoadInertia];
/// let result = fit(&start, &log, &free, &FitOptions::default()).unwrap();
/// assert!((result.model.parameters.stiffness / 588.0 - 1.0).abs() < 0.01);
/// assert!(result.report.heldout.samples > 0);
/// println!("{}", result.model.to_toml()); // a loadable parameter file
/// ```
pub fn fit(
    initial: &ScrewCableSea,
    log: &BenchLog,
    free: &[ScrewCableParameter],
    options: &FitOptions,
) -> Result<Fit, FitError> {
    fit_on_windows(
        initial,
        log,
        &Windows::from_options(log, options),
        free,
        options,
        None,
    )
}

/// Box bounds for a fit: every free eq. (1) parameter (not an effect's) within `factor` of
/// its value in `reference`, so that a refit cannot wander into a degenerate corner (e.g. a
/// motor inertia ×1e5 that turns θm into a position source).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    pub(crate) reference: ScrewCableSea,
    pub(crate) factor: f64,
}

/// [`fit`] on given windows of `log` (e.g. a subset of its training windows), optionally
/// bounded.
pub(crate) fn fit_on_windows(
    initial: &ScrewCableSea,
    log: &BenchLog,
    windows: &Windows,
    free: &[ScrewCableParameter],
    options: &FitOptions,
    bounds: Option<&Bounds>,
) -> Result<Fit, FitError> {
    check_options(options)?;
    let mut warnings = Vec::new();
    let mut free: Vec<ScrewCableParameter> = free.to_vec();
    free.sort();
    free.dedup();
    if free.contains(&ScrewCableParameter::Efficiency)
        && free.contains(&ScrewCableParameter::TorqueConstant)
    {
        free.retain(|&p| p != ScrewCableParameter::Efficiency);
        warnings.push(format!(
            "efficiency (μ) and torque_constant (K_T) enter the model only as their product μ·K_T: \
             they cannot both be fitted; μ is held at {} and the product is fitted (motor_torque_gain)",
            initial.parameters.efficiency
        ));
    }
    let mut transforms = Vec::with_capacity(free.len());
    let mut phi = DVector::zeros(free.len());
    for (j, &p) in free.iter().enumerate() {
        let value = initial
            .parameter(p)
            .ok_or(ParameterError::EffectOff { field: p.name() })?;
        let transform = if p.is_signed() {
            Transform::Linear(if value != 0.0 { value.abs() } else { 1.0 })
        } else {
            if value <= 0.0 {
                return Err(FitError::NonPositiveStart {
                    parameter: p.name(),
                    value,
                });
            }
            Transform::Log
        };
        phi[j] = transform.to_phi(value);
        transforms.push(transform);
    }
    let box_bounds: Vec<(f64, f64)> = free
        .iter()
        .zip(&transforms)
        .map(|(&p, t)| match (bounds, t) {
            (Some(b), Transform::Log) if p.effect().is_none() => {
                let centre = b.reference.parameter(p).unwrap_or(0.0);
                if centre > 0.0 {
                    (t.to_phi(centre / b.factor), t.to_phi(centre * b.factor))
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
            }
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        })
        .collect();
    for (value, &(lo, hi)) in phi.iter_mut().zip(&box_bounds) {
        *value = value.clamp(lo, hi);
    }

    if windows.select(WindowSet::Training).next().is_none() {
        return Err(FitError::TooShort {
            file: log.source.display().to_string(),
            samples: log.len(),
            window: options.window,
        });
    }
    let mut problem = Problem {
        base: *initial,
        free: free.clone(),
        transforms,
        log,
        windows,
        substeps: stable_substeps(initial, log.sample_period(), options.substeps),
        weights: Signals {
            theta_m: 1.0,
            q: 1.0,
        },
        estimate_initial_state: true,
    };
    // Weights: first balance the signals at the start values, then re-estimate the noise scale
    // of each from the first pass's residuals and refit.
    let diverged = |problem: &Problem<'_>| {
        let t = problem
            .windows
            .select(WindowSet::Training)
            .find(|w| {
                let single = Windows {
                    windows: vec![**w],
                    ..problem.windows.clone()
                };
                let p = Problem {
                    windows: &single,
                    ..problem.clone()
                };
                p.residuals(&phi, WindowSet::All, None).is_none()
            })
            .map_or(log.t[0], |w| log.t[w.start]);
        FitError::Diverged {
            t,
            what: "the model diverges on a training window from the start values".into(),
        }
    };
    let start = problem
        .residuals(&phi, WindowSet::Training, None)
        .ok_or_else(|| diverged(&problem))?;
    problem.weights = options
        .weights
        .unwrap_or_else(|| rms_weights(&start, problem.weights));
    let warm_up_windows;
    let first = if options.warm_up_window > 0.0 && options.warm_up_window < options.window {
        warm_up_windows = windows.subdivided(options.warm_up_window, log.sample_period());
        let warm_up = Problem {
            windows: &warm_up_windows,
            ..problem.clone()
        };
        pass(&warm_up, phi, &box_bounds, options)?
    } else {
        pass(&problem, phi, &box_bounds, options)?
    };
    let r = problem
        .residuals(&first.theta, WindowSet::Training, None)
        .ok_or_else(|| FitError::Diverged {
            t: log.t[0],
            what: "the model of the first (warm-up) pass diverges on the full training windows"
                .into(),
        })?;
    if options.weights.is_none() {
        problem.weights = rms_weights(&r, problem.weights);
    }
    let second = pass(&problem, first.theta, &box_bounds, options)?;
    if !second.converged {
        warnings.push(format!(
            "Levenberg–Marquardt stopped at the iteration limit ({}) before the tolerance {}",
            options.max_iterations, options.tolerance
        ));
    }
    let phi = second.theta;
    let model = problem.model_at(&phi).ok_or_else(|| FitError::Diverged {
        t: log.t[0],
        what: "the fitted parameters left the model's valid range".into(),
    })?;

    // Covariance σ̂²(JᵀJ)⁻¹ in φ, inflated for residual autocorrelation, mapped to values.
    let mut jacobian = DMatrix::zeros(0, 0);
    let r = problem
        .residuals(&phi, WindowSet::Training, Some(&mut jacobian))
        .ok_or_else(|| FitError::Diverged {
            t: log.t[0],
            what: "the fitted model's sensitivities are not finite on the training windows".into(),
        })?;
    let training = evaluation(&r, problem.weights);
    let heldout = problem
        .residuals(&phi, WindowSet::Heldout, None)
        .map_or(evaluation(&DVector::zeros(0), problem.weights), |r| {
            evaluation(&r, problem.weights)
        });
    let p = free.len();
    let rho = lag1_autocorrelation(&r);
    // Cluster-robust (sandwich) covariance over windows, A⁻¹ (Σ_w g_w g_wᵀ) A⁻¹ · W/(W − 1)
    // with g_w = J_wᵀ r_w: residuals are correlated within a window (the response to current
    // noise, the quantisation of slow signals), hardly between windows.
    let information = jacobian.tr_mul(&jacobian);
    let inverse = information
        .clone()
        .pseudo_inverse(1e-14 * information.diagonal().max())
        .unwrap_or_else(|_| DMatrix::from_element(p, p, f64::NAN));
    let mut meat = DMatrix::zeros(p, p);
    let mut row = 0;
    let mut clusters = 0usize;
    for window in windows.select(WindowSet::Training) {
        let rows = problem.window_rows(window);
        let g = jacobian.rows(row, rows).tr_mul(&r.rows(row, rows));
        meat += &g * g.transpose();
        row += rows;
        clusters += 1;
    }
    let correction = clusters as f64 / (clusters.max(2) - 1) as f64;
    let covariance = &inverse * meat * &inverse * correction;
    let mut standard_errors = vec![0.0; p];
    let mut correlation = vec![vec![0.0; p]; p];
    for i in 0..p {
        let value = model.parameter(free[i]).unwrap_or(0.0);
        standard_errors[i] = problem.transforms[i].slope(value).abs() * covariance[(i, i)].sqrt();
        for j in 0..p {
            correlation[i][j] =
                covariance[(i, j)] / (covariance[(i, i)] * covariance[(j, j)]).sqrt();
        }
    }
    let condition_number = {
        let c = DMatrix::from_fn(p, p, |i, j| correlation[i][j]);
        let eigen = c.symmetric_eigenvalues();
        let (lo, hi) = eigen.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
        if lo > 0.0 {
            hi / lo
        } else {
            f64::INFINITY
        }
    };
    for i in 0..p {
        for j in i + 1..p {
            if correlation[i][j].abs() > CORRELATION_LIMIT {
                warnings.push(format!(
                    "`{}` and `{}` are correlated ({:.3}): the data hardly separate them; \
                     excite differently or fix one",
                    free[i], free[j], correlation[i][j]
                ));
            }
        }
        let value = model.parameter(free[i]).unwrap_or(0.0);
        if standard_errors[i].is_nan() || standard_errors[i] >= 0.5 * value.abs() {
            warnings.push(format!(
                "`{}` is poorly determined: standard error {:.3e} for a value of {:.3e} {}",
                free[i],
                standard_errors[i],
                value,
                free[i].unit()
            ));
        }
    }
    if condition_number > 1e8 {
        warnings.push(format!(
            "the estimates' correlation matrix is ill-conditioned (condition number {condition_number:.2e}): \
             some combination of parameters is not identifiable from this log"
        ));
    }

    let parameters = model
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
        .collect();
    let gain_error = free
        .iter()
        .position(|&f| f == ScrewCableParameter::TorqueConstant)
        .map_or(0.0, |i| standard_errors[i] * model.parameters.efficiency);
    let report = FitReport {
        model: "screw-cable",
        friction_law: model.friction.name(),
        effects: model.effects.enabled(),
        parameters,
        free_parameters: free.iter().map(|p| p.name()).collect(),
        parameter_count: p,
        correlation,
        motor_torque_gain: MotorTorqueGain {
            value: model.parameters.efficiency * model.parameters.torque_constant,
            standard_error: gain_error,
        },
        training,
        heldout,
        signal_weights: problem.weights,
        residual_autocorrelation: rho,
        condition_number,
        substeps: problem.substeps,
        iterations: first.iterations + second.iterations,
        converged: second.converged,
        warnings,
        windows: (
            windows.select(WindowSet::Training).count(),
            windows.select(WindowSet::Heldout).count(),
        ),
        options: *options,
    };
    Ok(Fit { model, report })
}

/// One Levenberg–Marquardt pass of `problem` on its training windows from `phi`.
fn pass(
    problem: &Problem<'_>,
    phi: DVector<f64>,
    bounds: &[(f64, f64)],
    options: &FitOptions,
) -> Result<LmPass, FitError> {
    levenberg_marquardt(
        |phi, jacobian| {
            problem
                .residuals(phi, WindowSet::Training, jacobian)
                .ok_or_else(|| FitError::Diverged {
                    t: problem.log.t[0],
                    what: "the model diverges or has non-finite sensitivities on the training \
                           windows at the start of a Levenberg–Marquardt pass or after an \
                           accepted step"
                        .into(),
                })
        },
        phi,
        bounds,
        &Stopping {
            max_iterations: options.max_iterations,
            tolerance: options.tolerance,
            step: StepTolerance::RelativeToParameters,
            stalls: 1,
            max_damping: f64::INFINITY,
        },
    )
}

/// New signal weights: the RMS of each signal's residual, given residuals weighted by `old`.
fn rms_weights(r: &DVector<f64>, old: Signals) -> Signals {
    let e = evaluation(r, old);
    let floor = |v: f64| if v > 0.0 { v } else { 1e-12 };
    Signals {
        theta_m: floor(e.rmse.theta_m),
        q: floor(e.rmse.q),
    }
}

/// Evaluates `model` on a set of windows with the given signal weights σ (rad): the same
/// windows and weights as a fit make RSS and BIC comparable between models.
pub fn evaluate(
    model: &ScrewCableSea,
    log: &BenchLog,
    windows: &Windows,
    set: WindowSet,
    weights: Signals,
    substeps: usize,
) -> Option<Evaluation> {
    fixed_problem(model, log, windows, weights, substeps)
        .residuals(&DVector::zeros(0), set, None)
        .map(|r| evaluation(&r, weights))
}

/// Simulated θm and q (rad) of `model` on every window, sample by sample: (k, θm, q) with k
/// the log sample (for overlays and residual plots). Each window starts from the measured
/// angles and the velocities that best explain it, as in the fit; `weights` as in
/// [`evaluate`].
pub fn predict(
    model: &ScrewCableSea,
    log: &BenchLog,
    windows: &Windows,
    weights: Signals,
    substeps: usize,
) -> Vec<WindowTrace> {
    fixed_problem(model, log, windows, weights, substeps).traces(model)
}

/// `model` with nothing free on `windows`, each window starting from the velocities that best
/// explain it, as in a fit: what [`evaluate`] and [`predict`] run.
fn fixed_problem<'a>(
    model: &ScrewCableSea,
    log: &'a BenchLog,
    windows: &'a Windows,
    weights: Signals,
    substeps: usize,
) -> Problem<'a> {
    Problem {
        base: *model,
        free: Vec::new(),
        transforms: Vec::new(),
        log,
        windows,
        substeps: substeps.max(1),
        weights,
        estimate_initial_state: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{simulate_bench, BenchConfig};

    fn bench_log() -> BenchLog {
        simulate_bench(
            &ScrewCableSea::paper(),
            &BenchConfig {
                duration: 1.0,
                ..BenchConfig::default()
            },
        )
        .unwrap()
    }

    const FREE: [ScrewCableParameter; 2] = [
        ScrewCableParameter::Stiffness,
        ScrewCableParameter::LoadInertia,
    ];

    #[test]
    fn a_box_that_excludes_the_truth_holds_the_estimate_on_its_face() {
        let truth = ScrewCableSea::paper();
        let log = bench_log();
        let options = FitOptions::default();
        let windows = Windows::from_options(&log, &options);
        // k's box is [k/3, 0.75 k] around half the truth: the truth lies beyond the face.
        let mut reference = truth;
        reference.parameters.stiffness *= 0.5;
        let bounds = Bounds {
            reference,
            factor: 1.5,
        };
        let fitted = fit_on_windows(&reference, &log, &windows, &FREE, &options, Some(&bounds))
            .unwrap()
            .model;
        let face = 0.75 * truth.parameters.stiffness;
        assert!(
            (fitted.parameters.stiffness / face - 1.0).abs() < 1e-9,
            "k {} N·m/rad, face {face}",
            fitted.parameters.stiffness
        );
    }

    #[test]
    fn a_box_around_the_optimum_changes_nothing() {
        let truth = ScrewCableSea::paper();
        let log = bench_log();
        let options = FitOptions::default();
        let windows = Windows::from_options(&log, &options);
        let mut start = truth;
        start.parameters.stiffness *= 1.15;
        start.parameters.load_inertia *= 0.9;
        let bounds = Bounds {
            reference: truth,
            factor: 3.0,
        };
        let bounded = fit_on_windows(&start, &log, &windows, &FREE, &options, Some(&bounds))
            .unwrap()
            .model;
        let free = fit(&start, &log, &FREE, &options).unwrap().model;
        for p in FREE {
            let (b, f) = (bounded.parameter(p).unwrap(), free.parameter(p).unwrap());
            assert!((b / f - 1.0).abs() < 1e-6, "{p:?}: bounded {b}, free {f}");
            assert!((f / truth.parameter(p).unwrap() - 1.0).abs() < 0.01);
        }
    }
}
