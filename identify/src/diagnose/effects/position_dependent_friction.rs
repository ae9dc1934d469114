//! Position-dependent friction: the motor's dry-friction budget rippling with the screw angle,
//! C_f + a·sin(nφ) + b·cos(nφ), φ = θm/screw_ratio.

use sinew_actuators::effects::PositionDependentFriction;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use super::sizes::{friction_scale, motor_capacity};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`PositionDependentFriction`] in the library; shape grid: harmonics per screw revolution.
pub(crate) struct PositionDependentFrictionEffect;

impl Effect for PositionDependentFrictionEffect {
    const NAME: &'static str = "position_dependent_friction";
    const ENTERS: Balance = Balance::MotorFriction;
    const PARTNERS: &'static [P] = &[P::CoulombFriction, P::MotorDamping];
    const AMPLITUDES: &'static [&'static str] = &["sin_amplitude", "cos_amplitude"];

    fn is_on(effects: &Effects) -> bool {
        effects.position_dependent_friction.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.position_dependent_friction = None;
    }

    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let friction = friction_scale(model);
        let ratio = options.screw_ratio;
        options
            .harmonics
            .iter()
            .map(|&harmonic| {
                let make = move |a: f64, b: f64| PositionDependentFriction {
                    harmonic,
                    sin_amplitude: a,
                    cos_amplitude: b,
                    screw_ratio: ratio,
                };
                let columns = [(friction, 0.0), (0.0, friction)]
                    .iter()
                    .filter_map(|&(a, b)| {
                        with(base, &|e| e.position_dependent_friction = Some(make(a, b)))
                    })
                    .collect();
                Trial::new(
                    format!("harmonic {harmonic} per screw revolution"),
                    columns,
                    Box::new(move |s| {
                        with(base, &|e| {
                            e.position_dependent_friction =
                                Some(make(s[0] * friction, s[1] * friction))
                        })
                    }),
                )
            })
            .collect()
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model.effects.position_dependent_friction.and_then(|f| {
            (f.sin_amplitude.hypot(f.cos_amplitude) > motor_capacity(model))
                .then(|| "ripple beyond the motor's torque".to_string())
        })
    }

    fn structure(effects: &Effects, put: &mut dyn FnMut(&'static str, f64)) {
        if let Some(f) = &effects.position_dependent_friction {
            put("harmonic", f.harmonic as f64);
            put("screw_ratio", f.screw_ratio);
        }
    }

    fn revealing(model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        let f = model.effects.position_dependent_friction;
        Revealing {
            signal: "n·φ mod 2π (rad)",
            residual: "motor torque residual × sgn(θ̇m) (N·m)",
            x: RevealingSignal::MotorPhase(f.map_or(1.0, |f| f.harmonic as f64 / f.screw_ratio)),
            y: RevealingResidual::MotorAgainstMotion,
        }
    }
}
