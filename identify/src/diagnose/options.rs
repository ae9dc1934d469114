//! The settings of [`diagnose`](super::diagnose) and their validation.

use serde::Serialize;
use sinew_actuators::FrictionLaw;

use super::error::DiagnoseError;
use crate::fit::FitOptions;

/// Every fit of the workflow keeps the eq. (1) parameters within this factor of the nominal
/// model's values (–); a candidate that ends pinned at the bound is rejected as degenerate.
pub(crate) const BOUND_FACTOR: f64 = 3.0;

/// Settings of [`diagnose`](super::diagnose).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DiagnoseOptions {
    /// The output-error fits (window, hold-out split, iterations); its `weights` are set by
    /// the workflow (the nominal fit's, so that all candidates' RSS compare).
    pub fit: FitOptions,
    /// Length of log the fits use (s, from its start); held-out errors use the whole log.
    /// Keeps the run fast on long logs.
    pub fit_duration: f64,
    /// ΔBIC (effective N) an effect must gain (–); > 10 is very strong evidence.
    pub bic_threshold: f64,
    /// Relative improvement of the held-out weighted RMS error an effect must bring (–), or
    /// a quarter of the improvement that would take the model to its noise floor when that
    /// is less (a model just above its floor cannot gain 5 %).
    pub heldout_improvement: f64,
    /// Family-wise significance level of the effect amplitude's Wald test (–, in (0, 1)):
    /// the refitted amplitude over its cluster-robust standard error must exceed the
    /// Bonferroni critical value for every shape of every effect screened at the step
    /// (about 3.3 for the default grids at 0.05). The best of many shapes fitted to noise
    /// alone is what it guards against.
    pub significance_level: f64,
    /// The model is complete when its held-out RMSE of both signals is within this factor of
    /// the noise floor (–).
    pub noise_floor_factor: f64,
    /// At most this many effects are added.
    pub max_effects: usize,
    /// Standard deviation of the current measurement noise (A), e.g. from the sensor's data
    /// sheet; `None`: estimated from the log ([`SensorModel::estimate`](crate::SensorModel::estimate)).
    pub current_noise: Option<f64>,
    /// Motor encoder counts per motor revolution (0: none); `None`: from the log's steps.
    pub motor_encoder_counts: Option<u32>,
    /// Joint encoder counts per joint revolution (0: none); `None`: from the log's steps.
    pub joint_encoder_counts: Option<u32>,
    /// The dry-friction laws tried for the nominal fit; the one that explains the log best
    /// (training RSS at equal weights) is used by every later model.
    pub friction_laws: Vec<FrictionLaw>,
    /// Levenberg–Marquardt iteration limit per pass of each law's nominal fit when several
    /// laws are tried (the best law's fit then runs to `fit.max_iterations`).
    pub law_selection_iterations: usize,
    /// Length of log (s, from its start) of each law's fit when several laws are tried.
    pub law_selection_duration: f64,
    /// The search for a missing effect starts when the nominal model's held-out RMSE of a
    /// signal exceeds this factor of its noise floor (–, ≤ `noise_floor_factor`): an effect
    /// can be real and significant below the verdict's factor (the held-out-gain, ΔBIC and
    /// significance rules decide), and a model within this factor has nothing left to find.
    /// At 1.0 (searching whenever the model is above its floor) the workflow names the small
    /// effects of the independent bench (a hardening spring 4 % above the q floor); the
    /// amplitude's significance test (`significance_level`) and the held-out rule keep the
    /// search from naming noise on a log without one.
    pub search_floor_factor: f64,
    /// Motor revolutions per screw revolution (–), for position-dependent friction.
    pub screw_ratio: f64,
    /// Harmonic numbers (per screw revolution) tried for position-dependent friction.
    pub harmonics: Vec<u32>,
    /// Cycles per motor revolution tried for cogging.
    pub cogging_cycles: Vec<u32>,
    /// Stribeck velocities tried (rad/s, motor side).
    pub stribeck_velocities: Vec<f64>,
    /// Backlash half-widths tried (rad, joint side).
    pub backlash_widths: Vec<f64>,
    /// Smoothing width of the backlash dead zone (rad).
    pub backlash_smoothing: f64,
    /// Current-loop time constants tried (s).
    pub current_time_constants: Vec<f64>,
    /// Training windows used to profile each candidate's shape and start values.
    pub profile_windows: usize,
    /// Levenberg–Marquardt iteration limit of each profile fit (one per shape tried).
    pub profile_iterations: usize,
    /// Levenberg–Marquardt iteration limit of each candidate's refit.
    pub candidate_iterations: usize,
    /// Candidates refitted and scored per step: those whose profile lowers the output error
    /// on the profile windows most (the others are reported, not refitted).
    pub refits_per_step: usize,
    /// Of those, only the ones whose profile gain is at least this fraction of the best
    /// one's (–): a candidate far behind the leader on its profile is not refitted.
    pub refit_gain_fraction: f64,
    /// Every `screening_stride`-th sample enters the equation-error screening.
    pub screening_stride: usize,
    /// Seed of the synthetic noise of the noise-floor estimate (its realisations use `seed`,
    /// `seed + 1`, …).
    pub seed: u64,
    /// Print progress on stderr.
    pub progress: bool,
}

impl Default for DiagnoseOptions {
    /// Sensors estimated from the log, both friction laws tried, 6 s of fitting, ΔBIC > 10,
    /// 5 % held-out gain (or a quarter of the excess over the floor when less), the search from
    /// the floor itself.
    fn default() -> Self {
        Self {
            fit: FitOptions {
                max_iterations: 40,
                ..FitOptions::default()
            },
            fit_duration: 6.0,
            bic_threshold: 10.0,
            heldout_improvement: 0.05,
            significance_level: 0.05,
            noise_floor_factor: 2.0,
            max_effects: 3,
            current_noise: None,
            motor_encoder_counts: None,
            joint_encoder_counts: None,
            friction_laws: vec![FrictionLaw::Smooth, FrictionLaw::StickSlip],
            law_selection_iterations: 8,
            law_selection_duration: 2.0,
            search_floor_factor: 1.0,
            screw_ratio: 1.0,
            harmonics: (1..=6).collect(),
            cogging_cycles: (1..=24).chain([30, 36, 48, 60, 72]).collect(),
            stribeck_velocities: vec![0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0],
            backlash_widths: vec![2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3],
            backlash_smoothing: 1e-5,
            current_time_constants: vec![2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2],
            candidate_iterations: 30,
            profile_windows: 48,
            profile_iterations: 10,
            refits_per_step: 3,
            refit_gain_fraction: 0.5,
            screening_stride: 2,
            seed: 11,
            progress: false,
        }
    }
}

pub(super) fn check(options: &DiagnoseOptions) -> Result<(), DiagnoseError> {
    let bad = |option, value, reason| {
        Err(DiagnoseError::BadOption {
            option,
            value,
            reason,
        })
    };
    if !(options.fit_duration.is_finite() && options.fit_duration > 0.0) {
        return bad(
            "fit_duration",
            options.fit_duration,
            "must be finite and > 0 s",
        );
    }
    if !(options.noise_floor_factor.is_finite() && options.noise_floor_factor >= 1.0) {
        return bad(
            "noise_floor_factor",
            options.noise_floor_factor,
            "must be finite and ≥ 1",
        );
    }
    if !(options.law_selection_duration.is_finite() && options.law_selection_duration > 0.0) {
        return bad(
            "law_selection_duration",
            options.law_selection_duration,
            "must be finite and > 0 s",
        );
    }
    if !(options.search_floor_factor.is_finite() && options.search_floor_factor >= 1.0) {
        return bad(
            "search_floor_factor",
            options.search_floor_factor,
            "must be finite and ≥ 1",
        );
    }
    if !(options.significance_level > 0.0 && options.significance_level < 1.0) {
        return bad(
            "significance_level",
            options.significance_level,
            "must be in (0, 1)",
        );
    }
    if !(options.screw_ratio.is_finite() && options.screw_ratio > 0.0) {
        return bad("screw_ratio", options.screw_ratio, "must be finite and > 0");
    }
    if let Some(noise) = options.current_noise {
        if !(noise.is_finite() && noise >= 0.0) {
            return bad("current_noise", noise, "must be finite and ≥ 0 A");
        }
    }
    if options.friction_laws.is_empty() {
        return bad("friction_laws", 0.0, "must name at least one friction law");
    }
    if options
        .stribeck_velocities
        .iter()
        .any(|&v| v.is_nan() || v <= 0.0)
        || options
            .backlash_widths
            .iter()
            .any(|&v| v.is_nan() || v < 0.0)
        || options
            .current_time_constants
            .iter()
            .any(|&v| v.is_nan() || v <= 0.0)
        || options.harmonics.contains(&0)
        || options.cogging_cycles.contains(&0)
    {
        return bad(
            "grids",
            f64::NAN,
            "harmonics and cycles must be ≥ 1, velocities and time constants > 0, widths ≥ 0",
        );
    }
    Ok(())
}
