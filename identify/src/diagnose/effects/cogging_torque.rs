//! Cogging torque: a motor torque ripple A·sin(N·θm + ψ).

use sinew_actuators::effects::CoggingTorque;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use super::sizes::{friction_scale, motor_capacity};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`CoggingTorque`] in the library; shape grid: cycles per motor revolution.
pub(crate) struct CoggingTorqueEffect;

impl Effect for CoggingTorqueEffect {
    const NAME: &'static str = "cogging_torque";
    const ENTERS: Balance = Balance::MotorTorque;
    const PARTNERS: &'static [P] = &[];
    const AMPLITUDES: &'static [&'static str] = &["amplitude"];

    fn is_on(effects: &Effects) -> bool {
        effects.cogging_torque.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.cogging_torque = None;
    }

    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        let friction = friction_scale(model);
        options
            .cogging_cycles
            .iter()
            .map(|&cycles| {
                let make = move |amplitude: f64, phase: f64| CoggingTorque {
                    amplitude,
                    cycles_per_revolution: cycles,
                    phase,
                };
                let columns = [0.0, std::f64::consts::FRAC_PI_2]
                    .iter()
                    .filter_map(|&phase| {
                        with(base, &|e| e.cogging_torque = Some(make(friction, phase)))
                    })
                    .collect();
                Trial::new(
                    format!("{cycles} cycles per motor revolution"),
                    columns,
                    Box::new(move |s| {
                        // a·sin x + b·cos x = A·sin(x + ψ), A = √(a² + b²), ψ = atan2(b, a).
                        let amplitude = s[0].hypot(s[1]) * friction;
                        with(base, &|e| {
                            e.cogging_torque = Some(make(amplitude.max(1e-5), s[1].atan2(s[0])))
                        })
                    }),
                )
            })
            .collect()
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model.effects.cogging_torque.and_then(|c| {
            (c.amplitude > motor_capacity(model))
                .then(|| "cogging beyond the motor's torque".to_string())
        })
    }

    fn structure(effects: &Effects, put: &mut dyn FnMut(&'static str, f64)) {
        if let Some(c) = &effects.cogging_torque {
            put("cycles_per_revolution", c.cycles_per_revolution as f64);
        }
    }

    fn revealing(model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        let n = model
            .effects
            .cogging_torque
            .map_or(1.0, |c| c.cycles_per_revolution as f64);
        Revealing {
            signal: "N_c·θm mod 2π (rad)",
            residual: "motor torque residual (N·m)",
            x: RevealingSignal::MotorPhase(n),
            y: RevealingResidual::Motor,
        }
    }
}
