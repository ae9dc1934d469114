//! Asymmetric stiffness: the spring stiffer on one side of zero deflection, (k ± Δ/2)·δ.

use sinew_actuators::effects::AsymmetricStiffness;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`AsymmetricStiffness`] in the library (no shape grid).
pub(crate) struct AsymmetricStiffnessEffect;

impl Effect for AsymmetricStiffnessEffect {
    const NAME: &'static str = "asymmetric_stiffness";
    const ENTERS: Balance = Balance::Spring;
    const PARTNERS: &'static [P] = &[P::Stiffness];
    const AMPLITUDES: &'static [&'static str] = &["stiffness_difference"];

    fn is_on(effects: &Effects) -> bool {
        effects.asymmetric_stiffness.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.asymmetric_stiffness = None;
    }

    fn trials(model: &ScrewCableSea, _options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let k = model.parameters.stiffness;
        let unit = 0.1 * k;
        let make = move |stiffness_difference: f64| AsymmetricStiffness {
            stiffness_difference,
        };
        vec![Trial::new(
            String::new(),
            with(base, &|e| e.asymmetric_stiffness = Some(make(unit)))
                .into_iter()
                .collect(),
            Box::new(move |s| {
                // Bounded: |Δ| < 2k keeps both sides of the spring stiff.
                let value = (s[0] * unit).clamp(-1.5 * k, 1.5 * k);
                with(base, &|e| e.asymmetric_stiffness = Some(make(value)))
            }),
        )]
    }

    fn out_of_range(_model: &ScrewCableSea) -> Option<String> {
        None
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
