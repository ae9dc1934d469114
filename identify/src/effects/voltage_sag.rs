//! Supply-voltage sag: the supply has an internal resistance R_s; through a PWM bridge of
//! duty d the winding sees d·(v_in − R_s·d·i), i.e. a resistance R + d²·R_s.

use sinew_dynamics::Scalar;

use super::effect::{Balance, ModelEffect};
use crate::model::{ParameterInfo, Sign};

/// The supply's internal resistance (the measured supply sags under load).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VoltageSag;

impl ModelEffect for VoltageSag {
    const NAME: &'static str = "voltage_sag";
    const ENTERS: Balance = Balance::Supply;
    const PARAMETERS: &'static [ParameterInfo] = &[ParameterInfo {
        name: "supply_resistance",
        unit: "Ω",
        lower: 0.0,
        upper: 20.0,
        start: 0.5,
        sign: Sign::NonNegative,
        effect: "voltage_sag",
    }];

    fn plausible(theta: &[f64]) -> Result<(), String> {
        if theta[0] < 1e-3 {
            Err(format!("supply_resistance = {:.2e} Ω vanishes", theta[0]))
        } else {
            Ok(())
        }
    }

    fn supply_resistance<S: Scalar>(theta: &[S]) -> S {
        theta[0]
    }
}
