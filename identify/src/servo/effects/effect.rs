//! The [`ServoEffect`] trait every effect of the servo library implements, what its terms
//! see, and the plausibility rule the effects share.

use sinew_dynamics::Scalar;

use crate::model::ParameterInfo;

/// Where an effect enters the servo's equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Balance {
    /// The dry-friction budget of the joint's stick–slip law (N·m).
    FrictionBudget,
    /// The motor torque at the output (N·m).
    MotorTorque,
    /// The motor's supply circuit (V, Ω).
    Supply,
}

/// What the terms of an effect see at one step.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<S> {
    /// Joint velocity at the start of the step (rad/s).
    pub velocity: S,
    /// Motor torque at the output before friction (N·m).
    pub motor_torque: S,
    /// The load's torque on the joint (gravity, N·m).
    pub external_torque: S,
    /// The torque that would stop the joint within the step, J·q̇/Δt + τ_m + τ_g (N·m): its
    /// sign is the direction the joint moves, or would move if it slipped.
    pub stop_torque: S,
}

/// One effect of the servo library.
pub trait ServoEffect {
    /// Its name in reports and `[effects.NAME]` tables.
    const NAME: &'static str;
    /// The balance it enters.
    const ENTERS: Balance;
    /// Its parameters (names unique across the library), in the order of its `theta` slice.
    const PARAMETERS: &'static [ParameterInfo];
    /// Rejects fitted values that make the effect vanish or sit where it cannot be told apart
    /// from the rest of the model.
    fn plausible(theta: &[f64]) -> Result<(), String>;
    /// Added dry-friction budget (N·m, ≥ 0).
    fn friction_budget<S: Scalar>(_theta: &[S], _c: &StepContext<S>) -> S {
        S::zero()
    }
    /// The motor torque after the effect (N·m).
    fn motor_torque<S: Scalar>(_theta: &[S], tau: S) -> S {
        tau
    }
    /// Added resistance of the supply seen through the PWM bridge (Ω).
    fn supply_resistance<S: Scalar>(_theta: &[S]) -> S {
        S::zero()
    }
}

/// `value` is clear of its bounds by 1 % of their width.
pub(crate) fn inside(info: &ParameterInfo, value: f64) -> Result<(), String> {
    let margin = 0.01 * (info.upper - info.lower);
    if value <= info.lower + margin || value >= info.upper - margin {
        Err(format!(
            "{} = {value:.4e} {} sits on its bound [{}, {}]",
            info.name, info.unit, info.lower, info.upper
        ))
    } else {
        Ok(())
    }
}
