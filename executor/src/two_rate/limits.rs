//! State limits of a two-mass SEA as path constraints of the MPC.

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_ddp::{Knots, LinearRows, Problem};
use sinew_dynamics::Dynamics;

use super::error::TwoRateError;

/// Fraction by which the MPC tightens the state limits, so that the true plant between knots
/// and under the lag of the multipliers stays within them (measured by the end-to-end test
/// `tests/position_limits.rs`).
pub const LIMIT_MARGIN: f64 = 0.05;
/// Fixed augmented-Lagrangian penalty of the MPC ticks on the normalised limit rows (cost
/// units per squared relative violation).
pub const LIMIT_PENALTY: f64 = 3e3;

/// State limits of a two-mass SEA [θm, ωm, q, q̇] that the MPC enforces as path constraints on
/// knots 1..T (augmented-Lagrangian DDP, `docs/constraints.md`).
///
/// ```
/// use sinew_executor::two_rate::StateLimits;
///
/// let limits = StateLimits { reduction: 96.1, deflection_rad: Some(-1e-3), ..Default::default() };
/// assert!(limits.validate().unwrap_err().to_string().contains("--deflection-limit"));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateLimits {
    /// Reduction ratio R of the deflection θm/R − q (–).
    pub reduction: f64,
    /// |θm/R − q| ≤ this (rad).
    pub deflection_rad: Option<f64>,
    /// |ωm| ≤ this (rad/s, motor side).
    pub motor_speed_rad_s: Option<f64>,
}

impl StateLimits {
    /// Errors on a limit that is not a finite value > 0, naming its command-line option.
    pub fn validate(&self) -> Result<(), TwoRateError> {
        for (option, value) in [
            ("--deflection-limit", self.deflection_rad),
            ("--speed-limit", self.motor_speed_rad_s),
        ] {
            if let Some(value) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(TwoRateError::Limit { option, value });
            }
        }
        Ok(())
    }

    /// True when no limit is set.
    pub fn is_empty(&self) -> bool {
        self.deflection_rad.is_none() && self.motor_speed_rad_s.is_none()
    }

    /// Adds the limits that are set to `problem`, tightened by [`LIMIT_MARGIN`] and divided
    /// by their limit (|θm/R − q|/(0.95 D) ≤ 1, |ωm|/(0.95 ω_max) ≤ 1): one penalty ρ then
    /// weighs both alike whatever their units.
    pub fn apply<D: Dynamics<4, 1>, C: Cost<4, 1>>(
        &self,
        mut problem: Problem<D, C, 4, 1>,
    ) -> Problem<D, C, 4, 1> {
        let scale = 1.0 / (1.0 - LIMIT_MARGIN);
        let row = |c: [f64; 4]| {
            (
                SVector::from(c) * scale,
                SVector::<f64, 1>::zeros(),
                -1.0,
                1.0,
            )
        };
        if let Some(limit) = self.deflection_rad {
            let r = self.reduction;
            problem = problem.with_constraint(
                "spring deflection",
                Knots::States,
                LinearRows::inequalities(&[row([1.0 / (r * limit), 0.0, -1.0 / limit, 0.0])]),
            );
        }
        if let Some(limit) = self.motor_speed_rad_s {
            problem = problem.with_constraint(
                "motor speed",
                Knots::States,
                LinearRows::inequalities(&[row([0.0, 1.0 / limit, 0.0, 0.0])]),
            );
        }
        problem
    }
}
