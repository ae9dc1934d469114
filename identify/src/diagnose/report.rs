//! The diagnosis report (`report.json`) and the plausibility rules of an added effect.

use std::collections::BTreeMap;

use serde::Serialize;
use sinew_actuators::{ScrewCableParameter, ScrewCableSea};

use crate::fit::{Evaluation, Fit, Signals};
use crate::sensors::SensorModel;

use super::effects::{Balance, EffectKind};
use super::localisation::Localisation;
use super::options::{DiagnoseOptions, BOUND_FACTOR};

/// The workflow's conclusion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Effects were added and the final model's held-out error sits at the noise floor.
    EffectsFound,
    /// The nominal model's held-out error already sits at the noise floor.
    NoMissingEffect,
    /// The held-out error stays above the noise floor and no (further) candidate pays: a
    /// structured residual the library does not explain (any effects listed explain part).
    Unexplained,
}

/// The evidence for an added effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffectEvidence {
    /// The penalised criterion: `delta_bic_effective_n`.
    pub criterion: &'static str,
    /// ΔBIC = N_eff·ln(RSS₀/RSS₁) − Δp·ln N_eff on the training windows (–).
    pub criterion_gain: f64,
    /// Held-out RMSE before adding the effect (rad).
    pub heldout_rmse_before: Signals,
    /// Held-out RMSE after (rad).
    pub heldout_rmse_after: Signals,
    /// 1 − √(weighted held-out RSS after / before) (–).
    pub heldout_improvement: f64,
    /// Standard error / |value| of the effect's fitted parameters (–).
    pub relative_standard_errors: BTreeMap<String, f64>,
    /// The shape chosen by the screening grid.
    pub shape: String,
    /// Share of the equation-error residual the effect explained in the screening (–).
    pub screening_explained: f64,
}

/// An effect added to the model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FoundEffect {
    /// Its name ([`Effects::NAMES`](sinew_actuators::Effects::NAMES)).
    pub name: &'static str,
    /// The balance of eq. (1) it enters.
    pub enters: Balance,
    /// Its parameters after the final refit of the step (SI units of the effect's fields).
    pub parameters: BTreeMap<String, f64>,
    /// Why it was accepted.
    pub evidence: EffectEvidence,
}

/// One candidate scored at one step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CandidateScore {
    /// The greedy step (1: the first effect).
    pub step: usize,
    /// The effect.
    pub name: &'static str,
    /// The shape chosen by the screening grid.
    pub shape: String,
    /// Share of the equation-error residual it explained in the screening (–).
    pub screening_explained: f64,
    /// Share of the output error on the profile windows its profile fit removed beyond what
    /// refitting its partner parameters alone removes (–): the rank that decides which
    /// candidates are refitted.
    pub profile_gain: f64,
    /// ΔBIC (effective N) of its refit (–).
    pub criterion_gain: f64,
    /// Held-out improvement (–).
    pub heldout_improvement: f64,
    /// Its refitted parameters.
    pub parameters: BTreeMap<String, f64>,
    /// Why it was not acceptable (`None`: it passed every rule).
    pub rejection: Option<String>,
    /// True for the candidate added at this step.
    pub accepted: bool,
}

/// The diagnosis, as written to `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// `screw-cable`.
    pub model: &'static str,
    /// The conclusion.
    pub verdict: Verdict,
    /// The effects in the order added.
    pub effects: Vec<FoundEffect>,
    /// Held-out RMSE of the nominal fit (rad).
    pub rmse_before: Signals,
    /// Held-out RMSE of the final model (rad).
    pub rmse_after: Signals,
    /// The final model's noise floor: its RMSE on a synthetic log simulated from itself with
    /// these inputs and sensors (rad) — what `rmse_after` is judged against.
    pub noise_floor: Signals,
    /// The nominal fit's noise floor (rad), the same for `rmse_before`. A model with dry
    /// friction or a gap has a higher floor than eq. (1): its output error is more sensitive
    /// to each window's estimated initial velocities.
    pub nominal_noise_floor: Signals,
    /// The nominal model's fitted parameters.
    pub nominal_parameters: BTreeMap<String, f64>,
    /// The final model's parameters.
    pub final_parameters: BTreeMap<String, f64>,
    /// Every candidate scored, step by step.
    pub candidates: Vec<CandidateScore>,
    /// Effects added and later removed because they no longer paid once another effect was
    /// in the model (backward check of the stepwise selection).
    pub removed: Vec<&'static str>,
    /// Where the nominal model and the log disagree.
    pub localisation: Localisation,
    /// The dry-friction law of every model of the run (`smooth`: the tanh of the model's sign
    /// sharpness; `stick_slip`), the one whose nominal fit explained the log best.
    pub friction_law: &'static str,
    /// Training weighted RSS of the nominal fit under each friction law tried (–, the same
    /// weights), the choice's evidence.
    pub friction_law_costs: BTreeMap<String, f64>,
    /// The sensors the noise floors were computed with.
    pub sensors: SensorModel,
    /// Which of them were estimated from the log (`motor_encoder_counts`,
    /// `joint_encoder_counts`, `current_noise`); the others were given.
    pub sensors_estimated: Vec<&'static str>,
    /// Wall-clock time of each step of the run (s), in order.
    pub timings: Vec<StepTiming>,
    /// Samples the fits used.
    pub fit_samples: usize,
    /// Samples of the log.
    pub log_samples: usize,
    /// The options used.
    pub options: DiagnoseOptions,
}

/// How long one step of the workflow took.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepTiming {
    /// The step.
    pub step: String,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The record of an accepted candidate.
pub(crate) fn found_effect(
    kind: EffectKind,
    score: &CandidateScore,
    fit: &Fit,
    before: &Evaluation,
    after: &Evaluation,
) -> FoundEffect {
    FoundEffect {
        name: score.name,
        enters: kind.enters(),
        parameters: score.parameters.clone(),
        evidence: EffectEvidence {
            criterion: "delta_bic_effective_n",
            criterion_gain: score.criterion_gain,
            heldout_rmse_before: before.rmse,
            heldout_rmse_after: after.rmse,
            heldout_improvement: score.heldout_improvement,
            relative_standard_errors: fit
                .report
                .parameters
                .iter()
                .filter(|p| p.free && p.name.starts_with(score.name))
                .map(|p| (p.name.to_string(), p.relative_standard_error))
                .collect(),
            shape: score.shape.clone(),
            screening_explained: score.screening_explained,
        },
    }
}

/// Why the refitted effect is not physically plausible or not significant (`None`: fine): its
/// amplitude must exceed `critical` (–) standard errors (the step's family-wise Wald test,
/// [`critical_value`](super::significance::critical_value)), and its size must be within
/// physical bounds (docs/reference.md §4's typical sizes, widened).
///
/// The eq. (1) parameters must also stay within a factor 3 of the nominal model's (the user's
/// values, not the nominal fit's, which may have absorbed the effect): a refit that moves them
/// further compensates the effect by a degenerate direction (e.g. the whole motor
/// equation scaled up, which makes θm a position source), not by physics.
pub(crate) fn implausible(
    kind: EffectKind,
    fit: &Fit,
    nominal: &ScrewCableSea,
    critical: f64,
) -> Option<String> {
    let model = &fit.model;
    for p in ScrewCableParameter::ALL
        .into_iter()
        .filter(|p| p.effect().is_none())
    {
        if let (Some(now), Some(before)) = (model.parameter(p), nominal.parameter(p)) {
            let ratio = (now / before).abs();
            // Refits are bounded at ×BOUND_FACTOR of the current model: one pinned near the
            // bound (or beyond it from the nominal) left the plausible range.
            let limit = 0.98 * BOUND_FACTOR;
            if before != 0.0 && !(1.0 / limit..=limit).contains(&ratio) {
                return Some(format!(
                    "`{p}` moved ×{ratio:.2} from the nominal model (degenerate refit)"
                ));
            }
        }
    }
    let undetermined = || -> Option<String> {
        let (size, error) = amplitude(kind, fit)?;
        // Written so that a NaN standard error rejects.
        let significant = size > critical * error;
        (!significant).then(|| {
            format!(
                "amplitude {size:.3e} not significant: {:.2} standard errors ({error:.3e}), \
                 {critical:.2} needed",
                size / error
            )
        })
    };
    kind.out_of_range(model).or_else(undetermined)
}

/// The size of the refitted effect's amplitude parameters (the norm of their values; shape
/// parameters such as v_s may be loosely determined and are left out) and its standard error
/// (the largest of theirs), in their units; `None` when no amplitude was fitted.
pub(crate) fn amplitude(kind: EffectKind, fit: &Fit) -> Option<(f64, f64)> {
    let name = kind.name();
    let found: Vec<_> = fit
        .report
        .parameters
        .iter()
        .filter(|e| e.free && e.name.starts_with(name))
        .filter(|e| kind.amplitudes().iter().any(|f| e.name.ends_with(f)))
        .collect();
    if found.is_empty() {
        return None;
    }
    let size = found.iter().map(|e| e.value * e.value).sum::<f64>().sqrt();
    let error = found
        .iter()
        .map(|e| e.standard_error)
        .fold(0.0f64, f64::max);
    Some((size, error))
}
