//! The DDP iterations on one merit function: derivatives, the backward pass under a rising λ,
//! the stopping tests, the line search, and the iteration log.

use std::time::Instant;

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::backward::{BackwardPass, KnotZeroValue};
use super::state::Solver;
use crate::{IterationLog, SolveError, Status};

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// DDP iterations on the current trajectory until a stopping test, the iteration limit
    /// (counted over the whole solve) or the time budget; sets `solution.status`.
    pub(super) fn iterate(
        &mut self,
        x0: &SVector<f64, NX>,
        started: Instant,
    ) -> Result<(), SolveError> {
        let regularization = self.options.regularization;
        self.solution.status = Status::MaxIterations;
        let first = self.solution.iterations + 1;
        for iteration in first..=self.options.max_iterations {
            if let Some(budget) = self.options.time_budget {
                if iteration > 1 && started.elapsed() >= budget {
                    self.solution.status = Status::TimeBudget;
                    break;
                }
            }
            if self.derivatives_stale {
                if let Err(error) = self.compute_derivatives() {
                    self.solution.status = Status::NumericalError;
                    return Err(error);
                }
                self.derivatives_stale = false;
            }
            self.solution.iterations = iteration;

            // Backward pass, raising λ until Q_uu is positive definite and the QPs succeed.
            let mut failures = 0;
            let (expected, gradient_norm, value) = loop {
                match self.backward_pass() {
                    Ok(BackwardPass::Done {
                        expected,
                        gradient_norm,
                        value,
                    }) => break (Some(expected), gradient_norm, value),
                    Ok(BackwardPass::Failed) => {
                        failures += 1;
                        self.increase_regularization();
                        if self.lambda > regularization.max {
                            break (None, f64::NAN, KnotZeroValue::zeros());
                        }
                    }
                    Err(error) => {
                        self.solution.status = Status::NumericalError;
                        return Err(error);
                    }
                }
            };
            let mut entry = IterationLog {
                iteration,
                cost: self.solution.cost,
                expected_reduction: 0.0,
                actual_reduction: 0.0,
                step_length: 0.0,
                regularization: self.lambda,
                gradient_norm,
                backward_pass_failures: failures,
                elapsed_s: 0.0,
            };
            let Some(expected) = expected else {
                self.solution.status = Status::RegularizationLimit;
                self.push_log(entry, started);
                self.close_gap(x0)?;
                break;
            };
            std::mem::swap(&mut self.solution.feedforward, &mut self.feedforward_work);
            std::mem::swap(&mut self.solution.gains, &mut self.gains_work);
            self.policy_fresh = self.lambda == 0.0;

            if let Some(status) = self.step_converged(expected, gradient_norm) {
                if status == Status::ConvergedGradient {
                    self.decrease_regularization();
                }
                // A carried tick's held trajectory starts at x̄_0: the negligible step starts it
                // at x0.
                if let Some(merit) = self.take_step_from(x0)? {
                    entry.cost = merit;
                    entry.step_length = self.options.step_lengths[0];
                }
                self.solution.status = status;
                self.push_log(entry, started);
                break;
            }

            let accepted = match self.initial_gap {
                Some(gap) => self.carried_line_search(x0, expected, &gap, &value, &mut entry),
                None => self.line_search(x0, expected, 0),
            };
            match accepted {
                Some(step) => {
                    self.decrease_regularization();
                    self.initial_gap = None;
                    self.adopt_trial(step.merit);
                    entry.cost = step.merit;
                    entry.step_length = step.alpha;
                    entry.actual_reduction = step.actual;
                    entry.expected_reduction = step.predicted;
                    self.push_log(entry, started);
                    if self.cost_converged(step.actual) {
                        self.solution.status = Status::ConvergedCost;
                        break;
                    }
                }
                None => {
                    self.increase_regularization();
                    self.push_log(entry, started);
                    self.close_gap(x0)?;
                    if self.lambda > regularization.max {
                        self.solution.status = Status::RegularizationLimit;
                        break;
                    }
                }
            }
        }
        Ok(())
    }

    /// Appends `entry`, stamped with the time since `started`, to the solution's log.
    fn push_log(&mut self, mut entry: IterationLog, started: Instant) {
        entry.elapsed_s = started.elapsed().as_secs_f64();
        // Capacity is max_iterations + 1: this never reallocates.
        if self.solution.log.len() < self.solution.log.capacity() {
            self.solution.log.push(entry);
        }
    }
}
