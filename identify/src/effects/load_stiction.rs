//! Load-dependent stiction: the gearbox holds a larger share of the transmitted torque at rest
//! than in motion, μ_s·|τ_m|·exp(−(q̇/v_s)²) on top of the load-dependent friction. A geared
//! servo at full PWM that has stopped against gravity stays stuck, while the same servo already
//! moving at the same PWM climbs further.

use sinew_dynamics::Scalar;

use super::effect::{inside, Balance, ModelEffect, StepContext};
use crate::model::{ParameterInfo, Sign};

/// Extra load-dependent friction at low speed (adds to the friction budget).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadStiction;

impl ModelEffect for LoadStiction {
    const NAME: &'static str = "load_stiction";
    const ENTERS: Balance = Balance::FrictionBudget;
    const PARAMETERS: &'static [ParameterInfo] = &[
        ParameterInfo {
            name: "load_stiction",
            unit: "-",
            lower: 0.0,
            upper: 1.0,
            start: 0.1,
            sign: Sign::NonNegative,
            effect: "load_stiction",
        },
        ParameterInfo {
            name: "load_stiction_velocity",
            unit: "rad/s",
            lower: 0.01,
            upper: 5.0,
            start: 0.5,
            sign: Sign::Positive,
            effect: "load_stiction",
        },
    ];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0] < 1e-3 {
            return Err(format!("load_stiction = {:.2e} vanishes", theta[0]));
        }
        inside(&Self::PARAMETERS[1], theta[1])
    }

    fn friction_budget<S: Scalar>(theta: &[S], c: &StepContext<S>) -> S {
        let ratio = c.velocity / theta[1];
        theta[0] * c.actuation_torque.abs() * (-(ratio * ratio)).exp()
    }
}
