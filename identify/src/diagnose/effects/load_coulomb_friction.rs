//! Load Coulomb friction: dry friction at the joint.

use sinew_actuators::effects::LoadCoulombFriction;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use super::sizes::motor_capacity;
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`LoadCoulombFriction`] in the library (no shape grid).
pub(crate) struct LoadCoulombFrictionEffect;

impl Effect for LoadCoulombFrictionEffect {
    const NAME: &'static str = "load_coulomb_friction";
    const ENTERS: Balance = Balance::JointFriction;
    const PARTNERS: &'static [P] = &[P::LoadDamping];
    const AMPLITUDES: &'static [&'static str] = &["coulomb"];

    fn is_on(effects: &Effects) -> bool {
        effects.load_coulomb_friction.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.load_coulomb_friction = None;
    }

    fn trials(model: &ScrewCableSea, _options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        // N·m at the joint.
        let unit = 0.1;
        let make = move |coulomb: f64| LoadCoulombFriction { coulomb };
        vec![Trial::new(
            String::new(),
            with(base, &|e| e.load_coulomb_friction = Some(make(unit)))
                .into_iter()
                .collect(),
            Box::new(move |s| {
                with(base, &|e| {
                    e.load_coulomb_friction = Some(make((s[0] * unit).max(1e-4)))
                })
            }),
        )]
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model.effects.load_coulomb_friction.and_then(|f| {
            (f.coulomb > motor_capacity(model) * model.parameters.reduction.abs())
                .then(|| "joint friction beyond the actuator's torque".to_string())
        })
    }

    fn revealing(_model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        Revealing {
            signal: "q̇ (rad/s)",
            residual: "load torque residual (N·m)",
            x: RevealingSignal::JointVelocity,
            y: RevealingResidual::Load,
        }
    }
}
