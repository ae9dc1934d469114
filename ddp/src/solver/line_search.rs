//! The backtracking line search on the ratio of actual to expected reduction, and the
//! adoption of the step it accepts.

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::state::Solver;

/// A step the line search accepted; its trajectory is in the trial buffers.
pub(super) struct AcceptedStep {
    /// Step length α.
    pub(super) alpha: f64,
    /// Merit J + Σφ of the trial trajectory.
    pub(super) merit: f64,
    /// Actual reduction of the merit.
    pub(super) actual: f64,
    /// Reduction the backward pass predicted for α.
    pub(super) predicted: f64,
}

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// Tries the step lengths in order from the one at index `first`, from x0 with the fresh
    /// policy and the backward pass's `expected` reduction terms; the first step
    /// [`judged`](Solver::judge) acceptable is accepted. `None` when none is.
    pub(super) fn line_search(
        &mut self,
        x0: &SVector<f64, NX>,
        expected: [f64; 2],
        first: usize,
    ) -> Option<AcceptedStep> {
        for index in first..self.options.step_lengths.len() {
            let alpha = self.options.step_lengths[index];
            let Some(merit) = self.trial_rollout(x0, alpha) else {
                continue;
            };
            if let Some(step) = self.judge(alpha, merit, expected) {
                return Some(step);
            }
        }
        None
    }

    /// The step of length `alpha` and merit `merit` if its reduction of the current merit
    /// passes the ratio test against −α·(expected[0] + α·expected[1]), or its change is below
    /// the cost's round-off.
    pub(super) fn judge(&self, alpha: f64, merit: f64, expected: [f64; 2]) -> Option<AcceptedStep> {
        let actual = self.solution.cost - merit;
        let predicted = -alpha * (expected[0] + alpha * expected[1]);
        let ratio = if predicted > 0.0 {
            actual / predicted
        } else {
            actual.signum()
        };
        // Below the cost's round-off the comparison says nothing: trust the model.
        let round_off = 1e-12 * self.solution.cost.abs().max(1.0);
        let within_round_off = predicted.abs() <= round_off && actual >= -round_off;
        (ratio > self.options.min_reduction_ratio || within_round_off).then_some(AcceptedStep {
            alpha,
            merit,
            actual,
            predicted,
        })
    }

    /// Makes the trial trajectory (and its constraint values) the current one, of merit
    /// `merit`: its policy is still to be computed, and its derivatives too unless the trial
    /// rollout took them.
    pub(super) fn adopt_trial(&mut self, merit: f64) {
        std::mem::swap(&mut self.solution.x, &mut self.x_trial);
        std::mem::swap(&mut self.solution.u, &mut self.u_trial);
        if let Some(al) = &mut self.augmented {
            std::mem::swap(&mut self.solution.constraint_values, &mut al.values_trial);
        }
        self.solution.cost = merit;
        self.plain_cost = self.plain_cost_trial;
        self.derivatives_stale = !self.trial_linearized;
        if self.trial_linearized {
            std::mem::swap(&mut self.linearizations, &mut self.linearizations_trial);
            self.derivative_offset = 0;
            std::mem::swap(&mut self.cost_derivatives, &mut self.cost_derivatives_trial);
            std::mem::swap(
                &mut self.terminal_derivatives,
                &mut self.terminal_derivatives_trial,
            );
            self.trial_linearized = false;
        }
        self.policy_fresh = false;
    }
}
