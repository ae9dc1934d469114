//! The stopping rule. Every test is horizon-independent: the largest feedforward over the
//! knots, the expected reduction per knot and the actual reduction of the cost.

use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::state::Solver;
use crate::Status;

/// λ below which the backward pass's step is trusted for the step tests.
const TRUSTED_REGULARIZATION: f64 = 1e-5;

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// The tests on the fresh step itself, before any line search: the status it converged
    /// with, if any. `expected` and `gradient_norm` are the backward pass's.
    pub(super) fn step_converged(&self, expected: [f64; 2], gradient_norm: f64) -> Option<Status> {
        if self.lambda < TRUSTED_REGULARIZATION {
            // A step that is small against u can still carry a violation that matters (the
            // penalty grows); with constraints only the expected reduction stops.
            if self.augmented.is_none() && gradient_norm < self.options.tolerance_gradient {
                return Some(Status::ConvergedGradient);
            }
            let per_knot = -(expected[0] + expected[1]) / self.problem.horizon as f64;
            if per_knot < self.options.tolerance_expected_reduction {
                return Some(Status::ConvergedExpectedReduction);
            }
        }
        None
    }

    /// The test on an accepted step's `actual` reduction of the cost.
    pub(super) fn cost_converged(&self, actual: f64) -> bool {
        // With constraints a small cost change can still move the violation (a large penalty
        // makes the merit flat in the cost): only the step tests stop.
        self.augmented.is_none() && actual < self.options.tolerance_cost
    }
}
