//! Load-dependent (gearbox) friction: dry friction proportional to the torque the gears
//! transmit, μ·|τ_m|.

use sinew_dynamics::Scalar;

use super::effect::{Balance, ModelEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Dry friction growing with the transmitted motor torque (adds to the friction budget).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadFriction;

impl ModelEffect for LoadFriction {
    const NAME: &'static str = "load_friction";
    const ENTERS: Balance = Balance::FrictionBudget;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "load_friction",
        unit: "-",
        lower: 0.0,
        upper: 1.0,
        start: 0.05,
        sign: Sign::NonNegative,
        effect: "load_friction",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0] < 1e-3 {
            Err(format!("load_friction = {:.2e} vanishes", theta[0]))
        } else {
            Ok(())
        }
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        theta[0] * c.actuation_torque.abs()
    }
}
