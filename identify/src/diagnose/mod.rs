//! The discrepancy workflow (docs/reference.md §5): fit the nominal model, localise where it
//! and the log disagree, score every effect of the library by refitting the full model plus
//! that effect, add effects greedily while one passes the acceptance rules, and give a
//! verdict — `effects_found`, `no_missing_effect` or `unexplained` (never a forced name).

mod backward;
mod candidates;
mod effects;
mod error;
mod floor;
mod forward;
mod localisation;
mod localise;
mod nominal;
mod operating;
mod options;
mod report;
mod screening;
mod search;
mod significance;
mod trial;

use std::collections::BTreeMap;

use sinew_actuators::ScrewCableSea;

use crate::fit::{Evaluation, FitError, FitOptions, Signals};
use crate::log::BenchLog;
use crate::windows::{WindowSet, Windows};

pub use effects::Balance;
pub use localisation::{ConditionBin, Localisation, RevealingPlot};
pub use report::{CandidateScore, EffectEvidence, FoundEffect, Report, StepTiming, Verdict};

use backward::backward_check;
pub use error::DiagnoseError;
use forward::{forward_step, Profiling};
use nominal::{fit_nominal, head, resolve_sensors};
use options::check;
pub use options::DiagnoseOptions;
use search::Search;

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

/// Every parameter value of `model` by name.
pub(crate) fn parameter_map(model: &ScrewCableSea) -> BTreeMap<String, f64> {
    model
        .available_parameters()
        .into_iter()
        .filter_map(|p| model.parameter(p).map(|v| (p.name().to_string(), v)))
        .collect()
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
    let search = Search {
        log,
        fit_log: &fit_log,
        full_windows: &full_windows,
        fit_options,
        weights,
        nominal,
        sensors: &sensors,
        options,
    };
    let nominal_heldout = search
        .heldout(&nominal_fit.model, nominal_substeps)
        .ok_or_else(|| FitError::Diverged {
            t: log.t[0],
            what: "the fitted nominal model diverges on the held-out windows of the whole log"
                .into(),
        })?;
    let nominal_floor = search.floor(&nominal_fit.model, nominal_substeps);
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
    let within = |e: &Evaluation, floor: &Signals, factor: f64| {
        e.rmse.q <= factor * floor.q && e.rmse.theta_m <= factor * floor.theta_m
    };
    let at_floor = |e: &Evaluation, floor: &Signals| within(e, floor, options.noise_floor_factor);
    // The first effect is looked for whenever the nominal model is not right at its floor;
    // further ones only while the model is not complete by the verdict's rule.
    let keep_searching = |e: &Evaluation, floor: &Signals, found: usize| {
        let factor = if found == 0 {
            options.search_floor_factor.min(options.noise_floor_factor)
        } else {
            options.noise_floor_factor
        };
        !within(e, floor, factor)
    };
    let profiling = Profiling::new(&fit_log, options);
    let mut current = nominal_fit.clone();
    let mut current_heldout = nominal_heldout;
    let mut current_floor = nominal_floor;
    let mut effects = Vec::new();
    let mut candidates = Vec::new();
    let mut removed: Vec<&'static str> = Vec::new();
    let mut step = 0;
    while effects.len() < options.max_effects
        && keep_searching(&current_heldout, &current_floor, effects.len())
    {
        step += 1;
        let best = forward_step(
            &search,
            &profiling,
            step,
            &current,
            (&current_heldout, &current_floor),
            &removed,
            &mut candidates,
            &progress,
        );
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
            best.kind,
            &best.score,
            &best.fit,
            &best.heldout_before,
            &best.heldout,
        ));
        current = best.fit;
        current_heldout = best.heldout;
        backward_check(
            &search,
            step,
            &mut effects,
            &mut removed,
            &mut current,
            &mut current_heldout,
            &progress,
        );
        current_floor = search.floor(&current.model, current.report.substeps);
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
