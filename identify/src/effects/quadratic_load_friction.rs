//! Quadratic load-dependent friction: the gearbox's share of the transmitted torque grows with
//! the torque itself (mesh losses rise with the contact load), μ₂·τ_m². On a servo this shows as
//! a friction share of the motor torque that is higher at full PWM than at low PWM.

use sinew_dynamics::Scalar;

use super::effect::{Balance, ModelEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Dry friction growing with the square of the motor torque (adds to the friction budget).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QuadraticLoadFriction;

impl ModelEffect for QuadraticLoadFriction {
    const NAME: &'static str = "quadratic_load_friction";
    const ENTERS: Balance = Balance::FrictionBudget;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "quadratic_load_friction",
        unit: "1/(N·m)",
        lower: 0.0,
        upper: 2.0,
        start: 0.2,
        sign: Sign::NonNegative,
        effect: "quadratic_load_friction",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0] < 1e-3 {
            Err(format!(
                "quadratic_load_friction = {:.2e} 1/(N·m) vanishes",
                theta[0]
            ))
        } else {
            Ok(())
        }
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        theta[0] * c.actuation_torque * c.actuation_torque
    }
}
