//! Directional load-dependent friction: the gear train loses a share of the torque that drives
//! it, μ_m·|τ_m| when the motor drives the load and μ_l·|τ_ext| when the load (gravity) drives
//! the motor back (a geared servo is far less efficient backwards). Which one drives is read
//! from the direction the joint moves, or would move if it slipped (the sign of the stopping
//! torque): at rest against gravity the motor drives while it pushes the way the joint would
//! go, and the load drives once the joint is about to be pulled back.

use sinew_dynamics::Scalar;

use super::effect::{Balance, ModelEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Load-dependent friction that differs between motor-driven and load-driven motion (adds to
/// the friction budget).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DirectionalLoadFriction;

impl ModelEffect for DirectionalLoadFriction {
    const NAME: &'static str = "directional_load_friction";
    const ENTERS: Balance = Balance::FrictionBudget;
    const PARAMETERS: &'static [ParameterInfo] = &[
        ParameterInfo {
            name: "motor_driven_friction",
            unit: "-",
            lower: 0.0,
            upper: 1.0,
            start: 0.05,
            sign: Sign::NonNegative,
            effect: "directional_load_friction",
        },
        ParameterInfo {
            name: "load_driven_friction",
            unit: "-",
            lower: 0.0,
            upper: 1.0,
            start: 0.05,
            sign: Sign::NonNegative,
            effect: "directional_load_friction",
        },
    ];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0].max(theta[1]) < 1e-3 {
            return Err("both directional friction shares vanish".into());
        }
        if theta[1] < 1e-3 {
            return Err(format!(
                "load-driven share {:.2e} vanishes: the plain load friction says the same",
                theta[1]
            ));
        }
        Ok(())
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        if (c.actuation_torque * c.stop_torque).re() >= 0.0 {
            theta[0] * c.actuation_torque.abs()
        } else {
            theta[1] * c.external_torque.abs()
        }
    }
}
