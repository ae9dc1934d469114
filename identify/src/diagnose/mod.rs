//! The discrepancy workflow (docs/reference.md §5): fit the nominal model, localise where it
//! and the log disagree, score every effect of the library by refitting the full model plus
//! that effect, add effects greedily while one passes the acceptance rules, and give a
//! verdict — `effects_found`, `no_missing_effect` or `unexplained` (never a forced name).

mod backward;
mod candidates;
mod effects;
mod error;
mod floor;
mod localisation;
mod localise;
mod nominal;
mod operating;
mod options;
mod report;
mod screening;
mod trial;

use std::collections::BTreeMap;

use sinew_actuators::ScrewCableSea;

use crate::fit::{evaluate, Evaluation, FitError, FitOptions, Signals};
use crate::log::BenchLog;
use crate::windows::{WindowSet, Windows};

pub use effects::Balance;
pub use localisation::{ConditionBin, Localisation, RevealingPlot};
pub use report::{CandidateScore, EffectEvidence, FoundEffect, Report, StepTiming, Verdict};

use backward::still_pays;
use candidates::Scored;
use effects::EffectKind;
pub use error::DiagnoseError;
use nominal::{fit_nominal, head, resolve_sensors};
use operating::Operating;
use options::check;
pub use options::DiagnoseOptions;
use screening::screen;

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
    let within = |e: &Evaluation, floor: &Signals, factor: f64| {
        e.rmse.q <= factor * floor.q && e.rmse.theta_m <= factor * floor.theta_m
    };
    let at_floor = |e: &Evaluation, floor: &Signals| within(e, floor, options.noise_floor_factor);
    // The first effect is looked for whenever the nominal model is not right at its floor;
    // further ones only while the model is not complete by the verdict's rule.
    let search = |e: &Evaluation, floor: &Signals, found: usize| {
        let factor = if found == 0 {
            options.search_floor_factor.min(options.noise_floor_factor)
        } else {
            options.noise_floor_factor
        };
        !within(e, floor, factor)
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
    while effects.len() < options.max_effects
        && search(&current_heldout, &current_floor, effects.len())
    {
        step += 1;
        let mut best: Option<Scored> = None;
        // Screening and profiles are cheap; a refit of the whole model is not. Every effect
        // is profiled, and only the ones whose profile lowers the cost on the profile windows
        // most are refitted and scored.
        let profile_before = evaluate(
            &current.model,
            &fit_log,
            &profile_windows,
            WindowSet::Training,
            weights,
            current.report.substeps,
        )
        .map_or(f64::INFINITY, |e| e.weighted_rss);
        let mut profiled = Vec::new();
        let mut baselines: Vec<(&'static [sinew_actuators::ScrewCableParameter], f64)> = Vec::new();
        for kind in EffectKind::ALL {
            let name = kind.name();
            if kind.is_on(&current.model.effects) || removed.contains(&name) {
                continue;
            }
            let trials = screen(kind, &current.model, &fit_log, &points, options);
            let Some(mut screened) = candidates::profile(
                kind,
                trials,
                &fit_log,
                &profile_windows,
                &fit_options,
                options.profile_iterations,
                nominal,
            ) else {
                continue;
            };
            let partners = kind.partners();
            let baseline = match baselines.iter().find(|(p, _)| *p == partners) {
                Some(&(_, cost)) => cost,
                None => {
                    let cost = candidates::partner_baseline(
                        partners,
                        &current.model,
                        &fit_log,
                        &profile_windows,
                        &fit_options,
                        options.profile_iterations,
                        nominal,
                    )
                    .map_or(profile_before, |c| c.min(profile_before));
                    baselines.push((partners, cost));
                    cost
                }
            };
            screened.profile_gain = 1.0 - screened.profile_cost / baseline;
            progress(format!(
                "step {step}: {name} ({}) explains {:.1} % of the equation error, its profile \
                 {:.1} % of the output error",
                screened.shape,
                100.0 * screened.explained,
                100.0 * screened.profile_gain
            ));
            profiled.push((kind, screened));
        }
        profiled.sort_by(|a, b| b.1.profile_gain.total_cmp(&a.1.profile_gain));
        let best_gain = profiled.first().map_or(0.0, |(_, s)| s.profile_gain);
        for (rank, (kind, screened)) in profiled.into_iter().enumerate() {
            let name = kind.name();
            if rank >= options.refits_per_step
                || (rank > 0 && screened.profile_gain < options.refit_gain_fraction * best_gain)
            {
                candidates.push(candidates::unrefitted(kind, step, &screened, rank));
                continue;
            }
            progress(format!(
                "step {step}: refitting {name} from {:?}",
                kind.parameters_in(&screened.model)
            ));
            let scored = candidates::score(
                kind,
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
            best.kind,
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
            let Some(kind) = EffectKind::from_name(name) else {
                i += 1;
                continue;
            };
            match still_pays(
                kind,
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
