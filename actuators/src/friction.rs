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
    /// Stick–slip: a body moving at the start of a step is decelerated by its friction
    /// budget within the step; one at rest, or stopped within the step, sticks at 0 if the
    /// drive is within the budget or slides off the other way for the rest of the step (see
    /// [`stick_slip_over_step`]). Exact stiction at any step size.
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

/// One step of stick–slip for a body whose velocity goes from `start` to `sliding` (rad/s)
/// over the step under every torque but dry friction, with `decrement` = h·budget/J (rad/s,
/// ≥ 0) the most the friction can change it: (velocity at the end of the step, mean velocity
/// over it), the drive taken as constant over the step. A body that the friction stops
/// within the step does so at the fraction σ of it, and over the rest either stays stuck
/// (drive within the budget) or slides off the other way; resolving that instant instead of
/// deciding once at the end of the step (as [`stick_slip_velocity`] applied to `sliding`
/// does) removes a friction error of up to one step at every reversal.
///
/// ```
/// use sinew_actuators::friction::stick_slip_over_step;
///
/// // Sliding through the whole step: the full decrement, the trapezoid's mean velocity.
/// assert_eq!(stick_slip_over_step(3.0, 2.0, 0.5), (1.5, 2.25));
/// // Stopped at 1/6 of the step by drive and friction, then pushed back by a drive of 5
/// // against a budget of 1 over the remaining 5/6: −4·5/6.
/// let (end, mean): (f64, f64) = stick_slip_over_step(1.0, -4.0, 1.0);
/// assert!((end + 10.0 / 3.0).abs() < 1e-12);
/// assert!((mean - (1.0 / 6.0 - 50.0 / 18.0) / 2.0).abs() < 1e-12);
/// // Stopped within the step by a drive inside the budget: stuck.
/// assert_eq!(stick_slip_over_step(0.2, 0.1, 1.0).0, 0.0);
/// // At rest, a drive within the budget does not move it.
/// assert_eq!(stick_slip_over_step(0.0, 0.8, 1.0), (0.0, 0.0));
/// ```
#[inline]
pub fn stick_slip_over_step<S: Scalar>(start: S, sliding: S, decrement: S) -> (S, S) {
    let half = S::from(0.5);
    let decrement = if decrement.re() > 0.0 {
        decrement
    } else {
        S::from(0.0)
    };
    let drive = sliding - start;
    let v0 = start.re();
    if v0 == 0.0 {
        let end = stick_slip_velocity(drive, decrement);
        return (end, end * half);
    }
    let direction = S::from(v0.signum());
    let against = sliding - decrement * direction;
    if against.re() * v0 > 0.0 {
        return (against, (start + against) * half);
    }
    // |start − against| ≥ |start| > 0: σ ∈ (0, 1].
    let stopped_at = start / (start - against);
    let rest = S::from(1.0) - stopped_at;
    let end = stick_slip_velocity(drive, decrement) * rest;
    (end, (start * stopped_at + end * rest) * half)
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
