//! Stribeck friction: extra dry friction at low speed that fades with a shape exponent,
//! f_s·exp(−(|q̇|/v_s)^α).

use sinew_dynamics::Scalar;

use super::effect::{inside, Balance, ModelEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Stribeck friction with a shape exponent (adds to the dry-friction budget).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stribeck;

impl ModelEffect for Stribeck {
    const NAME: &'static str = "stribeck_friction";
    const ENTERS: Balance = Balance::FrictionBudget;
    const PARAMETERS: &'static [ParameterInfo] = &[
        ParameterInfo {
            name: "stribeck_friction",
            unit: "N·m",
            lower: 0.0,
            upper: 1.0,
            start: 0.05,
            sign: Sign::NonNegative,
            effect: "stribeck_friction",
        },
        ParameterInfo {
            name: "stribeck_velocity",
            unit: "rad/s",
            lower: 0.01,
            upper: 5.0,
            start: 0.5,
            sign: Sign::Positive,
            effect: "stribeck_friction",
        },
        ParameterInfo {
            name: "stribeck_exponent",
            unit: "-",
            lower: 0.5,
            upper: 3.0,
            start: 1.5,
            sign: Sign::Positive,
            effect: "stribeck_friction",
        },
    ];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0] < 1e-4 {
            return Err(format!("stribeck_friction = {:.2e} N·m vanishes", theta[0]));
        }
        inside(&Self::PARAMETERS[1], theta[1])
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        let speed = c.velocity.abs();
        // At rest the bump is at its peak; the power of a velocity that the stick phase set
        // to (numerically) zero has no useful derivative.
        if speed.re() < 1e-9 {
            return theta[0];
        }
        theta[0] * (-((speed / theta[1]).ln() * theta[2]).exp()).exp()
    }
}
