//! The forward step of the stepwise selection: every effect of the library not yet in the
//! model is screened by equation error and profiled by output error on a few windows (cheap),
//! and only those whose profiles lower the cost most are refitted with the whole model and
//! scored (a refit is not cheap).

use super::candidates::{self, Scored};
use super::effects::EffectKind;
use super::operating::Operating;
use super::options::DiagnoseOptions;
use super::report::CandidateScore;
use super::screening::{screen, Screened};
use super::search::Search;
use super::significance::critical_value;
use crate::fit::{evaluate, Evaluation, Fit, Signals};
use crate::log::BenchLog;
use crate::windows::{WindowSet, Windows};

/// What the effects are screened and profiled on.
pub(super) struct Profiling {
    /// The operating points of the fit log (equation-error screening).
    pub(super) points: Operating,
    /// A few training windows of the fit log (output-error profiles of the start values).
    pub(super) windows: Windows,
}

impl Profiling {
    /// The operating points of all of `fit_log` and every k-th of its training windows, k
    /// such that about `options.profile_windows` remain.
    pub(super) fn new(fit_log: &BenchLog, options: &DiagnoseOptions) -> Self {
        let points = Operating::new(
            fit_log,
            0..fit_log.len(),
            options.fit.derivative_half_width,
            options.screening_stride,
        );
        let all = Windows::from_options(fit_log, &options.fit);
        let training: Vec<_> = all.select(WindowSet::Training).copied().collect();
        let stride = training
            .len()
            .div_ceil(options.profile_windows.max(1))
            .max(1);
        let windows = Windows {
            windows: training.into_iter().step_by(stride).collect(),
            ..all
        };
        Self { points, windows }
    }
}

/// Step `step` forward from `current`: the best refitted candidate that passes the
/// acceptance rules, if any. Every candidate's score goes to `candidates`; effects in
/// `removed` (dropped by an earlier backward check) are not tried again.
#[allow(clippy::too_many_arguments)]
pub(super) fn forward_step(
    search: &Search<'_>,
    profiling: &Profiling,
    step: usize,
    current: &Fit,
    (current_heldout, current_floor): (&Evaluation, &Signals),
    removed: &[&'static str],
    candidates: &mut Vec<CandidateScore>,
    progress: &dyn Fn(String),
) -> Option<Scored> {
    let (profiled, hypotheses) = profile_all(search, profiling, step, current, removed, progress);
    let critical = critical_value(search.options.significance_level, hypotheses);
    let required = candidates::required_heldout_gain(
        current_heldout,
        current_floor,
        search.weights,
        search.options,
    );
    progress(format!(
        "step {step}: {hypotheses} shapes screened: an amplitude needs {critical:.2} standard \
         errors, the held-out error a gain of {:.1} %",
        100.0 * required
    ));
    refit_best(
        search,
        step,
        profiled,
        (critical, required),
        current,
        current_heldout,
        candidates,
        progress,
    )
}

/// Every effect not in `current` nor in `removed`, screened and profiled, with its profile's
/// gain over the current model with only the effect's partners refitted, best gain first;
/// and the number of shapes screened (the hypotheses of the step's significance test).
fn profile_all(
    search: &Search<'_>,
    profiling: &Profiling,
    step: usize,
    current: &Fit,
    removed: &[&'static str],
    progress: &dyn Fn(String),
) -> (Vec<(EffectKind, Screened)>, usize) {
    let (fit_log, options) = (search.fit_log, search.options);
    let profile_before = evaluate(
        &current.model,
        fit_log,
        &profiling.windows,
        WindowSet::Training,
        search.weights,
        current.report.substeps,
    )
    .map_or(f64::INFINITY, |e| e.weighted_rss);
    let mut profiled = Vec::new();
    let mut hypotheses = 0;
    let mut baselines: Vec<(&'static [sinew_actuators::ScrewCableParameter], f64)> = Vec::new();
    for kind in EffectKind::ALL {
        let name = kind.name();
        if kind.is_on(&current.model.effects) || removed.contains(&name) {
            continue;
        }
        let trials = screen(kind, &current.model, fit_log, &profiling.points, options);
        hypotheses += trials.len();
        let Some(mut screened) = candidates::profile(
            kind,
            trials,
            fit_log,
            &profiling.windows,
            &search.fit_options,
            options.profile_iterations,
            search.nominal,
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
                    fit_log,
                    &profiling.windows,
                    &search.fit_options,
                    options.profile_iterations,
                    search.nominal,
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
    (profiled, hypotheses)
}

/// Refits and scores the first `options.refits_per_step` of `profiled` (best first) whose
/// gain is within `options.refit_gain_fraction` of the best one's, and reports the others
/// unrefitted. A leader whose refit fails or ends on the box of the fits is no reference: its
/// profile gain came along a degenerate direction (on the independent position-dependent-friction
/// log a 2-cycle cogging torque led the profiles at 54 % against the friction ripple's 25 %
/// and refitted onto J_M ×3), so the gain of the first refit off the box is. Returns the best
/// candidate that passes the acceptance rules (amplitudes `critical` standard errors from 0,
/// a held-out gain of at least `required_gain`), by ΔBIC.
#[allow(clippy::too_many_arguments)]
fn refit_best(
    search: &Search<'_>,
    step: usize,
    profiled: Vec<(EffectKind, Screened)>,
    (critical, required_gain): (f64, f64),
    current: &Fit,
    current_heldout: &Evaluation,
    candidates: &mut Vec<CandidateScore>,
    progress: &dyn Fn(String),
) -> Option<Scored> {
    let options = search.options;
    let heldout_of = |model: &_, substeps| search.heldout(model, substeps);
    let mut best: Option<Scored> = None;
    let mut reference_gain: Option<f64> = None;
    for (rank, (kind, screened)) in profiled.into_iter().enumerate() {
        let name = kind.name();
        if rank >= options.refits_per_step
            || reference_gain
                .is_some_and(|g| screened.profile_gain < options.refit_gain_fraction * g)
        {
            candidates.push(candidates::unrefitted(kind, step, &screened, rank));
            continue;
        }
        progress(format!(
            "step {step}: refitting {name} from {:?}",
            kind.parameters_in(&screened.model)
        ));
        let screened_gain = screened.profile_gain;
        let scored = candidates::score(
            kind,
            step,
            &screened,
            current,
            current_heldout,
            search.fit_log,
            &search.fit_options,
            &heldout_of,
            search.nominal,
            options,
            critical,
            required_gain,
        );
        if reference_gain.is_none()
            && scored
                .as_ref()
                .is_ok_and(|s| candidates::pinned(&s.fit.model, search.nominal).is_empty())
        {
            reference_gain = Some(screened_gain);
        }
        match scored {
            Ok(scored) => {
                let z = super::report::amplitude(kind, &scored.fit)
                    .map_or(f64::NAN, |(size, error)| size / error);
                progress(format!(
                    "step {step}: {name}: ΔBIC {:.1}, held-out gain {:.1} %, amplitude {z:.2} \
                     standard errors{}",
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
    best
}
