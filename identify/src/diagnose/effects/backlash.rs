//! Backlash: a dead zone of ±β in the spring's deflection (smoothed at its edges).

use sinew_actuators::effects::Backlash;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`Backlash`] in the library; shape grid: half-widths β.
pub(crate) struct BacklashEffect;

impl Effect for BacklashEffect {
    const NAME: &'static str = "backlash";
    const ENTERS: Balance = Balance::Spring;
    const PARTNERS: &'static [P] = &[P::Stiffness];
    const AMPLITUDES: &'static [&'static str] = &["half_width"];
    const SHAPES: &'static [P] = &[P::BacklashHalfWidth];

    fn is_on(effects: &Effects) -> bool {
        effects.backlash.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.backlash = None;
    }

    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let smoothing = options.backlash_smoothing;
        options
            .backlash_widths
            .iter()
            .map(|&half_width| {
                let make = move || Backlash {
                    half_width,
                    smoothing,
                };
                Trial::new(
                    format!("β = {half_width:.1e} rad"),
                    with(base, &|e| e.backlash = Some(make()))
                        .into_iter()
                        .collect(),
                    Box::new(move |_| with(base, &|e| e.backlash = Some(make()))),
                )
            })
            .collect()
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model
            .effects
            .backlash
            .and_then(|b| (b.half_width > 0.05).then(|| "backlash wider than 3°".to_string()))
    }

    fn structure(effects: &Effects, put: &mut dyn FnMut(&'static str, f64)) {
        if let Some(b) = &effects.backlash {
            put("smoothing", b.smoothing);
        }
    }

    fn revealing(_model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        Revealing {
            signal: "δ = θm/R − q (rad)",
            residual: "load torque residual (N·m)",
            x: RevealingSignal::Deflection,
            y: RevealingResidual::Load,
        }
    }
}
