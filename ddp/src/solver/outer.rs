//! The augmented-Lagrangian outer loop around the DDP iterations, for path and terminal
//! constraints g(x, u) ≤ 0, h(x, u) = 0.

use std::time::Instant;

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::state::Solver;
use crate::{SolveError, Status};

/// Outer iterations at the largest penalty without progress before a problem is declared
/// infeasible.
const STALLED_OUTER_ITERATIONS: usize = 5;

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// The outer loop: inner DDP solves on J + Σφ, each followed by the multiplier update
    /// λ ← μ and ρ ← min(φρ, ρ_max), until the violation is below the tolerance.
    pub(super) fn augmented_lagrangian(
        &mut self,
        x0: &SVector<f64, NX>,
        started: Instant,
    ) -> Result<(), SolveError> {
        let settings = self.options.constraints;
        let mut least_violation = f64::INFINITY;
        let mut previous_violation = f64::INFINITY;
        let mut stalled = 0;
        loop {
            self.iterate(x0, started)?;
            let Some(al) = &mut self.augmented else {
                return Ok(());
            };
            let constraints = &self.problem.path_constraints;
            let (violation, knot, index, row) =
                al.max_violation(constraints, &self.solution.constraint_values);
            let status = self.solution.status;
            if !(status.converged() || status == Status::MaxIterations) {
                return Ok(());
            }
            if violation <= settings.tolerance {
                // μ = λ + ρc are the multipliers for which the held trajectory is stationary.
                al.update_multipliers(
                    constraints,
                    &self.solution.constraint_values,
                    &mut self.solution.multipliers,
                );
                return Ok(());
            }
            // Infeasible: at the largest penalty the least violation seen has not improved by
            // 1 % for STALLED_OUTER_ITERATIONS outer iterations.
            if violation < 0.99 * least_violation {
                least_violation = violation;
                stalled = 0;
            } else if al.penalty >= settings.penalty_max {
                stalled += 1;
            }
            if status.converged() && stalled >= STALLED_OUTER_ITERATIONS {
                return Err(SolveError::Infeasible {
                    constraint: constraints[index].name.clone(),
                    row,
                    knot,
                    max_violation: violation,
                    penalty: al.penalty,
                });
            }
            al.update_multipliers(
                constraints,
                &self.solution.constraint_values,
                &mut self.solution.multipliers,
            );
            // An inner solve cut short by the iteration limit (an MPC tick) only moves λ: the
            // penalty would otherwise grow every tick. A violation cut by `violation_decrease`
            // keeps ρ too: the multiplier update is doing the work.
            let multipliers_working = previous_violation.is_finite()
                && violation <= settings.violation_decrease * previous_violation;
            if status.converged() && !self.fixed_penalty && !multipliers_working {
                al.penalty = (al.penalty * settings.penalty_factor).min(settings.penalty_max);
            }
            previous_violation = violation;
            self.derivatives_stale = true;
            self.policy_fresh = false;
            // An MPC tick updates λ once per trajectory it holds; the solve then reports the
            // cost without constraint terms, so the merit under the new λ is not needed.
            if status == Status::MaxIterations || self.fixed_penalty {
                return Ok(());
            }
            // The merit of the held trajectory under the new λ and ρ.
            let rows = al.rows;
            let mut merit = self.plain_cost;
            for k in 0..=self.problem.horizon {
                let block = k * rows..(k + 1) * rows;
                merit += al.penalty_of(
                    constraints,
                    &self.solution.constraint_values[block.clone()],
                    &self.solution.multipliers[block],
                );
            }
            self.solution.cost = merit;
        }
    }
}
