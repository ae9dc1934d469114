//! The discrepancy workflow (docs/reference.md §5): fit the nominal model, localise where it
//! and the log disagree, score every effect of the library by refitting the full model plus
//! that effect, add effects greedily while one passes the acceptance rules, and give a
//! verdict — `effects_found`, `no_missing_effect` or `unexplained` (never a forced name).

mod candidates;
mod floor;
mod localisation;
mod localise;
mod report;
mod screening;

use std::collections::BTreeMap;

use serde::Serialize;
use sinew_actuators::{Effects, FrictionLaw, ScrewCableSea};

use crate::fit::{
    default_free_parameters, evaluate, fit_on_windows, Evaluation, Fit, FitError, FitOptions,
    Signals,
};
use crate::log::BenchLog;
use crate::sensors::SensorModel;
use crate::windows::{WindowSet, Windows};

pub use localisation::{ConditionBin, Localisation, RevealingPlot};
pub use report::{CandidateScore, EffectEvidence, FoundEffect, Report, StepTiming, Verdict};

use screening::{screen, Operating};

/// Every fit of the workflow keeps the eq. (1) parameters within this factor of the nominal
/// model's values (–); a candidate that ends pinned at the bound is rejected as degenerate.
pub(crate) const BOUND_FACTOR: f64 = 3.0;

/// Settings of [`diagnose`].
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
    /// Relative improvement of the held-out weighted RMS error an effect must bring (–).
    pub heldout_improvement: f64,
    /// The model is complete when its held-out RMSE of both signals is within this factor of
    /// the noise floor (–).
    pub noise_floor_factor: f64,
    /// At most this many effects are added.
    pub max_effects: usize,
    /// Standard deviation of the current measurement noise (A), e.g. from the sensor's data
    /// sheet; `None`: estimated from the log ([`SensorModel::estimate`]).
    pub current_noise: Option<f64>,
    /// Motor encoder counts per motor revolution (0: none); `None`: from the log's steps.
    pub motor_encoder_counts: Option<u32>,
    /// Joint encoder counts per joint revolution (0: none); `None`: from the log's steps.
    pub joint_encoder_counts: Option<u32>,
    /// The dry-friction laws tried for the nominal fit; the one that explains the log best
    /// (training RSS at equal weights) is used by every later model.
    pub friction_laws: Vec<FrictionLaw>,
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
    /// 5 % held-out gain.
    fn default() -> Self {
        Self {
            fit: FitOptions {
                max_iterations: 40,
                ..FitOptions::default()
            },
            fit_duration: 6.0,
            bic_threshold: 10.0,
            heldout_improvement: 0.05,
            noise_floor_factor: 2.0,
            max_effects: 3,
            current_noise: None,
            motor_encoder_counts: None,
            joint_encoder_counts: None,
            friction_laws: vec![FrictionLaw::Smooth, FrictionLaw::StickSlip],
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
            screening_stride: 2,
            seed: 11,
            progress: false,
        }
    }
}

/// The outcome of [`diagnose`]: the report and what the figures need.
#[derive(Clone, Debug)]
pub struct Diagnosis {
    /// As written to `report.json`.
    pub report: Report,
    /// The nominal model fitted to the log.
    pub nominal: ScrewCableSea,
    /// The final model (nominal plus the accepted effects, all refitted).
    pub final_model: ScrewCableSea,
    /// The signal weights σ (rad) of every fit and evaluation.
    pub weights: Signals,
    /// RK4 steps per sample of the final model's simulations.
    pub substeps: usize,
    /// Residuals against the signal that reveals each accepted effect.
    pub revealing: Vec<RevealingPlot>,
}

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

/// The first `duration` s of `log`.
fn head(log: &BenchLog, duration: f64) -> BenchLog {
    let n = ((duration / log.sample_period()).round() as usize).clamp(1, log.len());
    BenchLog {
        t: log.t[..n].to_vec(),
        current: log.current[..n].to_vec(),
        theta_m: log.theta_m[..n].to_vec(),
        q: log.q[..n].to_vec(),
        tau_ext: log.tau_ext.as_ref().map(|c| c[..n].to_vec()),
        source: log.source.clone(),
    }
}

/// Every parameter value of `model` by name.
pub(crate) fn parameter_map(model: &ScrewCableSea) -> BTreeMap<String, f64> {
    model
        .available_parameters()
        .into_iter()
        .filter_map(|p| model.parameter(p).map(|v| (p.name().to_string(), v)))
        .collect()
}

/// A scored candidate fit.
pub(crate) struct Scored {
    pub(crate) fit: Fit,
    pub(crate) heldout: Evaluation,
    /// The current model's held-out errors on the candidate's integration grid.
    pub(crate) heldout_before: Evaluation,
    pub(crate) score: CandidateScore,
}

/// Runs the workflow on `log` from `nominal` (its effects, if any, are kept as part of the
/// nominal model). Deterministic.
///
/// ```no_run
/// use sinew_actuators::ScrewCableSea;
/// use sinew_identify::{diagnose, BenchLog, DiagnoseOptions};
///
/// let log = BenchLog::from_csv_file("bench.csv").unwrap();
/// let diagnosis = diagnose(&log, &ScrewCableSea::paper(), &DiagnoseOptions::default()).unwrap();
/// println!("{:?}: {:?}", diagnosis.report.verdict, diagnosis.report.effects);
/// ```
pub fn diagnose(
    log: &BenchLog,
    nominal: &ScrewCableSea,
    options: &DiagnoseOptions,
) -> Result<Diagnosis, DiagnoseError> {
    check(options)?;
    let started = std::time::Instant::now();
    let progress = |text: String| {
        if options.progress {
            eprintln!(
                "diagnose [{:6.1} s]: {text}",
                started.elapsed().as_secs_f64()
            );
        }
    };
    let mut timings = Vec::new();
    let mut lap = std::time::Instant::now();
    let mut timed = |step: String, timings: &mut Vec<report::StepTiming>| {
        timings.push(report::StepTiming {
            step,
            seconds: lap.elapsed().as_secs_f64(),
        });
        lap = std::time::Instant::now();
    };
    let (sensors, sensors_estimated) = resolve_sensors(log, options);
    progress(format!(
        "sensors: motor encoder {} counts/rev, joint encoder {} counts/rev, current noise {:.3e} A \
         (estimated from the log: {})",
        sensors.motor_encoder_counts,
        sensors.joint_encoder_counts,
        sensors.current_noise,
        if sensors_estimated.is_empty() {
            "none".to_string()
        } else {
            sensors_estimated.join(", ")
        }
    ));
    let fit_log = head(log, options.fit_duration);
    let full_windows = Windows::from_options(log, &options.fit);
    if full_windows.select(WindowSet::Heldout).next().is_none() {
        return Err(DiagnoseError::NoHeldout {
            file: log.source.display().to_string(),
        });
    }
    progress(format!(
        "fitting the nominal model on {:.1} s of {:.1} s",
        fit_log.t.last().unwrap_or(&0.0) - fit_log.t[0],
        log.t.last().unwrap_or(&0.0) - log.t[0]
    ));
    let (nominal_fit, friction_law_costs) = fit_nominal(nominal, &fit_log, options, &progress)?;
    // The user's start values under the chosen friction law: the reference of every bound
    // and plausibility rule.
    let nominal = &ScrewCableSea {
        friction: nominal_fit.model.friction,
        ..*nominal
    };
    timed(
        format!(
            "nominal fit ({} friction law{})",
            options.friction_laws.len(),
            if options.friction_laws.len() == 1 {
                ""
            } else {
                "s"
            }
        ),
        &mut timings,
    );
    let weights = nominal_fit.report.signal_weights;
    // Candidates start from the fitted model and a profiled effect: one pass on the full
    // windows (no warm-up on shorter ones), which halves the cost of each refit.
    let nominal_substeps = nominal_fit.report.substeps;
    // Every candidate on at least the nominal fit's integration grid (a stiffer effect may
    // need a finer one; `candidates::score` compares on the candidate's).
    let fit_options = FitOptions {
        weights: Some(weights),
        substeps: nominal_substeps,
        warm_up_window: 0.0,
        max_iterations: options.candidate_iterations,
        ..options.fit
    };
    let heldout_of = |model: &ScrewCableSea, substeps: usize| {
        evaluate(
            model,
            log,
            &full_windows,
            WindowSet::Heldout,
            weights,
            substeps,
        )
    };
    let nominal_heldout =
        heldout_of(&nominal_fit.model, nominal_substeps).ok_or_else(|| FitError::Diverged {
            t: log.t[0],
            what: "the fitted nominal model diverges on the held-out windows of the whole log"
                .into(),
        })?;
    // The floor belongs to a model, not to the log: dry friction at the load, say, makes the
    // output error more sensitive to each window's estimated initial velocities, so the true
    // model of such a plant sits well above the floor of the nominal one. Each model is
    // judged against its own.
    let floor_of = |model: &ScrewCableSea, substeps: usize| {
        floor::noise_floor(
            model,
            log,
            substeps,
            weights,
            &sensors,
            &options.fit,
            options.seed,
        )
        .unwrap_or(Signals {
            theta_m: 0.0,
            q: 0.0,
        })
    };
    let nominal_floor = floor_of(&nominal_fit.model, nominal_substeps);
    timed(
        "nominal held-out error and noise floor".into(),
        &mut timings,
    );
    progress(format!(
        "nominal held-out RMSE q {:.2e} rad, θm {:.2e} rad; noise floor q {:.2e}, θm {:.2e}",
        nominal_heldout.rmse.q,
        nominal_heldout.rmse.theta_m,
        nominal_floor.q,
        nominal_floor.theta_m
    ));
    let at_floor = |e: &Evaluation, floor: &Signals| {
        e.rmse.q <= options.noise_floor_factor * floor.q
            && e.rmse.theta_m <= options.noise_floor_factor * floor.theta_m
    };
    let points = Operating::new(
        &fit_log,
        0..fit_log.len(),
        options.fit.derivative_half_width,
        options.screening_stride,
    );

    // A few training windows for the output-error profiles of the start values.
    let profile_windows = {
        let all = Windows::from_options(&fit_log, &options.fit);
        let training: Vec<_> = all.select(WindowSet::Training).copied().collect();
        let stride = training
            .len()
            .div_ceil(options.profile_windows.max(1))
            .max(1);
        Windows {
            windows: training.into_iter().step_by(stride).collect(),
            ..all
        }
    };
    let mut current = nominal_fit.clone();
    let mut current_heldout = nominal_heldout;
    let mut current_floor = nominal_floor;
    let mut effects = Vec::new();
    let mut candidates = Vec::new();
    let mut removed: Vec<&'static str> = Vec::new();
    let mut step = 0;
    while effects.len() < options.max_effects && !at_floor(&current_heldout, &current_floor) {
        step += 1;
        let mut best: Option<Scored> = None;
        for name in Effects::NAMES {
            if current.model.effects.enabled().contains(&name) || removed.contains(&name) {
                continue;
            }
            let trials = screen(name, &current.model, &fit_log, &points, options);
            let Some(screened) = candidates::profile(
                name,
                trials,
                &fit_log,
                &profile_windows,
                &fit_options,
                options.profile_iterations,
                nominal,
            ) else {
                continue;
            };
            progress(format!(
                "step {step}: {name} ({}) explains {:.1} % of the equation error; refitting from {:?}",
                screened.shape,
                100.0 * screened.explained,
                report::effect_parameters(name, &screened.model)
            ));
            let scored = candidates::score(
                name,
                step,
                &screened,
                &current,
                &current_heldout,
                &fit_log,
                &fit_options,
                &heldout_of,
                nominal,
                options,
            );
            match scored {
                Ok(scored) => {
                    progress(format!(
                        "step {step}: {name}: ΔBIC {:.1}, held-out gain {:.1} %{}",
                        scored.score.criterion_gain,
                        100.0 * scored.score.heldout_improvement,
                        scored
                            .score
                            .rejection
                            .as_ref()
                            .map_or(String::new(), |r| format!(" (rejected: {r})"))
                    ));
                    candidates.push(scored.score.clone());
                    if scored.score.rejection.is_none()
                        && best
                            .as_ref()
                            .is_none_or(|b| scored.score.criterion_gain > b.score.criterion_gain)
                    {
                        best = Some(scored);
                    }
                }
                Err(score) => {
                    progress(format!(
                        "step {step}: {name}: {}",
                        score.rejection.clone().unwrap_or_default()
                    ));
                    candidates.push(*score);
                }
            }
        }
        timed(
            format!("step {step}: screening, profiling and scoring"),
            &mut timings,
        );
        let Some(best) = best else { break };
        for c in candidates.iter_mut() {
            if c.step == step && c.name == best.score.name {
                c.accepted = true;
            }
        }
        progress(format!("step {step}: adding {}", best.score.name));
        effects.push(report::found_effect(
            &best.score,
            &best.fit,
            &best.heldout_before,
            &best.heldout,
        ));
        current = best.fit;
        current_heldout = best.heldout;
        // Backward check (stepwise selection): an effect added earlier may have stood in for
        // the one just added; one that no longer pays given the others is removed.
        let mut i = 0;
        while effects.len() >= 2 && i + 1 < effects.len() {
            let name = effects[i].name;
            match still_pays(
                name,
                &current,
                &current_heldout,
                &fit_log,
                &fit_options,
                &heldout_of,
                nominal,
            ) {
                Some((gain, heldout_gain, without, without_heldout))
                    if gain <= options.bic_threshold
                        || heldout_gain < options.heldout_improvement =>
                {
                    progress(format!(
                        "step {step}: {name} no longer pays given the others (ΔBIC {gain:.1}, \
                         held-out gain {:.1} %): removed",
                        100.0 * heldout_gain
                    ));
                    effects.remove(i);
                    removed.push(name);
                    current = without;
                    current_heldout = without_heldout;
                }
                _ => i += 1,
            }
        }
        current_floor = floor_of(&current.model, current.report.substeps);
        timed(
            format!("step {step}: backward check and noise floor"),
            &mut timings,
        );
        progress(format!(
            "step {step}: held-out RMSE q {:.2e} rad, θm {:.2e} rad; this model's noise floor \
             q {:.2e}, θm {:.2e}",
            current_heldout.rmse.q,
            current_heldout.rmse.theta_m,
            current_floor.q,
            current_floor.theta_m
        ));
    }

    let verdict = if at_floor(&current_heldout, &current_floor) {
        if effects.is_empty() {
            Verdict::NoMissingEffect
        } else {
            Verdict::EffectsFound
        }
    } else {
        Verdict::Unexplained
    };
    progress(format!("verdict: {verdict:?}"));
    let (localisation, revealing) = localise::localise(
        log,
        &full_windows,
        &nominal_fit.model,
        &current.model,
        &effects,
        weights,
        (nominal_substeps, current.report.substeps),
        nominal_floor,
        nominal_heldout.rmse,
        options,
    );
    timed("localisation".into(), &mut timings);
    timings.push(report::StepTiming {
        step: "total".into(),
        seconds: started.elapsed().as_secs_f64(),
    });
    let report = Report {
        model: "screw-cable",
        verdict,
        effects,
        rmse_before: nominal_heldout.rmse,
        rmse_after: current_heldout.rmse,
        noise_floor: current_floor,
        nominal_noise_floor: nominal_floor,
        nominal_parameters: parameter_map(&nominal_fit.model),
        final_parameters: parameter_map(&current.model),
        candidates,
        removed,
        localisation,
        friction_law: nominal_fit.model.friction.name(),
        friction_law_costs,
        sensors,
        sensors_estimated,
        timings,
        fit_samples: fit_log.len(),
        log_samples: log.len(),
        options: options.clone(),
    };
    Ok(Diagnosis {
        report,
        nominal: nominal_fit.model,
        final_model: current.model,
        weights,
        substeps: current.report.substeps,
        revealing,
    })
}

/// The sensors of the run: each one given in `options`, the others estimated from `log`;
/// with the names of the estimated ones.
fn resolve_sensors(log: &BenchLog, options: &DiagnoseOptions) -> (SensorModel, Vec<&'static str>) {
    let estimate = SensorModel::estimate(log);
    let mut estimated = Vec::new();
    let mut pick = |given: Option<u32>, value: u32, name: &'static str| {
        given.unwrap_or_else(|| {
            estimated.push(name);
            value
        })
    };
    let motor_encoder_counts = pick(
        options.motor_encoder_counts,
        estimate.motor_encoder_counts,
        "motor_encoder_counts",
    );
    let joint_encoder_counts = pick(
        options.joint_encoder_counts,
        estimate.joint_encoder_counts,
        "joint_encoder_counts",
    );
    let current_noise = options.current_noise.unwrap_or_else(|| {
        estimated.push("current_noise");
        estimate.current_noise
    });
    (
        SensorModel {
            motor_encoder_counts,
            joint_encoder_counts,
            current_noise,
        },
        estimated,
    )
}

/// The nominal fit under each friction law of `options` (bounded: an unmodelled effect can
/// pull an unbounded fit into a degenerate corner — a motor-side friction ripple drove J_M up
/// ×1e5, making θm ballistic), the best kept: lowest training weighted RSS with the first
/// law's signal weights. Returns it with each law's cost.
fn fit_nominal(
    nominal: &ScrewCableSea,
    fit_log: &BenchLog,
    options: &DiagnoseOptions,
    progress: &dyn Fn(String),
) -> Result<(Fit, BTreeMap<String, f64>), DiagnoseError> {
    let windows = Windows::from_options(fit_log, &options.fit);
    let mut costs = BTreeMap::new();
    let mut best: Option<(f64, Fit)> = None;
    let mut weights = None;
    let mut last_error = None;
    for &law in &options.friction_laws {
        let mut start = *nominal;
        start.friction = law;
        let fitted = match fit_on_windows(
            &start,
            fit_log,
            &windows,
            &default_free_parameters(&start),
            &options.fit,
            Some(&candidates::bounds(&start)),
        ) {
            Ok(f) => f,
            Err(e) => {
                progress(format!("nominal fit with {} friction: {e}", law.name()));
                last_error = Some(e);
                continue;
            }
        };
        let w = *weights.get_or_insert(fitted.report.signal_weights);
        let cost = evaluate(
            &fitted.model,
            fit_log,
            &windows,
            WindowSet::Training,
            w,
            fitted.report.substeps,
        )
        .map_or(f64::INFINITY, |e| e.weighted_rss);
        progress(format!(
            "nominal fit with {} friction: training weighted RSS {cost:.4e}",
            law.name()
        ));
        costs.insert(law.name().to_string(), cost);
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, fitted));
        }
    }
    match (best, last_error) {
        (Some((_, fit)), _) => Ok((fit, costs)),
        (None, Some(e)) => Err(DiagnoseError::Fit(e)),
        (None, None) => Err(DiagnoseError::BadOption {
            option: "friction_laws",
            value: 0.0,
            reason: "must name at least one friction law",
        }),
    }
}

/// Whether effect `name` of `current` still pays given its other effects: the model without
/// it refitted, and the ΔBIC and held-out gain of `current` over that (on the same RK4 grid).
/// None when the reduced model cannot be fitted.
#[allow(clippy::too_many_arguments)]
fn still_pays(
    name: &'static str,
    current: &Fit,
    current_heldout: &Evaluation,
    fit_log: &BenchLog,
    fit_options: &FitOptions,
    heldout_of: &dyn Fn(&ScrewCableSea, usize) -> Option<Evaluation>,
    nominal: &ScrewCableSea,
) -> Option<(f64, f64, Fit, Evaluation)> {
    let mut effects = current.model.effects;
    switch_off(&mut effects, name);
    let start = current.model.with_effects(effects).ok()?;
    let reduced_options = FitOptions {
        substeps: current.report.substeps,
        ..*fit_options
    };
    let without = fit_on_windows(
        &start,
        fit_log,
        &Windows::from_options(fit_log, &reduced_options),
        &default_free_parameters(&start),
        &reduced_options,
        Some(&candidates::bounds(nominal)),
    )
    .ok()?;
    let without_heldout = heldout_of(&without.model, current.report.substeps)?;
    let n = 2.0 * current.report.training.samples as f64;
    let rho = current.report.residual_autocorrelation.clamp(0.0, 0.999);
    let n_eff = (n * (1.0 - rho) / (1.0 + rho)).max(2.0);
    let extra = current.report.parameter_count as f64 - without.report.parameter_count as f64;
    let gain = n_eff
        * (without.report.training.weighted_rss / current.report.training.weighted_rss).ln()
        - extra * n_eff.ln();
    let heldout_gain = 1.0
        - (current_heldout.weighted_rss / without_heldout.weighted_rss.max(f64::MIN_POSITIVE))
            .sqrt();
    Some((gain, heldout_gain, without, without_heldout))
}

/// Switches effect `name` off.
fn switch_off(effects: &mut Effects, name: &str) {
    match name {
        "position_dependent_friction" => effects.position_dependent_friction = None,
        "stribeck_friction" => effects.stribeck_friction = None,
        "load_coulomb_friction" => effects.load_coulomb_friction = None,
        "load_dependent_friction" => effects.load_dependent_friction = None,
        "cogging_torque" => effects.cogging_torque = None,
        "asymmetric_stiffness" => effects.asymmetric_stiffness = None,
        "hardening_spring" => effects.hardening_spring = None,
        "backlash" => effects.backlash = None,
        "current_lag" => effects.current_lag = None,
        _ => {}
    }
}

fn check(options: &DiagnoseOptions) -> Result<(), DiagnoseError> {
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
