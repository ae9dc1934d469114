//! The fits of the workflow: the nominal model from its starts, a model with one more effect
//! from the model before it, and the cross-validation folds by log they run in.

use super::diagnosable::{Diagnosable, FittedModel};
use crate::generic_fit::{
    evaluate_model, fit_model, mean_mae, GenericFit, GenericFitError, GenericFitOptions,
};
use crate::model::Parametric;
use crate::named_log::SignalLog;

/// The start of a model's fit: the nominal values and those of the effects it shares with
/// `from`, the library's start values for the others.
fn extend<M, const NX: usize, const NY: usize>(from: &FittedModel<M>, model: &M) -> Vec<f64>
where
    M: Diagnosable<NX, NY>,
{
    let nominal = model.effect_set().nominal_parameters();
    let mut theta = from.theta[..nominal].to_vec();
    for &e in model.effect_set().kinds() {
        let n = e.parameters().len();
        match from.model.effect_set().offsets().find(|&(f, _)| f == e) {
            Some((_, at)) => theta.extend_from_slice(&from.theta[at..at + n]),
            None => theta.extend(e.parameters().iter().map(|p| p.start)),
        }
    }
    theta
}

/// How a fit runs: its options, and the continuation in the logs' length.
#[derive(Clone, Copy, Debug)]
pub(super) struct FitPlan<'a> {
    pub(super) options: &'a GenericFitOptions,
    /// Fit the logs' first this many seconds first, then the whole logs from there.
    pub(super) head_seconds: Option<f64>,
}

impl FitPlan<'_> {
    /// One fit from `start`, continued from the logs' heads when asked: over a long log an
    /// oscillation a few per cent off in frequency drifts by whole periods, and the output
    /// error has local minima a short head does not have.
    fn fit<M, const NX: usize, const NY: usize>(
        &self,
        model: &M,
        logs: &[SignalLog],
        start: &[f64],
    ) -> Result<GenericFit, GenericFitError>
    where
        M: Parametric<NX, NY>,
    {
        let Some(head) = self.head_seconds else {
            return fit_model(model, logs, start, self.options);
        };
        let heads: Vec<SignalLog> = logs.iter().map(|l| l.head(head)).collect();
        let first = fit_model(model, &heads, start, self.options)?;
        fit_model(model, logs, &first.theta(), self.options)
    }

    /// The lowest-cost fit of `model` from each of `starts`; the last error when none
    /// succeeds.
    fn best_of<M, const NX: usize, const NY: usize>(
        &self,
        model: &M,
        logs: &[SignalLog],
        starts: Vec<Vec<f64>>,
    ) -> Result<FittedModel<M>, GenericFitError>
    where
        M: Diagnosable<NX, NY>,
    {
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut last_error = None;
        for start in starts {
            match self.fit(model, logs, &start) {
                Ok(fit) if best.as_ref().is_none_or(|b| fit.cost < b.0) => {
                    best = Some((fit.cost, fit.theta()))
                }
                Ok(_) => {}
                Err(e) => last_error = Some(e),
            }
        }
        match (best, last_error) {
            (Some((_, theta)), _) => Ok(FittedModel {
                model: model.clone(),
                theta,
            }),
            (None, Some(e)) => Err(e),
            (None, None) => Err(GenericFitError::NoLogs),
        }
    }
}

/// The nominal model fitted from each of its [`nominal_starts`](Diagnosable::nominal_starts);
/// the lowest cost is kept.
pub(super) fn fit_nominal<M, const NX: usize, const NY: usize>(
    model: &M,
    logs: &[SignalLog],
    plan: &FitPlan,
) -> Result<FittedModel<M>, GenericFitError>
where
    M: Diagnosable<NX, NY>,
{
    plan.best_of(model, logs, model.nominal_starts())
}

/// The best of fits of `model` from `from` with its new effects at the library's start and,
/// with `per_parameter` > 1, the last (new) effect's parameters on a grid of ×1, ×3, ×0.3
/// their start (within bounds).
pub(super) fn fit_from_starts<M, const NX: usize, const NY: usize>(
    model: &M,
    logs: &[SignalLog],
    from: &FittedModel<M>,
    plan: &FitPlan,
    per_parameter: usize,
) -> Result<FittedModel<M>, GenericFitError>
where
    M: Diagnosable<NX, NY>,
{
    let base = extend(from, model);
    let infos = model.parameters();
    let new = model
        .effect_set()
        .kinds()
        .last()
        .filter(|e| !from.model.effect_set().kinds().contains(e))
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
    plan.best_of(model, logs, starts)
}

/// The final model on all logs: fitted from the nominal fit and from the first fold's
/// parameters (the kept effects were fitted one after another in the folds); the lower
/// mean MAE is kept.
pub(super) fn refit_on_all<M, const NX: usize, const NY: usize>(
    model: &M,
    logs: &[SignalLog],
    nominal: &FittedModel<M>,
    first_fold: &FittedModel<M>,
    plan: &FitPlan,
) -> Result<FittedModel<M>, GenericFitError>
where
    M: Diagnosable<NX, NY>,
{
    let (staged, alternative) = std::thread::scope(|scope| {
        let staged = scope.spawn(|| fit_from_starts(model, logs, nominal, plan, 0));
        let alternative = fit_from_starts(model, logs, first_fold, plan, 0);
        (
            staged
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            alternative,
        )
    });
    let (staged, alternative) = (staged?, alternative?);
    let cost = |p: &FittedModel<M>| -> Result<f64, GenericFitError> {
        Ok(mean_mae(&evaluate_model(&p.model, &p.theta, logs)?))
    };
    Ok(if cost(&alternative)? < cost(&staged)? {
        alternative
    } else {
        staged
    })
}

/// Cross-validation folds by log: log i is held out in fold i mod folds.
pub(super) struct Folds {
    train: Vec<Vec<SignalLog>>,
    test: Vec<Vec<SignalLog>>,
}

impl Folds {
    pub(super) fn new(logs: &[SignalLog], folds: usize) -> Self {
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

    /// Runs `fit(fold, its training logs)` for every fold, one thread per fold.
    pub(super) fn fit_each<M, F>(&self, fit: F) -> Result<Vec<FittedModel<M>>, GenericFitError>
    where
        M: Send,
        F: Fn(usize, &[SignalLog]) -> Result<FittedModel<M>, GenericFitError> + Sync,
    {
        std::thread::scope(|scope| {
            let handles: Vec<_> = self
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

    /// Held-out mean MAE over all held-out logs of all folds.
    pub(super) fn heldout<M, const NX: usize, const NY: usize>(
        &self,
        fitted: &[FittedModel<M>],
    ) -> Result<f64, GenericFitError>
    where
        M: Diagnosable<NX, NY>,
    {
        let mut scores = Vec::new();
        for (f, params) in fitted.iter().enumerate() {
            scores.extend(evaluate_model(&params.model, &params.theta, &self.test[f])?);
        }
        Ok(mean_mae(&scores))
    }
}
