//! How a time-stepping simulation treats dry friction (docs/friction.md). The equations of a
//! model (its `ContinuousDynamics`, what the DDP differentiates) always carry the smooth
//! sign sgn(v) ≈ tanh(c·v); a simulation that steps the model may instead apply dry friction
//! as stick–slip, the form real actuators show.

use serde::{Deserialize, Serialize};
use sinew_dynamics::Scalar;

/// The dry-friction law of a simulation step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// The smooth sign of the equations: friction = budget·tanh(c·v), c the model's sign
    /// sharpness (s/rad), integrated with the rest of the dynamics.
    #[default]
    Smooth,
    /// Stick–slip: each step integrates the dynamics without dry friction, then applies the
    /// friction that would stop the body within the step, clipped to the friction budget:
    /// the velocity moves towards 0 by at most h·budget/J and sticks at 0 (see
    /// [`stick_slip_velocity`]). Exact stiction at any step size.
    StickSlip,
}

impl FrictionLaw {
    /// `smooth` or `stick_slip`, as in parameter files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Smooth => "smooth",
            Self::StickSlip => "stick_slip",
        }
    }

    /// True for [`FrictionLaw::Smooth`] (the default, not written to parameter files).
    pub fn is_smooth(&self) -> bool {
        *self == Self::Smooth
    }
}

/// The velocity (rad/s) after a dry-friction impulse that can change it by at most
/// `decrement` = h·budget/J (rad/s, ≥ 0): towards 0 by `decrement`, or exactly 0 if it would
/// cross it (the friction needed to stop the body is within its budget: it sticks).
///
/// ```
/// use sinew_actuators::friction::stick_slip_velocity;
///
/// assert_eq!(stick_slip_velocity(3.0, 1.0), 2.0);
/// assert_eq!(stick_slip_velocity(-3.0, 1.0), -2.0);
/// assert_eq!(stick_slip_velocity(0.4, 1.0), 0.0);
/// ```
#[inline]
pub fn stick_slip_velocity<S: Scalar>(velocity: S, decrement: S) -> S {
    let (v, d) = (velocity.re(), decrement.re().max(0.0));
    if v > d {
        velocity - decrement
    } else if v < -d {
        velocity + decrement
    } else {
        S::from(0.0)
    }
}
