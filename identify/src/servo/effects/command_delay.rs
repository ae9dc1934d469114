//! Command delay: the servo acts on a goal some time after the host logged sending it (the
//! bus transfer, the firmware's read cycle), so the controller sees the logged goal shifted
//! later by τ_d.

use sinew_dynamics::Scalar;

use super::effect::{inside, Balance, ServoEffect};
use crate::model::{ParameterInfo, Sign};

/// The goal reaches the servo's controller τ_d after it was logged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CommandDelay;

impl ServoEffect for CommandDelay {
    const NAME: &'static str = "command_delay";
    const ENTERS: Balance = Balance::Command;
    // The model keeps the goals of three samples before each interval: at least two logged
    // intervals plus the interval being integrated, more than 10 ms for steps of 3.4 ms and up.
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "command_delay",
        unit: "s",
        lower: 0.0,
        upper: 0.01,
        start: 0.002,
        sign: Sign::NonNegative,
        effect: "command_delay",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        inside(&Self::PARAMETERS[0], theta[0])
    }

    fn command_delay<S: Scalar>(theta: &[S]) -> Option<S> {
        Some(theta[0])
    }
}
