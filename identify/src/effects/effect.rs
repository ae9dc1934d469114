//! The [`ModelEffect`] trait every effect of the library implements, the balances of a
//! model's equations an effect may enter, what its terms see there, and the plausibility rule
//! the effects share.

use sinew_dynamics::Scalar;

use crate::model::ParameterInfo;

/// Where an effect enters a model's equations. A model declares the balances it has
/// ([`Diagnosable::balances`](crate::generic_diagnose::Diagnosable::balances)) and calls the
/// matching [`EffectSet`](super::EffectSet) term where its equations compute that quantity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Balance {
    /// The dry-friction budget of a joint's stick–slip law (N·m): the largest friction torque
    /// the joint can take before it slips.
    FrictionBudget,
    /// The actuator's torque on the body it drives (N·m), after the effect.
    ActuationTorque,
    /// The motor's supply circuit (added resistance seen through the drive, Ω).
    Supply,
    /// The torque of a spring between two bodies as a function of its deflection (N·m).
    Spring,
}

/// What the friction-budget terms of an effect see at one step.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<S> {
    /// Joint velocity at the start of the step (rad/s).
    pub velocity: S,
    /// The actuator's torque on the joint before friction (N·m).
    pub actuation_torque: S,
    /// The load's torque on the joint (gravity, N·m).
    pub external_torque: S,
    /// The torque that would stop the joint within the step, J·q̇/Δt + τ_m + τ_g (N·m): its
    /// sign is the direction the joint moves, or would move if it slipped.
    pub stop_torque: S,
}

/// What the spring terms of an effect see.
#[derive(Clone, Copy, Debug)]
pub struct SpringContext<S> {
    /// The spring's deflection δ (rad).
    pub deflection: S,
    /// The model's linear stiffness k (N·m/rad): the nominal spring torque is k·δ.
    pub stiffness: S,
    /// The model's typical deflection (rad, > 0): spring effects are sized relative to k at
    /// this deflection, so that one library fits springs of any stiffness.
    pub reference_deflection: f64,
}

/// One effect of the library.
pub trait ModelEffect {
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
    /// The actuation torque after the effect (N·m).
    fn actuation_torque<S: Scalar>(_theta: &[S], tau: S) -> S {
        tau
    }
    /// Added resistance of the supply seen through the PWM bridge (Ω).
    fn supply_resistance<S: Scalar>(_theta: &[S]) -> S {
        S::zero()
    }
    /// Added spring torque at the context's deflection (N·m).
    fn spring_torque<S: Scalar>(_theta: &[S], _c: &SpringContext<S>) -> S {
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
