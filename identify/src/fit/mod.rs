//! Offline identification (paper Fig. 6): output error over re-initialised windows,
//! Levenberg–Marquardt (Nielsen's damping schedule, Marquardt scaling) on transformed
//! parameters (logarithms of the positive ones), Jacobians from forward-mode AD sensitivities
//! through the integrator, covariance, standard errors, correlations and identifiability
//! warnings (docs/reference.md §5).

use nalgebra::{DMatrix, DVector};
use sinew_actuators::{ScrewCableParameter, ScrewCableSea};

use crate::evaluation::{evaluation, lag1_autocorrelation};
pub use crate::evaluation::{Evaluation, Signals};
use crate::log::BenchLog;
use crate::problem::Problem;
use crate::window_starts::Reuse;
use crate::windows::{WindowSet, WindowTrace, Windows};

pub(crate) mod options;
mod parameters;
mod passes;
mod report;
mod substeps;
mod uncertainty;

use crate::lm::LmPass;
use options::check_options;
pub use options::{FitError, FitOptions};
pub use parameters::default_free_parameters;
pub(crate) use parameters::Bounds;
use parameters::{box_bounds, fitted_parameters, start_values};
use passes::{first_pass, second_pass};
use report::parameter_estimates;
pub use report::{Fit, FitReport, MotorTorqueGain, ParameterEstimate};
pub use substeps::{stable_substeps, stable_substeps_for_log};
use uncertainty::Uncertainty;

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
    start_on_windows(initial, log, windows, free, options, bounds)?.finish()
}

/// A fit of [`fit_on_windows`] stopped after its first Levenberg–Marquardt pass: of several
/// starts of one fit, only the best after that pass needs the second.
pub(crate) struct Started<'a> {
    initial: ScrewCableSea,
    free: Vec<ScrewCableParameter>,
    box_bounds: Vec<(f64, f64)>,
    warnings: Vec<String>,
    options: FitOptions,
    problem: Problem<'a>,
    reuse: Reuse,
    first: LmPass,
    first_rss: f64,
}

/// The first pass of [`fit_on_windows`].
pub(crate) fn start_on_windows<'a>(
    initial: &ScrewCableSea,
    log: &'a BenchLog,
    windows: &'a Windows,
    free: &[ScrewCableParameter],
    options: &FitOptions,
    bounds: Option<&Bounds>,
) -> Result<Started<'a>, FitError> {
    check_options(options)?;
    let mut warnings = Vec::new();
    let free = fitted_parameters(initial, free, &mut warnings);
    let (transforms, mut phi) = start_values(initial, &free)?;
    let box_bounds = box_bounds(&free, &transforms, bounds);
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
    let mut reuse = Reuse::default();
    let (first, r) = first_pass(&mut problem, phi, &box_bounds, options, &mut reuse)?;
    let first_rss = evaluation(&r, problem.weights).weighted_rss;
    Ok(Started {
        initial: *initial,
        free,
        box_bounds,
        warnings,
        options: *options,
        problem,
        reuse,
        first,
        first_rss,
    })
}

/// Of several starts of one fit (`first` and `others`), the one whose first pass ends lowest,
/// finished (the next one when its second pass fails; ties go to the earlier start): the
/// second pass of a start already behind after the first rarely overtakes, and costs as
/// much as the first. The error of the last start tried when none finishes.
pub(crate) fn finish_best<'a>(
    first: Result<Started<'a>, FitError>,
    others: Vec<Result<Started<'a>, FitError>>,
) -> Result<Fit, FitError> {
    let mut error = None;
    let mut started = Vec::new();
    for start in std::iter::once(first).chain(others) {
        match start {
            Ok(start) => started.push(start),
            Err(e) => error = Some(e),
        }
    }
    started.sort_by(|a, b| a.first_rss.total_cmp(&b.first_rss));
    for start in started {
        match start.finish() {
            Ok(fit) => return Ok(fit),
            Err(e) => error = Some(e),
        }
    }
    Err(error.unwrap_or_else(|| FitError::Diverged {
        t: f64::NAN,
        what: "every start of the fit failed".into(),
    }))
}

impl Started<'_> {
    /// The weighted RSS (–) on the training windows after the first pass, at the weights of
    /// the second (comparable between starts of one fit with given weights).
    pub(crate) fn first_pass_rss(&self) -> f64 {
        self.first_rss
    }

    /// The second pass and the fit's report.
    pub(crate) fn finish(self) -> Result<Fit, FitError> {
        let Self {
            initial,
            free,
            box_bounds,
            mut warnings,
            options,
            problem,
            mut reuse,
            first,
            ..
        } = self;
        let (initial, options, log, windows) = (&initial, &options, problem.log, problem.windows);
        let second = second_pass(&problem, &first, &box_bounds, options, &mut reuse)?;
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

        let mut jacobian = DMatrix::zeros(0, 0);
        let r = problem
            .residuals_reusing(&phi, WindowSet::Training, Some(&mut jacobian), &mut reuse)
            .ok_or_else(|| FitError::Diverged {
                t: log.t[0],
                what: "the fitted model's sensitivities are not finite on the training windows"
                    .into(),
            })?;
        let training = evaluation(&r, problem.weights);
        let heldout = problem
            .residuals(&phi, WindowSet::Heldout, None)
            .map_or(evaluation(&DVector::zeros(0), problem.weights), |r| {
                evaluation(&r, problem.weights)
            });
        let rho = lag1_autocorrelation(&r);
        let uncertainty = Uncertainty::of(&problem, &model, &jacobian, &r);
        warnings.extend(uncertainty.warnings(&problem, &model));
        let standard_errors = uncertainty.standard_errors;
        let gain_error = free
            .iter()
            .position(|&f| f == ScrewCableParameter::TorqueConstant)
            .map_or(0.0, |i| standard_errors[i] * model.parameters.efficiency);
        let report = FitReport {
            model: "screw-cable",
            friction_law: model.friction.name(),
            effects: model.effects.enabled(),
            parameters: parameter_estimates(initial, &model, &free, &standard_errors),
            free_parameters: free.iter().map(|p| p.name()).collect(),
            parameter_count: free.len(),
            correlation: uncertainty.correlation,
            motor_torque_gain: MotorTorqueGain {
                value: model.parameters.efficiency * model.parameters.torque_constant,
                standard_error: gain_error,
            },
            training,
            heldout,
            signal_weights: problem.weights,
            residual_autocorrelation: rho,
            condition_number: uncertainty.condition_number,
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
