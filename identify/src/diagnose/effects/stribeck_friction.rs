//! Stribeck friction: extra motor dry friction at low speed, fading over the Stribeck
//! velocity v_s.

use sinew_actuators::effects::StribeckFriction;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use super::sizes::{friction_scale, motor_capacity};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`StribeckFriction`] in the library; shape grid: Stribeck velocities.
pub(crate) struct StribeckFrictionEffect;

impl Effect for StribeckFrictionEffect {
    const NAME: &'static str = "stribeck_friction";
    const ENTERS: Balance = Balance::MotorFriction;
    const PARTNERS: &'static [P] = &[P::CoulombFriction, P::MotorDamping];
    const AMPLITUDES: &'static [&'static str] = &["stiction_excess"];
    const SHAPES: &'static [P] = &[P::StribeckVelocity];

    fn is_on(effects: &Effects) -> bool {
        effects.stribeck_friction.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.stribeck_friction = None;
    }

    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let friction = friction_scale(model);
        options
            .stribeck_velocities
            .iter()
            .map(|&velocity| {
                let make = move |excess: f64| StribeckFriction {
                    stiction_excess: excess,
                    stribeck_velocity: velocity,
                };
                Trial::new(
                    format!("v_s = {velocity} rad/s"),
                    with(base, &|e| e.stribeck_friction = Some(make(friction)))
                        .into_iter()
                        .collect(),
                    Box::new(move |s| {
                        with(base, &|e| {
                            e.stribeck_friction = Some(make((s[0] * friction).max(1e-4)))
                        })
                    }),
                )
            })
            .collect()
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model.effects.stribeck_friction.and_then(|f| {
            (f.stiction_excess > motor_capacity(model) || f.stribeck_velocity > 1e3)
                .then(|| "stiction or Stribeck velocity beyond physical range".to_string())
        })
    }

    fn revealing(_model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        Revealing {
            signal: "θ̇m (rad/s)",
            residual: "motor torque residual (N·m)",
            x: RevealingSignal::MotorVelocity,
            y: RevealingResidual::Motor,
        }
    }
}
