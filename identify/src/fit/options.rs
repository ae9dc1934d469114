//! The settings of a fit and the ways it can fail.

use serde::Serialize;
use sinew_actuators::ParameterError;
use thiserror::Error;

use crate::evaluation::Signals;

/// Settings of [`fit`](crate::fit). Each window starts from the measured angles (and, with `current_lag`,
/// the current loop's response to the logged commands before it); its initial velocities are
/// estimated with the model (variable projection: eliminated by an inner Gauss–Newton solve, their effect projected out of the
/// Jacobian), so noisy smoothed velocities neither bias the fit nor need a settling time.
/// Short windows (a few load-mode periods) keep the output-error cost nearly convex around an
/// oscillatory mode; 0.04 s suits the paper's bench (load mode ≈ 130 Hz).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitOptions {
    /// Window length (s).
    pub window: f64,
    /// Start of each window not counted in the residual (s).
    pub settle: f64,
    /// Every `holdout_every`-th window is held out for validation (0: none).
    pub holdout_every: usize,
    /// RK4 steps per sample in the fit's simulation (≥ 1): a minimum, raised automatically
    /// to keep RK4 stable on the start model's fastest rate (see [`stable_substeps`](crate::stable_substeps)).
    pub substeps: usize,
    /// Half-width of the Savitzky–Golay velocity filter (samples).
    pub derivative_half_width: usize,
    /// Length of the windows of the first pass (s; 0, or at least `window`: the first pass
    /// runs on the full windows): the training windows cut shorter, about two periods of the
    /// load mode, where output error is convex enough for a start 20 % off.
    pub warm_up_window: f64,
    /// Levenberg–Marquardt iteration limit per pass. There are two passes: the first on the
    /// warm-up windows with the signals weighted by their RMS error at the start, the second
    /// on the full windows with the weights re-estimated from the first one's residuals
    /// (with `weights` given, both passes use those).
    pub max_iterations: usize,
    /// Stop when a step changes the transformed parameters by less than this (relative) or
    /// the cost by less than this fraction.
    pub tolerance: f64,
    /// Fixed signal weights σ (rad) instead of the two-stage estimate (e.g. the weights of a
    /// nominal fit, so that the weighted RSS of competing models compare).
    pub weights: Option<Signals>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            window: 0.04,
            settle: 0.0,
            holdout_every: 5,
            substeps: 2,
            derivative_half_width: 4,
            warm_up_window: 0.015,
            max_iterations: 60,
            tolerance: 1e-7,
            weights: None,
        }
    }
}

/// Why a fit could not be made.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FitError {
    /// The log is too short for one training window.
    #[error(
        "{file}: {samples} samples make no training window of {window} s (plus a held-out one)"
    )]
    TooShort {
        /// The log.
        file: String,
        /// Its samples.
        samples: usize,
        /// The window length (s).
        window: f64,
    },
    /// A free parameter is unknown to the model (its effect is off) or badly set.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A positive parameter, fitted on a logarithmic scale, starts at zero or below.
    #[error("free parameter `{parameter}` starts at {value}: a positive parameter is fitted as its logarithm and needs a start > 0")]
    NonPositiveStart {
        /// The parameter.
        parameter: &'static str,
        /// Its start value.
        value: f64,
    },
    /// The model cannot be simulated on the log: its state became non-finite, or a parameter
    /// left its valid range.
    #[error("{what} (window at t = {t} s)")]
    Diverged {
        /// Start of the offending window (s).
        t: f64,
        /// What was simulated when it diverged.
        what: String,
    },
    /// An option is out of range.
    #[error("fit option `{option}` = {value}: {reason}")]
    BadOption {
        /// The option.
        option: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
}

pub(crate) fn check_options(options: &FitOptions) -> Result<(), FitError> {
    let bad = |option, value, reason| {
        Err(FitError::BadOption {
            option,
            value,
            reason,
        })
    };
    if !(options.window.is_finite() && options.window > 0.0) {
        return bad("window", options.window, "must be finite and > 0 s");
    }
    if !(options.settle.is_finite() && options.settle >= 0.0 && options.settle < options.window) {
        return bad(
            "settle",
            options.settle,
            "must be ≥ 0 s and shorter than the window",
        );
    }
    if options.substeps == 0 {
        return bad("substeps", 0.0, "must be ≥ 1");
    }
    if !(options.warm_up_window.is_finite() && options.warm_up_window >= 0.0) {
        return bad(
            "warm_up_window",
            options.warm_up_window,
            "must be finite and ≥ 0 s",
        );
    }
    if let Some(w) = options.weights {
        if !(w.theta_m.is_finite() && w.theta_m > 0.0 && w.q.is_finite() && w.q > 0.0) {
            return bad("weights", w.theta_m.min(w.q), "must be finite and > 0 rad");
        }
    }
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return bad("tolerance", options.tolerance, "must be finite and > 0");
    }
    Ok(())
}
