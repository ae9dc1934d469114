//! Scoring one candidate effect: start values profiled by output error, the refit of the
//! whole model plus the effect, and the acceptance rules (REFERENCE §5: ΔBIC with effective N,
//! held-out improvement, plausibility).

use std::collections::BTreeMap;

use sinew_actuators::ScrewCableSea;

use crate::fit::{
    default_free_parameters, evaluate, fit, stable_substeps, Evaluation, Fit, FitOptions, Signals,
};
use crate::log::BenchLog;
use crate::windows::{WindowSet, Windows};

use super::report::{self, CandidateScore};
use super::{screening, DiagnoseOptions, Scored};

/// Picks an effect's start values by output error on a few windows: the best shapes of the
/// equation-error screening, each at a few amplitudes along the regression's direction.
pub(super) fn profile(
    name: &str,
    trials: Vec<screening::Trial>,
    log: &BenchLog,
    windows: &Windows,
    weights: Signals,
    options: &DiagnoseOptions,
) -> Option<screening::Screened> {
    let shaped_only = matches!(name, "backlash" | "current_lag");
    let keep = match name {
        "position_dependent_friction" | "cogging_torque" => 2,
        "stribeck_friction" => 3,
        _ => usize::MAX,
    };
    // Both signs: the regression's direction is a hint (biased accelerations), not a fact.
    let amplitudes: &[f64] = if shaped_only {
        &[1.0]
    } else {
        &[0.03, 0.1, 0.3, 1.0, 3.0, -0.03, -0.1, -0.3, -1.0, -3.0]
    };
    let mut best: Option<(f64, screening::Screened)> = None;
    for trial in trials.into_iter().take(keep) {
        let norm = trial.coefficients.iter().map(|c| c * c).sum::<f64>().sqrt();
        for &amplitude in amplitudes {
            let coefficients: Vec<f64> = trial
                .coefficients
                .iter()
                .map(|c| amplitude * if norm > 0.0 { c / norm } else { 1.0 })
                .collect();
            let Some(model) = (trial.build)(&coefficients) else {
                continue;
            };
            let substeps = stable_substeps(&model, log.sample_period(), options.fit.substeps);
            let Some(e) = evaluate(&model, log, windows, WindowSet::All, weights, substeps) else {
                continue;
            };
            if best.as_ref().is_none_or(|(rss, _)| e.weighted_rss < *rss) {
                best = Some((
                    e.weighted_rss,
                    screening::Screened {
                        model,
                        explained: trial.explained,
                        shape: trial.shape.clone(),
                    },
                ));
            }
        }
    }
    best.map(|(_, s)| s)
}

/// Refits `screened` (the current model plus one effect) and scores it against `current`.
#[allow(clippy::too_many_arguments)]
pub(super) fn score(
    name: &'static str,
    step: usize,
    screened: &screening::Screened,
    current: &Fit,
    current_heldout: &Evaluation,
    fit_log: &BenchLog,
    fit_options: &FitOptions,
    heldout_of: &dyn Fn(&ScrewCableSea, usize) -> Option<Evaluation>,
    nominal: &ScrewCableSea,
    options: &DiagnoseOptions,
) -> Result<Scored, Box<CandidateScore>> {
    let mut score = CandidateScore {
        step,
        name,
        shape: screened.shape.clone(),
        screening_explained: screened.explained,
        criterion_gain: f64::NEG_INFINITY,
        heldout_improvement: 0.0,
        parameters: BTreeMap::new(),
        rejection: None,
        accepted: false,
    };
    let free = default_free_parameters(&screened.model);
    let candidate = match fit(&screened.model, fit_log, &free, fit_options) {
        Ok(f) => f,
        Err(e) => {
            score.rejection = Some(format!("refit failed: {e}"));
            return Err(Box::new(score));
        }
    };
    let Some(heldout) = heldout_of(&candidate.model, candidate.report.substeps) else {
        score.rejection = Some("diverges on the held-out windows".into());
        return Err(Box::new(score));
    };
    // ΔBIC with the effective N of the candidate's residuals (REFERENCE §5 caveat).
    let n = 2.0 * candidate.report.training.samples as f64;
    let rho = candidate.report.residual_autocorrelation.clamp(0.0, 0.999);
    let n_eff = (n * (1.0 - rho) / (1.0 + rho)).max(2.0);
    let extra = candidate.report.parameter_count as f64 - current.report.parameter_count as f64;
    score.criterion_gain = n_eff
        * (current.report.training.weighted_rss / candidate.report.training.weighted_rss).ln()
        - extra * n_eff.ln();
    score.heldout_improvement =
        1.0 - (heldout.weighted_rss / current_heldout.weighted_rss.max(f64::MIN_POSITIVE)).sqrt();
    score.parameters = report::effect_parameters(name, &candidate.model);
    let strong = score.criterion_gain > options.bic_threshold;
    score.rejection = if !strong {
        Some(format!(
            "ΔBIC {:.1} ≤ {}",
            score.criterion_gain, options.bic_threshold
        ))
    } else if score.heldout_improvement < options.heldout_improvement {
        Some(format!(
            "held-out gain {:.1} % < {:.1} %",
            100.0 * score.heldout_improvement,
            100.0 * options.heldout_improvement
        ))
    } else {
        report::implausible(name, &candidate, nominal)
    };
    Ok(Scored {
        fit: candidate,
        heldout,
        score,
    })
}
