//! Asymmetric stiffness: the spring is stiffer (or softer) when it is compressed than when it
//! is stretched, τ_s = k·δ + a·k·min(δ, 0) (a cable pair with unequal pretension, a spring
//! seated on one side). a is the relative stiffness change for negative deflection.

use sinew_dynamics::Scalar;

use super::effect::{inside, Balance, ModelEffect, SpringContext};
use crate::model::{ParameterInfo, Sign};

/// Another stiffness for negative deflection (adds to the spring torque).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AsymmetricStiffness;

impl ModelEffect for AsymmetricStiffness {
    const NAME: &'static str = "asymmetric_stiffness";
    const ENTERS: Balance = Balance::Spring;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "negative_stiffness_change",
        unit: "-",
        lower: -0.8,
        upper: 2.0,
        start: 0.1,
        sign: Sign::Any,
        effect: "asymmetric_stiffness",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0].abs() < 1e-3 {
            return Err(format!(
                "negative_stiffness_change = {:.2e} vanishes",
                theta[0]
            ));
        }
        inside(&Self::PARAMETERS[0], theta[0])
    }

    fn spring_torque<S: Scalar>(theta: &[S], c: &SpringContext<S>) -> S {
        if c.deflection.re() < 0.0 {
            theta[0] * c.stiffness * c.deflection
        } else {
            S::zero()
        }
    }
}
