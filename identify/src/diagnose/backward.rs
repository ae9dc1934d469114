//! The backward check of the stepwise selection: whether an effect added earlier still pays
//! given the ones added after it, and the removal of those that no longer do.

use sinew_actuators::ScrewCableSea;

use super::candidates;
use super::effects::EffectKind;
use super::report::FoundEffect;
use super::search::Search;
use crate::fit::{default_free_parameters, fit_on_windows, Evaluation, Fit, FitOptions};
use crate::log::BenchLog;
use crate::windows::Windows;

/// Whether effect `kind` of `current` still pays given its other effects: the model without
/// it refitted, and the ΔBIC and held-out gain of `current` over that (on the same RK4 grid).
/// None when the reduced model cannot be fitted.
#[allow(clippy::too_many_arguments)]
fn still_pays(
    kind: EffectKind,
    current: &Fit,
    current_heldout: &Evaluation,
    fit_log: &BenchLog,
    fit_options: &FitOptions,
    heldout_of: &dyn Fn(&ScrewCableSea, usize) -> Option<Evaluation>,
    nominal: &ScrewCableSea,
) -> Option<(f64, f64, Fit, Evaluation)> {
    let mut effects = current.model.effects;
    kind.switch_off(&mut effects);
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

/// The backward check after step `step` (stepwise selection): an effect added earlier may
/// have stood in for the one just added; each one, oldest first, that no longer pays given
/// the others (ΔBIC at most the threshold or too little held-out gain) is removed from
/// `effects` and `current` (refitted without it) and its name added to `removed`.
pub(super) fn backward_check(
    search: &Search<'_>,
    step: usize,
    effects: &mut Vec<FoundEffect>,
    removed: &mut Vec<&'static str>,
    current: &mut Fit,
    current_heldout: &mut Evaluation,
    progress: &dyn Fn(String),
) {
    let options = search.options;
    let heldout_of = |model: &_, substeps| search.heldout(model, substeps);
    let mut i = 0;
    while effects.len() >= 2 && i + 1 < effects.len() {
        let name = effects[i].name;
        let Some(kind) = EffectKind::from_name(name) else {
            i += 1;
            continue;
        };
        match still_pays(
            kind,
            current,
            current_heldout,
            search.fit_log,
            &search.fit_options,
            &heldout_of,
            search.nominal,
        ) {
            Some((gain, heldout_gain, without, without_heldout))
                if gain <= options.bic_threshold || heldout_gain < options.heldout_improvement =>
            {
                progress(format!(
                    "step {step}: {name} no longer pays given the others (ΔBIC {gain:.1}, \
                     held-out gain {:.1} %): removed",
                    100.0 * heldout_gain
                ));
                effects.remove(i);
                removed.push(name);
                *current = without;
                *current_heldout = without_heldout;
            }
            _ => i += 1,
        }
    }
}
