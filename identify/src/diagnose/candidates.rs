//! Scoring one candidate effect: start values profiled by output error, the refit of the
//! whole model plus the effect, and the acceptance rules (docs/reference.md §5: ΔBIC with effective N,
//! held-out improvement, plausibility).

use std::collections::BTreeMap;

use sinew_actuators::ScrewCableSea;

use sinew_actuators::ScrewCableParameter;

use crate::fit::{
    default_free_parameters, evaluate, finish_best, fit_on_windows, stable_substeps_for_log,
    start_on_windows, Bounds, Evaluation, Fit, FitOptions, Signals,
};
use crate::log::BenchLog;
use crate::windows::{WindowSet, Windows};

use super::effects::EffectKind;
use super::options::{DiagnoseOptions, BOUND_FACTOR};
use super::report::{self, CandidateScore};
use super::screening::Screened;
use super::trial::Trial;

/// `with_effect` moved back to the nested point: eq. (1) parameters as in `current`, the
/// effect's amplitudes at 1 % (shape parameters and phases kept).
fn nested(kind: EffectKind, with_effect: &ScrewCableSea, current: &ScrewCableSea) -> ScrewCableSea {
    let mut model = *with_effect;
    for p in with_effect.available_parameters() {
        let Some(value) = with_effect.parameter(p) else {
            continue;
        };
        let target = match p.effect() {
            None => current.parameter(p),
            Some(effect)
                if effect == kind.name()
                    && !kind.is_shape(p)
                    && p != ScrewCableParameter::CoggingPhase =>
            {
                Some(0.01 * value)
            }
            Some(_) => None,
        };
        if let Some(target) = target {
            // A value the model refuses leaves the profiled one: still a valid start.
            let _ = model.set_parameter(p, target);
        }
    }
    model
}

/// A scored candidate fit.
pub(crate) struct Scored {
    pub(crate) kind: EffectKind,
    pub(crate) fit: Fit,
    pub(crate) heldout: Evaluation,
    /// The current model's held-out errors on the candidate's integration grid.
    pub(crate) heldout_before: Evaluation,
    pub(crate) score: CandidateScore,
}

/// A candidate whose start needs more than this many times the nominal RK4 steps per sample
/// is rejected without a refit.
const MAX_SUBSTEP_RATIO: usize = 8;

/// Bounds around the nominal model (the nominal fit has the same, so every start is inside
/// them and each refit only lowers the cost).
pub(super) fn bounds(nominal: &ScrewCableSea) -> Bounds {
    Bounds {
        reference: *nominal,
        factor: BOUND_FACTOR,
    }
}

/// The eq. (1) parameters of `model` pressed against the box every fit keeps around `nominal`
/// (within 2 % of ×[`BOUND_FACTOR`] either way). A nominal fit that ends on its box has
/// absorbed something the model lacks along a degenerate direction (the independent bench's
/// Stribeck bump taken up by J_M ×3 and d_M ÷3), and a candidate refitted from it tends to
/// stay in that basin.
pub(super) fn pinned(model: &ScrewCableSea, nominal: &ScrewCableSea) -> Vec<ScrewCableParameter> {
    let limit = 0.98 * BOUND_FACTOR;
    ScrewCableParameter::ALL
        .into_iter()
        .filter(|p| p.effect().is_none())
        .filter(|&p| match (model.parameter(p), nominal.parameter(p)) {
            (Some(now), Some(reference)) if reference > 0.0 && now > 0.0 => {
                !(1.0 / limit..=limit).contains(&(now / reference))
            }
            _ => false,
        })
        .collect()
}

/// `model` with each of `pinned` back at its value in `nominal`, the centre of its box.
fn unpinned(
    model: &ScrewCableSea,
    nominal: &ScrewCableSea,
    pinned: &[ScrewCableParameter],
) -> ScrewCableSea {
    let mut out = *model;
    for &p in pinned {
        if let Some(value) = nominal.parameter(p) {
            // The nominal model's own value: always valid.
            let _ = out.set_parameter(p, value);
        }
    }
    out
}

/// The cost on the profile `windows` of `model` with only `partners` refitted by the same
/// short fit as a profile: the baseline a profile's gain is measured from, so that an effect
/// is not credited with what refitting its partners on a subset of windows alone gains.
pub(super) fn partner_baseline(
    partners: &[ScrewCableParameter],
    model: &ScrewCableSea,
    log: &BenchLog,
    windows: &Windows,
    fit_options: &FitOptions,
    iterations: usize,
    nominal: &ScrewCableSea,
) -> Option<f64> {
    if partners.is_empty() {
        return None;
    }
    let options = FitOptions {
        max_iterations: iterations,
        ..*fit_options
    };
    fit_on_windows(
        model,
        log,
        windows,
        partners,
        &options,
        Some(&bounds(nominal)),
    )
    .ok()
    .map(|f| f.report.training.weighted_rss)
}

/// Picks an effect's shape and start values by profiling (docs/reference.md §5, "grid plus refit"):
/// each of the best shapes of the equation-error screening (those within half of the best
/// one's explained fraction, at least the effect's `PROFILED_SHAPES`), started at a small
/// amplitude in the regression's direction, gets a short fit of its amplitudes and its
/// [partners](super::effects::Effect::PARTNERS) on a few training windows; the shape with
/// the lowest cost after the first of the fit's two passes is finished and wins.
pub(super) fn profile(
    kind: EffectKind,
    trials: Vec<Trial>,
    log: &BenchLog,
    windows: &Windows,
    fit_options: &FitOptions,
    iterations: usize,
    nominal: &ScrewCableSea,
) -> Option<Screened> {
    let name = kind.name();
    // Every shape the screening does not separate from its best one (within half of its
    // explained fraction), and at least the effect's usual few: when no shape explains much,
    // the equation-error ranking is noise (on the independent cogging log of seed 106 the
    // best of 29 cycle counts explains 5.1 %, the true 12 cycles 2.7 %, ranked 9th, and its
    // profile gains 43.8 % against the leader's 7.4 %; on the backlash log of seed 109 the
    // widths explain 11–12 % each, the profiled ones (β = 5e-4 rad best) gained 8.7 %, and
    // β = 2e-4 rad, unprofiled, gains 41.5 %).
    let best_explained = trials.first().map_or(0.0, |t| t.explained);
    let keep = trials
        .iter()
        .take_while(|t| t.explained >= 0.5 * best_explained)
        .count()
        .max(kind.profiled_shapes());
    let options = FitOptions {
        max_iterations: iterations,
        ..*fit_options
    };
    let mut started = Vec::new();
    for trial in trials.into_iter().take(keep) {
        let norm = trial.coefficients.iter().map(|c| c * c).sum::<f64>().sqrt();
        // A third of the unit amplitude along the regression's direction: its size is not
        // trusted (smoothed accelerations are biased near the load mode), its sign is a hint.
        let coefficients: Vec<f64> = trial
            .coefficients
            .iter()
            .map(|c| 0.3 * if norm > 0.0 { c / norm } else { 1.0 })
            .collect();
        let Some(start) = (trial.build)(&coefficients) else {
            continue;
        };
        let mut free: Vec<_> = start
            .available_parameters()
            .into_iter()
            .filter(|p| p.effect() == Some(name) && !kind.is_shape(*p))
            .collect();
        free.extend_from_slice(kind.partners());
        let Ok(first_pass) = start_on_windows(
            &start,
            log,
            windows,
            &free,
            &options,
            Some(&bounds(nominal)),
        ) else {
            continue;
        };
        started.push((trial, start, free, first_pass));
    }
    // Only the shape whose first pass ends lowest gets the second (the next if that fails):
    // as in `finish_best`, and here for a few dozen shapes of a flat screening.
    started.sort_by(|a, b| a.3.first_pass_rss().total_cmp(&b.3.first_pass_rss()));
    for (trial, start, free, first_pass) in started {
        let Ok(profiled) = first_pass.finish() else {
            continue;
        };
        let cost = profiled.report.training.weighted_rss;
        // A short fit that switches the effect off drives its logarithmic amplitudes towards
        // −∞ (1e-54 N·m seen); below 1e-6 of the start they restart there, so that the refit
        // can still grow them (a zero start cannot be fitted as a logarithm).
        let mut model = profiled.model;
        for &p in free
            .iter()
            .filter(|p| p.effect() == Some(name) && !p.is_signed())
        {
            if let (Some(initial), Some(value)) = (start.parameter(p), model.parameter(p)) {
                if initial > 0.0 && value < 1e-6 * initial {
                    // In range by construction: a positive value below the start's.
                    let _ = model.set_parameter(p, 1e-6 * initial);
                }
            }
        }
        return Some(Screened {
            model,
            explained: trial.explained,
            shape: trial.shape.clone(),
            profile_cost: cost,
            profile_gain: 0.0,
        });
    }
    None
}

/// The score of a candidate whose profile ranked `rank` (0: best) at `step`, below the
/// refitted ones: reported with its screening and profile, not refitted.
pub(super) fn unrefitted(
    kind: EffectKind,
    step: usize,
    screened: &Screened,
    rank: usize,
) -> CandidateScore {
    CandidateScore {
        step,
        name: kind.name(),
        shape: screened.shape.clone(),
        screening_explained: screened.explained,
        profile_gain: screened.profile_gain,
        criterion_gain: f64::NEG_INFINITY,
        heldout_improvement: 0.0,
        parameters: kind.parameters_in(&screened.model),
        rejection: Some(format!(
            "not refitted: its profile ranked {} (gain {:.1} %)",
            rank + 1,
            100.0 * screened.profile_gain
        )),
        accepted: false,
    }
}

/// The held-out gain (–) a candidate must bring over a model with held-out errors `heldout`
/// and noise floor `floor` (rad), signals weighted by `weights` (rad) as in every fit:
/// `options.heldout_improvement`, or a quarter of the gain that would take the model down to
/// its floor when that is smaller. No model can gain more than its excess over its floor (a
/// signal already below its floor gains nothing), so a fixed 5 % rejects every effect whose
/// missing part is smaller than that: on the independent bench's hardening-spring log the
/// nominal model is 4 % above its q floor, 1.4 % above in the weighted total, and the refit
/// that recovers k₃ within 5 % gains 0.4 % held out. Part of a small excess is the floor
/// estimate's own scatter (a few noise realisations), so a real effect removes only part
/// of it; a shape fitted to noise makes the held-out error worse, not better (−0.9 % and
/// −1.1 % for the best candidates on the null log), and the amplitude's significance test
/// bounds it too.
pub(super) fn required_heldout_gain(
    heldout: &Evaluation,
    floor: &Signals,
    weights: Signals,
    options: &DiagnoseOptions,
) -> f64 {
    let weighted =
        |theta_m: f64, q: f64| (theta_m / weights.theta_m).powi(2) + (q / weights.q).powi(2);
    let (rmse, floor) = (heldout.rmse, floor);
    let now = weighted(rmse.theta_m, rmse.q);
    let at_floor = weighted(rmse.theta_m.min(floor.theta_m), rmse.q.min(floor.q));
    let available = if now > 0.0 {
        1.0 - (at_floor / now).sqrt()
    } else {
        0.0
    };
    options.heldout_improvement.min(0.25 * available)
}

/// Refits `screened` (the current model plus one effect) and scores it against `current`.
#[allow(clippy::too_many_arguments)]
pub(super) fn score(
    kind: EffectKind,
    step: usize,
    screened: &Screened,
    current: &Fit,
    current_heldout: &Evaluation,
    fit_log: &BenchLog,
    fit_options: &FitOptions,
    heldout_of: &dyn Fn(&ScrewCableSea, usize) -> Option<Evaluation>,
    nominal: &ScrewCableSea,
    options: &DiagnoseOptions,
    critical: f64,
    required_gain: f64,
) -> Result<Scored, Box<CandidateScore>> {
    let mut score = CandidateScore {
        step,
        name: kind.name(),
        shape: screened.shape.clone(),
        screening_explained: screened.explained,
        profile_gain: screened.profile_gain,
        criterion_gain: f64::NEG_INFINITY,
        heldout_improvement: 0.0,
        parameters: BTreeMap::new(),
        rejection: None,
        accepted: false,
    };
    let free = default_free_parameters(&screened.model);
    // An effect that needs a far finer integration grid than the nominal model has left the
    // log's range (e.g. a cubic stiffness that dwarfs k at the log's deflections).
    let needed = stable_substeps_for_log(&screened.model, fit_log, fit_options.substeps);
    if needed > MAX_SUBSTEP_RATIO * fit_options.substeps {
        score.rejection = Some(format!(
            "needs {needed} RK4 steps per sample (nominal {}): far outside the log's range",
            fit_options.substeps
        ));
        return Err(Box::new(score));
    }
    let windows = Windows::from_options(fit_log, fit_options);
    // The profile saw a few windows; on all of them its start may be worse than the current
    // model (a shape that fits those windows and diverges on others). Then the refit also
    // starts from the nested point — the current model plus the effect at 1 % of the
    // profiled amplitude, so that it ends no worse than the model it would extend — and the
    // better of the two fits is kept: a worse start is not a worse basin (a Stribeck bump on
    // top of a nominal fit whose J_M had absorbed it starts far worse than the nominal model
    // and converges to the truth; from the nested point the same refit stalls at J_M ×1.7).
    let rss = |model: &ScrewCableSea| {
        let substeps = stable_substeps_for_log(model, fit_log, fit_options.substeps);
        evaluate(
            model,
            fit_log,
            &windows,
            WindowSet::Training,
            fit_options.weights.unwrap_or(current.report.signal_weights),
            substeps,
        )
        .map_or(f64::INFINITY, |e| e.weighted_rss)
    };
    let refit = |start: &ScrewCableSea| {
        start_on_windows(
            start,
            fit_log,
            &windows,
            &free,
            fit_options,
            Some(&bounds(nominal)),
        )
    };
    let mut others = Vec::new();
    if rss(&screened.model) > rss(&current.model) {
        others.push(refit(&nested(kind, &screened.model, &current.model)));
    }
    // When the current model presses on its box, a third start: the profiled effect with
    // those parameters back at their nominal values, so that the effect can take up what
    // the degenerate direction had absorbed.
    let pinned = pinned(&current.model, nominal);
    if !pinned.is_empty() {
        others.push(refit(&unpinned(&screened.model, nominal, &pinned)));
    }
    let candidate = match finish_best(refit(&screened.model), others) {
        Ok(f) => f,
        Err(e) => {
            score.rejection = Some(format!("refit failed: {e}"));
            return Err(Box::new(score));
        }
    };
    let substeps = candidate.report.substeps;
    let Some(heldout) = heldout_of(&candidate.model, substeps) else {
        score.rejection = Some("diverges on the held-out windows".into());
        return Err(Box::new(score));
    };
    // Both models on the same integration grid: a finer one for the candidate (a stiff
    // effect) would otherwise count its smaller integration error as evidence. And the
    // current model at its best: a model fitted on a coarse grid can be worse on a finer one
    // (a stick–slip step's impulse depends on the step; its parameters absorbed that), which
    // would count as evidence for any effect that only needs the finer grid. The candidate
    // is compared with the better of the current model's two evaluations.
    let native = (current.report.training.weighted_rss, *current_heldout);
    let (current_training, current_heldout) = if substeps == current.report.substeps {
        (current.report.training.weighted_rss, *current_heldout)
    } else {
        let weights = fit_options.weights.unwrap_or(current.report.signal_weights);
        match (
            evaluate(
                &current.model,
                fit_log,
                &windows,
                WindowSet::Training,
                weights,
                substeps,
            ),
            heldout_of(&current.model, substeps),
        ) {
            (Some(t), Some(h)) => (t.weighted_rss, h),
            _ => native,
        }
    };
    let current_training = current_training.min(native.0);
    let current_heldout = if native.1.weighted_rss < current_heldout.weighted_rss {
        native.1
    } else {
        current_heldout
    };
    // ΔBIC with the effective N of the candidate's residuals (docs/reference.md §5 caveat).
    let n = 2.0 * candidate.report.training.samples as f64;
    let rho = candidate.report.residual_autocorrelation.clamp(0.0, 0.999);
    let n_eff = (n * (1.0 - rho) / (1.0 + rho)).max(2.0);
    let extra = candidate.report.parameter_count as f64 - current.report.parameter_count as f64;
    score.criterion_gain = n_eff * (current_training / candidate.report.training.weighted_rss).ln()
        - extra * n_eff.ln();
    score.heldout_improvement =
        1.0 - (heldout.weighted_rss / current_heldout.weighted_rss.max(f64::MIN_POSITIVE)).sqrt();
    score.parameters = kind.parameters_in(&candidate.model);
    let strong = score.criterion_gain > options.bic_threshold;
    score.rejection = if !strong {
        Some(format!(
            "ΔBIC {:.1} ≤ {}",
            score.criterion_gain, options.bic_threshold
        ))
    } else if score.heldout_improvement < required_gain {
        Some(format!(
            "held-out gain {:.1} % < {:.1} %",
            100.0 * score.heldout_improvement,
            100.0 * required_gain
        ))
    } else {
        report::implausible(kind, &candidate, nominal, critical)
    };
    Ok(Scored {
        kind,
        fit: candidate,
        heldout,
        heldout_before: current_heldout,
        score,
    })
}
