//! Hardening spring: a cubic term in the spring, kδ + k₃δ³.

use sinew_actuators::effects::HardeningSpring;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`HardeningSpring`] in the library (no shape grid).
pub(crate) struct HardeningSpringEffect;

impl Effect for HardeningSpringEffect {
    const NAME: &'static str = "hardening_spring";
    const ENTERS: Balance = Balance::Spring;
    const PARTNERS: &'static [P] = &[P::Stiffness];
    const AMPLITUDES: &'static [&'static str] = &["cubic_stiffness"];

    fn is_on(effects: &Effects) -> bool {
        effects.hardening_spring.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.hardening_spring = None;
    }

    fn trials(model: &ScrewCableSea, _options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        // k₃ such that k₃δ³ = 10 % of kδ at δ = 0.01 rad (N·m/rad³).
        let unit = 0.1 * model.parameters.stiffness / 1e-4;
        let make = move |cubic_stiffness: f64| HardeningSpring { cubic_stiffness };
        vec![Trial::new(
            String::new(),
            with(base, &|e| e.hardening_spring = Some(make(unit)))
                .into_iter()
                .collect(),
            Box::new(move |s| {
                with(base, &|e| {
                    e.hardening_spring = Some(make((s[0] * unit).max(1e-3 * unit)))
                })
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
