//! Torque (current) saturation: the drive limits its current, so the motor torque at the
//! output is clipped to ±τ_max.

use sinew_dynamics::Scalar;

use super::effect::{inside, Balance, ModelEffect};
use crate::model::{ParameterInfo, Sign};

/// The motor torque clipped to ±τ_max.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TorqueSaturation;

impl ModelEffect for TorqueSaturation {
    const NAME: &'static str = "torque_saturation";
    const ENTERS: Balance = Balance::ActuationTorque;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "max_torque",
        unit: "N·m",
        lower: 0.05,
        upper: 5.0,
        start: 0.4,
        sign: Sign::Positive,
        effect: "torque_saturation",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        inside(&Self::PARAMETERS[0], theta[0])
    }

    fn actuation_torque<S: Scalar>(theta: &[S], tau: S) -> S {
        if tau.re() > theta[0].re() {
            theta[0]
        } else if tau.re() < -theta[0].re() {
            -theta[0]
        } else {
            tau
        }
    }
}
