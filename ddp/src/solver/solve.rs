//! The entry point of a solve: input checks, the initial rollout, the iterations (plain or
//! inside the augmented-Lagrangian loop) and the reported cost and violation.

use std::time::Instant;

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::rollout::{Linearized, WarmStart};
use super::state::Solver;
use crate::{Solution, SolveError, Status};

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// Solves from the initial state `x0`.
    ///
    /// Returns the solution (also kept in [`Solver::solution`]). Errors on a non-finite x0 or
    /// warm start, or when a model or cost evaluation along an accepted trajectory turns
    /// non-finite (the solution then keeps the last valid trajectory). A trial step of the
    /// line search that produces NaN is simply rejected.
    pub fn solve(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
    ) -> Result<&Solution<NX, NU>, SolveError> {
        let started = Instant::now();
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SolveError::NonFiniteInitialState { index, value });
        }
        if let Some(al) = &mut self.augmented {
            // A cold start forgets the multipliers; a warm one keeps them (Mpc shifts them).
            if !matches!(warm_start, WarmStart::Previous) {
                self.fixed_penalty = false;
                al.penalty = self.options.constraints.penalty_initial;
                self.solution.multipliers.iter_mut().for_each(|v| *v = 0.0);
            }
        }
        let result = self.solve_from(x0, warm_start, started);
        // Report J without constraint terms, and the violation, whatever happened.
        if self.plain_cost.is_finite() {
            self.solution.cost = self.plain_cost;
        }
        if let Some(al) = &self.augmented {
            let values = &self.solution.constraint_values;
            self.solution.max_violation =
                al.max_violation(&self.problem.path_constraints, values).0;
        }
        result?;
        Ok(&self.solution)
    }

    fn solve_from(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
        started: Instant,
    ) -> Result<(), SolveError> {
        let linearized = self.initial_rollout(x0, warm_start)?;
        let regularization = self.options.regularization;
        self.lambda = regularization.initial;
        self.lambda_change = 1.0;
        self.solution.log.clear();
        self.solution.iterations = 0;
        self.policy_fresh = false;
        match linearized {
            Linearized::Yes => self.derivatives_stale = false,
            Linearized::No => self.derivatives_stale = true,
            Linearized::NonFinite(error) => {
                self.derivatives_stale = true;
                self.solution.status = Status::NumericalError;
                return Err(error);
            }
        }

        if self.augmented.is_none() {
            self.iterate(x0, started)?;
        } else {
            self.augmented_lagrangian(x0, started)?;
        }
        if self.options.exact_policy && !self.policy_fresh {
            self.refresh_policy(self.derivatives_stale)?;
        }
        Ok(())
    }
}
