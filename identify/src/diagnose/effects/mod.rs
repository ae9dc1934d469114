//! The effect library of the screw-cable workflow, one type per effect implementing
//! [`Effect`]: the balance of eq. (1) it enters, its parameters and the eq. (1) parameters it
//! trades off against, its shape grid (the screening's trials), its plausibility rule and the
//! signal that reveals it. [`EffectKind`] lists the library and dispatches to the types.

mod asymmetric_stiffness;
mod backlash;
mod cogging_torque;
mod current_lag;
mod effect;
mod hardening_spring;
mod load_coulomb_friction;
mod load_dependent_friction;
mod position_dependent_friction;
mod sizes;
mod stribeck_friction;

pub(crate) use asymmetric_stiffness::AsymmetricStiffnessEffect;
pub(crate) use backlash::BacklashEffect;
pub(crate) use cogging_torque::CoggingTorqueEffect;
pub(crate) use current_lag::CurrentLagEffect;
pub(crate) use hardening_spring::HardeningSpringEffect;
pub(crate) use load_coulomb_friction::LoadCoulombFrictionEffect;
pub(crate) use load_dependent_friction::LoadDependentFrictionEffect;
pub(crate) use position_dependent_friction::PositionDependentFrictionEffect;
pub(crate) use stribeck_friction::StribeckFrictionEffect;

use std::collections::BTreeMap;

use sinew_actuators::{Effects, ScrewCableParameter, ScrewCableSea};

pub use effect::Balance;
pub(crate) use effect::{Effect, Revealing, RevealingResidual, RevealingSignal};

use super::options::DiagnoseOptions;
use super::trial::Trial;

/// The effect library.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) enum EffectKind {
    /// [`PositionDependentFrictionEffect`].
    PositionDependentFriction,
    /// [`StribeckFrictionEffect`].
    StribeckFriction,
    /// [`LoadCoulombFrictionEffect`].
    LoadCoulombFriction,
    /// [`LoadDependentFrictionEffect`].
    LoadDependentFriction,
    /// [`CoggingTorqueEffect`].
    CoggingTorque,
    /// [`AsymmetricStiffnessEffect`].
    AsymmetricStiffness,
    /// [`HardeningSpringEffect`].
    HardeningSpring,
    /// [`BacklashEffect`].
    Backlash,
    /// [`CurrentLagEffect`].
    CurrentLag,
}

macro_rules! dispatch {
    ($kind:expr, $t:ident => $body:expr) => {
        match $kind {
            EffectKind::PositionDependentFriction => {
                type $t = PositionDependentFrictionEffect;
                $body
            }
            EffectKind::StribeckFriction => {
                type $t = StribeckFrictionEffect;
                $body
            }
            EffectKind::LoadCoulombFriction => {
                type $t = LoadCoulombFrictionEffect;
                $body
            }
            EffectKind::LoadDependentFriction => {
                type $t = LoadDependentFrictionEffect;
                $body
            }
            EffectKind::CoggingTorque => {
                type $t = CoggingTorqueEffect;
                $body
            }
            EffectKind::AsymmetricStiffness => {
                type $t = AsymmetricStiffnessEffect;
                $body
            }
            EffectKind::HardeningSpring => {
                type $t = HardeningSpringEffect;
                $body
            }
            EffectKind::Backlash => {
                type $t = BacklashEffect;
                $body
            }
            EffectKind::CurrentLag => {
                type $t = CurrentLagEffect;
                $body
            }
        }
    };
}

impl EffectKind {
    /// Every effect, in the order candidates are tried.
    pub(crate) const ALL: [EffectKind; 9] = [
        EffectKind::PositionDependentFriction,
        EffectKind::StribeckFriction,
        EffectKind::LoadCoulombFriction,
        EffectKind::LoadDependentFriction,
        EffectKind::CoggingTorque,
        EffectKind::AsymmetricStiffness,
        EffectKind::HardeningSpring,
        EffectKind::Backlash,
        EffectKind::CurrentLag,
    ];

    /// Its name.
    pub(crate) fn name(self) -> &'static str {
        dispatch!(self, E => E::NAME)
    }

    /// The effect of a name, if the library has it.
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The balance it enters.
    pub(crate) fn enters(self) -> Balance {
        dispatch!(self, E => E::ENTERS)
    }

    /// See [`Effect::PARTNERS`].
    pub(crate) fn partners(self) -> &'static [ScrewCableParameter] {
        dispatch!(self, E => E::PARTNERS)
    }

    /// See [`Effect::AMPLITUDES`].
    pub(crate) fn amplitudes(self) -> &'static [&'static str] {
        dispatch!(self, E => E::AMPLITUDES)
    }

    /// See [`Effect::SHAPES`].
    pub(crate) fn is_shape(self, parameter: ScrewCableParameter) -> bool {
        dispatch!(self, E => E::SHAPES.contains(&parameter))
    }

    /// See [`Effect::PROFILED_SHAPES`].
    pub(crate) fn profiled_shapes(self) -> usize {
        dispatch!(self, E => E::PROFILED_SHAPES)
    }

    /// Whether it is on in `effects`.
    pub(crate) fn is_on(self, effects: &Effects) -> bool {
        dispatch!(self, E => E::is_on(effects))
    }

    /// Switches it off in `effects`.
    pub(crate) fn switch_off(self, effects: &mut Effects) {
        dispatch!(self, E => E::switch_off(effects))
    }

    /// Its shape grid on top of `model`.
    pub(crate) fn trials(self, model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        dispatch!(self, E => E::trials(model, options))
    }

    /// See [`Effect::out_of_range`].
    pub(crate) fn out_of_range(self, model: &ScrewCableSea) -> Option<String> {
        dispatch!(self, E => E::out_of_range(model))
    }

    /// See [`Effect::revealing`].
    pub(crate) fn revealing(self, model: &ScrewCableSea, nominal: &ScrewCableSea) -> Revealing {
        dispatch!(self, E => E::revealing(model, nominal))
    }

    /// Its parameters in `model`, fitted and structural, by field name.
    pub(crate) fn parameters_in(self, model: &ScrewCableSea) -> BTreeMap<String, f64> {
        let name = self.name();
        let mut map: BTreeMap<String, f64> = model
            .available_parameters()
            .into_iter()
            .filter(|p| p.effect() == Some(name))
            .filter_map(|p| {
                let field = p.name().split_once('.').map_or(p.name(), |(_, f)| f);
                model.parameter(p).map(|v| (field.to_string(), v))
            })
            .collect();
        dispatch!(self, E => E::structure(&model.effects, &mut |k, v| {
            map.insert(k.to_string(), v);
        }));
        map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_library_is_the_models_effect_list() {
        let names: Vec<_> = EffectKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names, Effects::NAMES);
        for kind in EffectKind::ALL {
            assert_eq!(EffectKind::from_name(kind.name()), Some(kind));
        }
    }

    #[test]
    fn each_effect_switches_itself_on_and_off_only() {
        let model = ScrewCableSea::paper();
        let options = DiagnoseOptions::default();
        for kind in EffectKind::ALL {
            let trials = kind.trials(&model, &options);
            assert!(!trials.is_empty(), "{}", kind.name());
            let on = (trials[0].build)(&[0.5; 2]).expect("a valid start model");
            assert_eq!(on.effects.enabled(), vec![kind.name()]);
            assert!(kind.is_on(&on.effects));
            let mut effects = on.effects;
            kind.switch_off(&mut effects);
            assert!(effects.enabled().is_empty(), "{}", kind.name());
        }
    }
}
