//! A hardening spring: the stiffness grows with the deflection, τ_s = k·δ·(1 + h·(δ/δ_ref)²)
//! (a cubic term; harmonic drives and cable springs stiffen as they load). h is the relative
//! stiffness increase at the model's reference deflection δ_ref, so k₃ = h·k/δ_ref²
//! (N·m/rad³).

use sinew_dynamics::Scalar;

use super::effect::{Balance, ModelEffect, SpringContext};
use crate::model::{ParameterInfo, Sign};

/// A cubic hardening of the spring (adds to the spring torque).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HardeningSpring;

impl ModelEffect for HardeningSpring {
    const NAME: &'static str = "hardening_spring";
    const ENTERS: Balance = Balance::Spring;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "spring_hardening",
        unit: "-",
        lower: 0.0,
        upper: 10.0,
        start: 0.2,
        sign: Sign::NonNegative,
        effect: "hardening_spring",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        let upper = Self::PARAMETERS[0].upper;
        if theta[0] < 1e-3 {
            Err(format!("spring_hardening = {:.2e} vanishes", theta[0]))
        } else if theta[0] > 0.99 * upper {
            Err(format!(
                "spring_hardening = {:.3} sits on its upper bound {upper}",
                theta[0]
            ))
        } else {
            Ok(())
        }
    }

    fn spring_torque<S: Scalar>(theta: &[S], c: &SpringContext<S>) -> S {
        let relative = c.deflection * (1.0 / c.reference_deflection);
        theta[0] * c.stiffness * c.deflection * relative * relative
    }
}
