//! The iLQG regularisation schedule of the backward pass's λ: raised by a growing factor dλ on
//! a failed backward pass or a rejected step, lowered on an accepted step.

use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::state::Solver;

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// λ ← max(λ·dλ, λ_min) with dλ ← max(dλ·factor, factor) (iLQG).
    pub(super) fn increase_regularization(&mut self) {
        let r = &self.options.regularization;
        self.lambda_change = (self.lambda_change * r.factor).max(r.factor);
        self.lambda = (self.lambda * self.lambda_change).max(r.min);
    }

    /// dλ ← min(dλ/factor, 1/factor), λ ← λ·dλ, 0 below λ_min (iLQG).
    pub(super) fn decrease_regularization(&mut self) {
        let r = &self.options.regularization;
        self.lambda_change = (self.lambda_change / r.factor).min(1.0 / r.factor);
        self.lambda *= self.lambda_change;
        if self.lambda <= r.min {
            self.lambda = 0.0;
        }
    }
}
