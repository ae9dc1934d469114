//! The discrepancy workflow of the servo-pendulum model on real logs: fit Coulomb + viscous
//! friction, then add the library's effects one at a time while one lowers the error on logs
//! the fit did not see (cross-validation by log), refit the kept model on all logs.

use std::time::{Duration, Instant};

use super::effects::EffectKind;
use super::{FrictionLaw, ServoParams, ServoPendulum};
use crate::generic_fit::{
    evaluate_model, fit_model, mean_mae, GenericFitError, GenericFitOptions, LogScore, Loss,
};
use crate::model::Parametric;
use crate::named_log::SignalLog;

/// Options of [`diagnose_servo`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoDiagnoseOptions {
    /// The fits' options (default: the pseudo-Huber loss with δ = 10 mrad, so the fits
    /// minimise about the mean absolute error the logs are scored with).
    pub fit: GenericFitOptions,
    /// Cross-validation folds by log (log i is held out in fold i mod folds); at least 2.
    pub folds: usize,
    /// Relative decrease of the held-out mean MAE an effect must bring to be kept.
    pub min_gain: f64,
    /// Starts of each candidate's fit per parameter of the new effect: the library's start,
    /// then 3× and 0.3× it (within bounds), the first `starts_per_parameter` of these for every
    /// parameter, all combinations; the best training fit is kept. The output-error cost of a
    /// stick–slip model has local minima.
    pub starts_per_parameter: usize,
    /// The friction law of the fits (scores always use the exact stick–slip law).
    pub fit_law: FrictionLaw,
    /// Longest integration sub-step inside each logged interval (`None`: one step per
    /// interval). Stick–slip resolved over the 3–6 ms of a servo's log misplaces the
    /// instants the joint sticks and slips.
    pub max_substep: Option<Duration>,
    /// The effects tried, in this order (default: the whole library).
    pub library: &'static [EffectKind],
}

impl Default for ServoDiagnoseOptions {
    fn default() -> Self {
        Self {
            fit: GenericFitOptions {
                loss: Loss::PseudoHuber { delta: 0.01 },
                ..GenericFitOptions::default()
            },
            folds: 3,
            min_gain: 0.03,
            starts_per_parameter: 1,
            fit_law: FrictionLaw::StickSlip,
            max_substep: Some(Duration::from_millis(1)),
            library: &EffectKind::ALL,
        }
    }
}

/// Why the workflow failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoDiagnoseError {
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

/// The verdict of [`diagnose_servo`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ServoVerdict {
    /// At least one effect lowered the held-out error and is kept.
    EffectsFound,
    /// None did, and the nominal model is already at the encoder's quantisation floor.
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
    /// Held-out mean MAE of the model with it (rad).
    pub heldout_mae_rad: f64,
    /// Relative decrease against the round's current model.
    pub gain: f64,
    /// Why it is not plausible, if it is not (in any fold).
    pub implausible: Option<String>,
    /// It was kept.
    pub kept: bool,
}

/// Wall-clock time of one step of the workflow.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepTiming {
    /// The step.
    pub step: String,
    /// Seconds.
    pub seconds: f64,
}

/// What [`diagnose_servo`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ServoDiagnosis {
    /// The verdict.
    pub verdict: ServoVerdict,
    /// The effects kept, in the order they were added.
    pub effects: Vec<EffectKind>,
    /// Coulomb + viscous fitted on all logs.
    pub nominal: ServoParams,
    /// The final model fitted on all logs.
    pub final_model: ServoParams,
    /// Held-out mean MAE (rad) of the nominal model, by cross-validation over the logs.
    pub nominal_heldout_mae_rad: f64,
    /// The same for the final model.
    pub final_heldout_mae_rad: f64,
    /// Per-log scores of the nominal model fitted on all logs.
    pub nominal_per_log: Vec<LogScore>,
    /// Per-log scores of the final model fitted on all logs.
    pub final_per_log: Vec<LogScore>,
    /// Every candidate tried.
    pub candidates: Vec<CandidateTrial>,
    /// The encoder's quantisation floor of the MAE (rad): a quarter of the smallest position
    /// step in the logs (the MAE of rounding).
    pub quantisation_floor_rad: f64,
    /// Time of each step.
    pub timings: Vec<StepTiming>,
}

/// The smallest non-zero change of the first output over all logs (the encoder's step).
pub fn encoder_step(logs: &[SignalLog]) -> f64 {
    let mut step = f64::INFINITY;
    for log in logs {
        for k in 1..log.y.len() {
            let d = (log.y[k][0] - log.y[k - 1][0]).abs();
            if d > 1e-12 && d < step {
                step = d;
            }
        }
    }
    step
}

/// The start of a model's fit: the given values of the effects it shares with `from`, the
/// library's start values for the others.
fn extend(from: &ServoParams, model: &ServoPendulum) -> Vec<f64> {
    let mut theta = from.theta[..super::NOMINAL_PARAMETERS.len()].to_vec();
    for e in model.effects() {
        let mut at = super::NOMINAL_PARAMETERS.len();
        let mut found = None;
        for f in from.model.effects() {
            if f == e {
                found = Some(at);
            }
            at += f.parameters().len();
        }
        match found {
            Some(at) => theta.extend_from_slice(&from.theta[at..at + e.parameters().len()]),
            None => theta.extend(e.parameters().iter().map(|p| p.start)),
        }
    }
    theta
}

/// Nominal fits from a few starts of the motor constants (the output-error cost has local
/// minima in k_t, R); the best is kept.
fn fit_nominal(
    model: &ServoPendulum,
    logs: &[SignalLog],
    options: &GenericFitOptions,
    law: FrictionLaw,
) -> Result<ServoParams, GenericFitError> {
    let model = model.clone();
    let fitted = model.with_law(law);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for (kt, armature) in [(0.8, 0.005), (1.6, 0.002), (0.4, 0.01)] {
        let mut start: Vec<f64> = model.parameters().iter().map(|p| p.start).collect();
        start[0] = kt;
        start[2] = armature;
        let Ok(fit) = fit_model(&fitted, logs, &start, options) else {
            continue;
        };
        if best.as_ref().is_none_or(|b| fit.cost < b.0) {
            best = Some((fit.cost, fit.theta()));
        }
    }
    let (_, theta) = best.ok_or(GenericFitError::Diverged {
        file: logs[0].file.clone(),
        t: logs[0].t[0],
    })?;
    Ok(ServoParams { model, theta })
}

fn fit_from(
    model: &ServoPendulum,
    logs: &[SignalLog],
    from: &ServoParams,
    options: &GenericFitOptions,
    law: FrictionLaw,
) -> Result<ServoParams, GenericFitError> {
    fit_from_starts(model, logs, from, options, 0, law)
}

/// The best of fits from `from` with the new effects at the library's start and, with
/// `per_parameter` > 1, the last (new) effect's parameters on a grid of ×1, ×3, ×0.3 their
/// start (within bounds).
fn fit_from_starts(
    model: &ServoPendulum,
    logs: &[SignalLog],
    from: &ServoParams,
    options: &GenericFitOptions,
    per_parameter: usize,
    law: FrictionLaw,
) -> Result<ServoParams, GenericFitError> {
    let fitted = model.with_law(law);
    let base = extend(from, model);
    let infos = model.parameters();
    let new = model
        .effects()
        .last()
        .filter(|e| !from.model.effects().contains(e))
        .map_or(infos.len()..infos.len(), |e| {
            infos.len() - e.parameters().len()..infos.len()
        });
    let factors = &[1.0, 3.0, 0.3][..per_parameter.clamp(1, 3)];
    let mut starts = vec![base];
    for at in new {
        let info = &infos[at];
        starts = starts
            .iter()
            .flat_map(|start| {
                factors.iter().map(move |f| {
                    let mut s = start.clone();
                    s[at] = (s[at] * f).clamp(info.lower, info.upper);
                    s
                })
            })
            .collect();
    }
    starts.dedup();
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut last_error = None;
    for start in starts {
        match fit_model(&fitted, logs, &start, options) {
            Ok(fit) if best.as_ref().is_none_or(|b| fit.cost < b.0) => {
                best = Some((fit.cost, fit.theta()))
            }
            Ok(_) => {}
            Err(e) => last_error = Some(e),
        }
    }
    match (best, last_error) {
        (Some((_, theta)), _) => Ok(ServoParams {
            model: model.clone(),
            theta,
        }),
        (None, Some(e)) => Err(e),
        (None, None) => Err(GenericFitError::NoLogs),
    }
}

/// Runs `fit(fold, its training logs)` for every fold, one thread per fold.
fn per_fold<F>(folds: &Folds, fit: F) -> Result<Vec<ServoParams>, GenericFitError>
where
    F: Fn(usize, &[SignalLog]) -> Result<ServoParams, GenericFitError> + Sync,
{
    std::thread::scope(|scope| {
        let handles: Vec<_> = folds
            .train
            .iter()
            .enumerate()
            .map(|(f, train)| {
                let fit = &fit;
                scope.spawn(move || fit(f, train))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    })
}

struct Folds {
    train: Vec<Vec<SignalLog>>,
    test: Vec<Vec<SignalLog>>,
}

impl Folds {
    fn new(logs: &[SignalLog], folds: usize) -> Self {
        let pick = |f: usize, held: bool| {
            logs.iter()
                .enumerate()
                .filter(|(i, _)| (i % folds == f) == held)
                .map(|(_, l)| l.clone())
                .collect()
        };
        Self {
            train: (0..folds).map(|f| pick(f, false)).collect(),
            test: (0..folds).map(|f| pick(f, true)).collect(),
        }
    }

    /// Held-out mean MAE over all held-out logs of all folds.
    fn heldout(&self, fitted: &[ServoParams]) -> Result<f64, GenericFitError> {
        let mut scores = Vec::new();
        for (f, params) in fitted.iter().enumerate() {
            scores.extend(evaluate_model(&params.model, &params.theta, &self.test[f])?);
        }
        Ok(mean_mae(&scores))
    }
}

/// Runs the workflow on `logs` (all of them fit the final model; the selection holds logs
/// out by cross-validation).
pub fn diagnose_servo(
    logs: &[SignalLog],
    options: &ServoDiagnoseOptions,
) -> Result<ServoDiagnosis, ServoDiagnoseError> {
    let folds_n = options.folds.max(2);
    if logs.len() < folds_n {
        return Err(ServoDiagnoseError::TooFewLogs {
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

    let folds = Folds::new(logs, folds_n);
    let nominal_model = ServoPendulum::nominal().with_max_substep(options.max_substep);
    let mut current = per_fold(&folds, |_, train| {
        fit_nominal(&nominal_model, train, &options.fit, options.fit_law)
    })?;
    let nominal_heldout = folds.heldout(&current)?;
    lap("nominal fit (held-out folds)".into(), &mut timings);

    let mut model = nominal_model.clone();
    let mut heldout = nominal_heldout;
    let mut candidates = Vec::new();
    let mut round = 0;
    loop {
        round += 1;
        let mut best: Option<(usize, Vec<ServoParams>, f64)> = None;
        for &effect in options.library {
            if model
                .effects()
                .iter()
                .any(|&e| e == effect || e.excludes(effect))
            {
                continue;
            }
            let trial_model = model.with(effect);
            let fitted = per_fold(&folds, |f, train| {
                fit_from_starts(
                    &trial_model,
                    train,
                    &current[f],
                    &options.fit,
                    options.starts_per_parameter,
                    options.fit_law,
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
        model = model.with(candidates[index].effect);
        current = fitted;
        heldout = score;
    }

    let nominal = fit_nominal(&nominal_model, logs, &options.fit, options.fit_law)?;
    let nominal_per_log = evaluate_model(&nominal.model, &nominal.theta, logs)?;
    let final_model = if model.effects().is_empty() {
        nominal.clone()
    } else {
        // The kept effects were fitted one after another in the folds: start from the
        // nominal fit and from the first fold's parameters, keep the better fit.
        let (staged, alternative) = std::thread::scope(|scope| {
            let staged =
                scope.spawn(|| fit_from(&model, logs, &nominal, &options.fit, options.fit_law));
            let alternative = fit_from(&model, logs, &current[0], &options.fit, options.fit_law);
            (
                staged
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                alternative,
            )
        });
        let (staged, alternative) = (staged?, alternative?);
        let cost = |p: &ServoParams| -> Result<f64, GenericFitError> {
            Ok(mean_mae(&evaluate_model(&p.model, &p.theta, logs)?))
        };
        if cost(&alternative)? < cost(&staged)? {
            alternative
        } else {
            staged
        }
    };
    let final_per_log = evaluate_model(&final_model.model, &final_model.theta, logs)?;
    lap("final refit on all logs".into(), &mut timings);

    let floor = encoder_step(logs) / 4.0;
    let verdict = if !model.effects().is_empty() {
        ServoVerdict::EffectsFound
    } else if nominal_heldout <= 3.0 * floor {
        ServoVerdict::NoMissingEffect
    } else {
        ServoVerdict::Unexplained
    };
    Ok(ServoDiagnosis {
        verdict,
        effects: model.effects().to_vec(),
        nominal,
        final_model,
        nominal_heldout_mae_rad: nominal_heldout,
        final_heldout_mae_rad: heldout,
        nominal_per_log,
        final_per_log,
        candidates,
        quantisation_floor_rad: floor,
        timings,
    })
}
