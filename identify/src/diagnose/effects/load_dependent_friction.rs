//! Load-dependent friction: the motor's dry-friction budget grows with the transmitted
//! torque, C_f + c₁·|τ_s|/R.

use sinew_actuators::effects::LoadDependentFriction;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`LoadDependentFriction`] in the library (no shape grid).
pub(crate) struct LoadDependentFrictionEffect;

impl Effect for LoadDependentFrictionEffect {
    const NAME: &'static str = "load_dependent_friction";
    const ENTERS: Balance = Balance::MotorFriction;
    const PARTNERS: &'static [P] = &[P::CoulombFriction, P::MotorDamping];
    const AMPLITUDES: &'static [&'static str] = &["coefficient"];

    fn is_on(effects: &Effects) -> bool {
        effects.load_dependent_friction.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.load_dependent_friction = None;
    }

    fn trials(model: &ScrewCableSea, _options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let unit = 0.1;
        let make = move |coefficient: f64| LoadDependentFriction { coefficient };
        vec![Trial::new(
            String::new(),
            with(base, &|e| e.load_dependent_friction = Some(make(unit)))
                .into_iter()
                .collect(),
            Box::new(move |s| {
                with(base, &|e| {
                    e.load_dependent_friction = Some(make((s[0] * unit).clamp(1e-4, 0.9)))
                })
            }),
        )]
    }

    fn out_of_range(_model: &ScrewCableSea) -> Option<String> {
        None
    }

    fn revealing(_model: &ScrewCableSea, nominal: &ScrewCableSea) -> Revealing {
        Revealing {
            signal: "|τ_s| = k·|δ| (N·m)",
            residual: "motor torque residual × sgn(θ̇m) (N·m)",
            x: RevealingSignal::SpringTorque(nominal.parameters.stiffness),
            y: RevealingResidual::MotorAgainstMotion,
        }
    }
}
