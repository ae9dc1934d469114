//! Current lag: the winding current follows the command through a first-order lag τ_c.

use sinew_actuators::effects::CurrentLag;
use sinew_actuators::{Effects, ScrewCableParameter as P, ScrewCableSea};

use super::effect::{Balance, Effect, Revealing, RevealingResidual, RevealingSignal};
use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::{with, Trial};

/// [`CurrentLag`] in the library; shape grid: time constants τ_c.
pub(crate) struct CurrentLagEffect;

impl Effect for CurrentLagEffect {
    const NAME: &'static str = "current_lag";
    const ENTERS: Balance = Balance::Current;
    const PARTNERS: &'static [P] = &[P::MotorInertia, P::MotorDamping, P::TorqueConstant];
    const AMPLITUDES: &'static [&'static str] = &["time_constant"];
    const SHAPES: &'static [P] = &[P::CurrentTimeConstant];

    fn is_on(effects: &Effects) -> bool {
        effects.current_lag.is_some()
    }

    fn switch_off(effects: &mut Effects) {
        effects.current_lag = None;
    }

    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial> {
        let base = *model;
        options
            .current_time_constants
            .iter()
            .map(|&time_constant| {
                let make = move || CurrentLag { time_constant };
                Trial::new(
                    format!("τ_c = {time_constant:.1e} s"),
                    with(base, &|e| e.current_lag = Some(make()))
                        .into_iter()
                        .collect(),
                    Box::new(move |_| with(base, &|e| e.current_lag = Some(make()))),
                )
            })
            .collect()
    }

    fn out_of_range(model: &ScrewCableSea) -> Option<String> {
        model.effects.current_lag.and_then(|l| {
            (l.time_constant > 0.05).then(|| "current loop slower than 50 ms".to_string())
        })
    }

    fn revealing(_model: &ScrewCableSea, _nominal: &ScrewCableSea) -> Revealing {
        Revealing {
            signal: "di/dt (A/s)",
            residual: "motor torque residual (N·m)",
            x: RevealingSignal::CurrentRate,
            y: RevealingResidual::Motor,
        }
    }
}
