//! The discrepancy workflow for any [`Diagnosable`] model on logs with named columns: fit the
//! nominal model, then add the library's effects that enter the model's balances one at a
//! time while one lowers the error on logs the fit did not see (cross-validation by log),
//! and refit the kept model on all logs. The verdict compares the nominal model's held-out
//! error with the floor an exact model would reach: the outputs' quantisation and the noise of
//! the logged inputs.
//!
//! The `servo-pendulum` model ([`crate::servo::diagnose`]) and the user model of the
//! `custom_actuator` example go through this same code.

mod diagnosable;
mod fits;
mod floor;

use std::time::Instant;

pub use diagnosable::{Diagnosable, FittedModel};
pub use floor::output_steps;

use crate::diagnose::StepTiming;
use crate::effects::EffectKind;
use crate::generic_fit::{evaluate_model, GenericFitError, GenericFitOptions, LogScore};
use crate::named_log::SignalLog;
use fits::{fit_from_starts, fit_nominal, refit_on_all, FitPlan, Folds};
use floor::{input_noise_floor, quantisation_floor};

/// Options of [`diagnose_model`].
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDiagnoseOptions {
    /// The fits' options.
    pub fit: GenericFitOptions,
    /// Cross-validation folds by log (log i is held out in fold i mod folds); at least 2.
    pub folds: usize,
    /// Relative decrease of the held-out mean MAE an effect must bring to be kept.
    pub min_gain: f64,
    /// Starts of each candidate's fit per parameter of the new effect: the library's start,
    /// then 3× and 0.3× it (within bounds), the first `starts_per_parameter` of these for every
    /// parameter, all combinations; the best training fit is kept.
    pub starts_per_parameter: usize,
    /// The nominal model's held-out mean MAE at most this many times the error floor
    /// (quantisation + input noise) is `no_missing_effect` when no effect pays.
    pub floor_factor: f64,
    /// Standard deviation of the noise on each logged input, in the order of the model's
    /// inputs and disturbances (SI units; shorter: the rest are exact): the logged command
    /// is not what the plant received (a measured current, a noisy drive). Sets the input
    /// noise floor of the verdict.
    pub input_noise: Vec<f64>,
    /// Fit each model first on the logs' first this many seconds, then on the whole logs
    /// from there (`None`: whole logs at once). Output-error fits of a lightly damped
    /// oscillation over long logs have local minima a short head does not have.
    pub head_seconds: Option<f64>,
    /// The effects tried, in this order (default: the whole library); a model is offered
    /// those entering its balances.
    pub library: &'static [EffectKind],
}

impl Default for ModelDiagnoseOptions {
    fn default() -> Self {
        Self {
            fit: GenericFitOptions::default(),
            folds: 3,
            min_gain: 0.03,
            starts_per_parameter: 1,
            floor_factor: 3.0,
            input_noise: Vec::new(),
            head_seconds: None,
            library: &EffectKind::ALL,
        }
    }
}

/// Why the workflow failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelDiagnoseError {
    /// Too few logs to hold some out.
    #[error("{found} logs: the held-out criterion needs at least {needed} (one per fold)")]
    TooFewLogs {
        /// Logs given.
        found: usize,
        /// Logs needed.
        needed: usize,
    },
    /// A fit or a simulation failed.
    #[error(transparent)]
    Fit(#[from] GenericFitError),
}

/// The verdict of [`diagnose_model`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelVerdict {
    /// At least one effect lowered the held-out error and is kept.
    EffectsFound,
    /// None did, and the nominal model is already at the error floor (quantisation + input
    /// noise).
    NoMissingEffect,
    /// None did, and the nominal model's held-out error is well above the floor.
    Unexplained,
}

/// One candidate tried in one round of the forward selection.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CandidateTrial {
    /// The selection round (1-based).
    pub round: usize,
    /// The effect tried.
    pub effect: EffectKind,
    /// Held-out mean MAE of the model with it (output units, rad for angles).
    pub heldout_mae_rad: f64,
    /// Relative decrease against the round's current model.
    pub gain: f64,
    /// Why it is not plausible, if it is not (in any fold).
    pub implausible: Option<String>,
    /// It was kept.
    pub kept: bool,
}

/// What [`diagnose_model`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDiagnosis<M> {
    /// The verdict.
    pub verdict: ModelVerdict,
    /// The effects kept, in the order they were added.
    pub effects: Vec<EffectKind>,
    /// The nominal model fitted on all logs.
    pub nominal: FittedModel<M>,
    /// The final model fitted on all logs.
    pub final_model: FittedModel<M>,
    /// Held-out mean MAE of the nominal model, by cross-validation over the logs (output
    /// units, rad for angles).
    pub nominal_heldout_mae_rad: f64,
    /// The same for the final model.
    pub final_heldout_mae_rad: f64,
    /// Per-log scores of the nominal model fitted on all logs.
    pub nominal_per_log: Vec<LogScore>,
    /// Per-log scores of the final model fitted on all logs.
    pub final_per_log: Vec<LogScore>,
    /// Every candidate tried.
    pub candidates: Vec<CandidateTrial>,
    /// The MAE of the outputs' quantisation alone: the mean over outputs of a quarter of the
    /// smallest step each shows in the logs (output units; 0 for an unquantised output).
    pub quantisation_floor_rad: f64,
    /// The MAE the inputs' noise ([`ModelDiagnoseOptions::input_noise`]) alone gives the
    /// nominal model fitted on all logs (output units; 0 without input noise).
    pub input_noise_floor_rad: f64,
    /// Time of each step.
    pub timings: Vec<StepTiming>,
}

/// Runs the workflow from `nominal` on `logs` (all of them fit the final model; the selection
/// holds logs out by cross-validation).
pub fn diagnose_model<M, const NX: usize, const NY: usize>(
    nominal: &M,
    logs: &[SignalLog],
    options: &ModelDiagnoseOptions,
) -> Result<ModelDiagnosis<M>, ModelDiagnoseError>
where
    M: Diagnosable<NX, NY>,
{
    let folds_n = options.folds.max(2);
    if logs.len() < folds_n {
        return Err(ModelDiagnoseError::TooFewLogs {
            found: logs.len(),
            needed: folds_n,
        });
    }
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: String, timings: &mut Vec<StepTiming>| {
        timings.push(StepTiming {
            step: name,
            seconds: clock.elapsed().as_secs_f64(),
        });
        clock = Instant::now();
    };

    let plan = FitPlan {
        options: &options.fit,
        head_seconds: options.head_seconds,
    };
    let folds = Folds::new(logs, folds_n);
    let mut current = folds.fit_each(|_, train| fit_nominal(nominal, train, &plan))?;
    let nominal_heldout = folds.heldout(&current)?;
    lap("nominal fit (held-out folds)".into(), &mut timings);

    let mut model = nominal.clone();
    let mut heldout = nominal_heldout;
    let mut candidates = Vec::new();
    let mut round = 0;
    loop {
        round += 1;
        let mut best: Option<(usize, Vec<FittedModel<M>>, f64)> = None;
        let offered: Vec<EffectKind> = model.offered(options.library).collect();
        for effect in offered {
            let trial_model = model.with_effect(effect);
            let fitted = folds.fit_each(|f, train| {
                fit_from_starts(
                    &trial_model,
                    train,
                    &current[f],
                    &plan,
                    options.starts_per_parameter,
                )
            })?;
            let score = folds.heldout(&fitted)?;
            let implausible = fitted
                .iter()
                .find_map(|p| p.model.plausible(&p.theta).err());
            let gain = (heldout - score) / heldout;
            candidates.push(CandidateTrial {
                round,
                effect,
                heldout_mae_rad: score,
                gain,
                implausible: implausible.clone(),
                kept: false,
            });
            if implausible.is_none()
                && gain >= options.min_gain
                && best.as_ref().is_none_or(|b| score < b.2)
            {
                best = Some((candidates.len() - 1, fitted, score));
            }
        }
        lap(format!("round {round}: candidates"), &mut timings);
        let Some((index, fitted, score)) = best else {
            break;
        };
        candidates[index].kept = true;
        model = model.with_effect(candidates[index].effect);
        current = fitted;
        heldout = score;
    }

    let nominal_fit = fit_nominal(nominal, logs, &plan)?;
    let nominal_per_log = evaluate_model(&nominal_fit.model, &nominal_fit.theta, logs)?;
    let effects = model.effect_set().kinds()[nominal.effect_set().kinds().len()..].to_vec();
    let final_model = if effects.is_empty() {
        nominal_fit.clone()
    } else {
        refit_on_all(&model, logs, &nominal_fit, &current[0], &plan)?
    };
    let final_per_log = evaluate_model(&final_model.model, &final_model.theta, logs)?;
    lap("final refit on all logs".into(), &mut timings);

    let quantisation = quantisation_floor(logs);
    let input_noise = input_noise_floor(&nominal_fit, logs, &options.input_noise)?;
    let verdict = if !effects.is_empty() {
        ModelVerdict::EffectsFound
    } else if nominal_heldout <= options.floor_factor * (quantisation + input_noise) {
        ModelVerdict::NoMissingEffect
    } else {
        ModelVerdict::Unexplained
    };
    Ok(ModelDiagnosis {
        verdict,
        effects,
        nominal: nominal_fit,
        final_model,
        nominal_heldout_mae_rad: nominal_heldout,
        final_heldout_mae_rad: heldout,
        nominal_per_log,
        final_per_log,
        candidates,
        quantisation_floor_rad: quantisation,
        input_noise_floor_rad: input_noise,
        timings,
    })
}
