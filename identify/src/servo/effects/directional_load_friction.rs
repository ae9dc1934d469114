//! Directional load-dependent friction: the gearbox loses a share μ_m of the motor torque
//! when the motor drives the load (τ_m·q̇ > 0) and another share μ_l when the load drives
//! the motor back.

use sinew_dynamics::Scalar;

use super::{Balance, ServoEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Load-dependent friction that differs between motor-driven and load-driven motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DirectionalLoadFriction;

impl ServoEffect for DirectionalLoadFriction {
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
        if (theta[0] - theta[1]).abs() < 0.1 * theta[0].max(theta[1]) {
            return Err(format!(
                "motor-driven {:.3} and load-driven {:.3} shares differ by < 10 %: the plain load friction says the same",
                theta[0], theta[1]
            ));
        }
        Ok(())
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        let share = if (c.motor_torque * c.velocity).re() >= 0.0 {
            theta[0]
        } else {
            theta[1]
        };
        share * c.motor_torque.abs()
    }
}
