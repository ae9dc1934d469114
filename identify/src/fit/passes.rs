//! The two Levenberg–Marquardt passes of a fit and the signal weights between them: the
//! signals balanced at the start values, a first pass (on shorter warm-up windows if asked),
//! the weights re-estimated from its residuals, and a second pass on the full windows.

use nalgebra::DVector;

use super::options::{FitError, FitOptions};
use crate::evaluation::{evaluation, Signals};
use crate::lm::{levenberg_marquardt, LmPass, StepTolerance, Stopping};
use crate::problem::Problem;
use crate::window_starts::Reuse;
use crate::windows::{WindowSet, Windows};

/// Runs the first pass of `problem` from `phi` within `bounds`, setting `problem.weights` (to
/// `options.weights` if given, else to the noise scales estimated along the way, before and
/// after it). Returns the pass and its residuals on the full training windows. `reuse`
/// belongs to `problem` (evaluations shared between the passes and with the caller).
pub(crate) fn first_pass(
    problem: &mut Problem<'_>,
    phi: DVector<f64>,
    bounds: &[(f64, f64)],
    options: &FitOptions,
    reuse: &mut Reuse,
) -> Result<(LmPass, DVector<f64>), FitError> {
    let log = problem.log;
    // Given weights are set first: the start's evaluation is then the first pass's.
    if let Some(weights) = options.weights {
        problem.weights = weights;
    }
    let start = problem
        .residuals_reusing(&phi, WindowSet::Training, None, reuse)
        .ok_or_else(|| diverged_at_start(problem, &phi))?;
    problem.weights = options
        .weights
        .unwrap_or_else(|| rms_weights(&start, problem.weights));
    let first = if options.warm_up_window > 0.0 && options.warm_up_window < options.window {
        let warm_up_windows = problem
            .windows
            .subdivided(options.warm_up_window, log.sample_period());
        let warm_up = Problem {
            windows: &warm_up_windows,
            ..problem.clone()
        };
        // Other windows: another problem, with its own reuse.
        pass(&warm_up, phi, bounds, options, &mut Reuse::default())?
    } else {
        pass(problem, phi, bounds, options, reuse)?
    };
    let r = problem
        .residuals_reusing(&first.theta, WindowSet::Training, None, reuse)
        .ok_or_else(|| FitError::Diverged {
            t: log.t[0],
            what: "the model of the first (warm-up) pass diverges on the full training windows"
                .into(),
        })?;
    if options.weights.is_none() {
        problem.weights = rms_weights(&r, problem.weights);
    }
    Ok((first, r))
}

/// The second pass of `problem`, from the end of its `first`.
pub(crate) fn second_pass(
    problem: &Problem<'_>,
    first: &LmPass,
    bounds: &[(f64, f64)],
    options: &FitOptions,
    reuse: &mut Reuse,
) -> Result<LmPass, FitError> {
    pass(problem, first.theta.clone(), bounds, options, reuse)
}

/// The error of a model that diverges at the start values, at the first training window it
/// diverges on.
fn diverged_at_start(problem: &Problem<'_>, phi: &DVector<f64>) -> FitError {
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
            p.residuals(phi, WindowSet::All, None).is_none()
        })
        .map_or(problem.log.t[0], |w| problem.log.t[w.start]);
    FitError::Diverged {
        t,
        what: "the model diverges on a training window from the start values".into(),
    }
}

/// One Levenberg–Marquardt pass of `problem` on its training windows from `phi`.
fn pass(
    problem: &Problem<'_>,
    phi: DVector<f64>,
    bounds: &[(f64, f64)],
    options: &FitOptions,
    reuse: &mut Reuse,
) -> Result<LmPass, FitError> {
    levenberg_marquardt(
        |phi, jacobian| {
            problem
                .residuals_reusing(phi, WindowSet::Training, jacobian, reuse)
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
