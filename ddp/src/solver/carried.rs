//! The MPC tick on carried derivatives (a real-time iteration): the previous tick's accepted
//! step took f_x, f_u and the cost's derivatives along its trajectory; shifted with it, they
//! serve the next tick's backward pass, and that tick's line search starts from the new state
//! estimate x0, its gains closing the gap x0 − x̄_0. The tick then rolls the model out once
//! instead of twice.

use std::time::Instant;

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use super::backward::KnotZeroValue;
use super::derivatives::non_finite_derivatives;
use super::line_search::AcceptedStep;
use super::rollout::{Linearized, WarmStart};
use super::state::Solver;
use crate::{IterationLog, Solution, SolveError, Status};

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// Whether the held derivatives are those of the held trajectory, so that
    /// [`solve_carried`](Solver::solve_carried) may start from them.
    pub(crate) fn derivatives_carried(&self) -> bool {
        !self.derivatives_stale && self.augmented.is_none()
    }

    /// Moves the held derivatives `knots` forward like the trajectory (call after the
    /// trajectory and the start knot moved) and takes them anew at the knots the shift repeated
    /// and at the terminal knot, whose absolute knots changed; the states after the repeated
    /// knots become the model's steps from them. Marks the derivatives stale when they are not
    /// carried or turn non-finite.
    pub(crate) fn shift_derivatives(&mut self, knots: usize) {
        if !self.derivatives_carried() {
            self.derivatives_stale = true;
            return;
        }
        let problem = &self.problem;
        let t = problem.horizon;
        let n = knots.min(t);
        self.derivative_offset = (self.derivative_offset + n) % t;
        for k in t - n..t {
            let index = self.derivative_index(k);
            let (x, u) = (&mut self.solution.x, &self.solution.u);
            let lin = &mut self.linearizations[index];
            problem.dynamics.linearize(&x[k], &u[k], lin);
            let cd = &mut self.cost_derivatives[index];
            problem
                .cost
                .running_derivatives(problem.start_knot + k, &x[k], &u[k], cd);
            if non_finite_derivatives(lin, cd).is_some() {
                self.derivatives_stale = true;
                return;
            }
            // The repeated knots' states follow from their controls: the held trajectory stays
            // a rollout (from x̄_0), which the backward pass's linear model takes it to be.
            x[k + 1] = lin.f;
        }
        let td = &mut self.terminal_derivatives;
        problem
            .cost
            .terminal_derivatives(problem.start_knot + t, &self.solution.x[t], td);
        if !td.is_finite() {
            self.derivatives_stale = true;
        }
    }

    /// A warm-started solve from `x0` on the held trajectory and its carried derivatives
    /// ([`derivatives_carried`](Solver::derivatives_carried)): the first backward pass runs on
    /// them and its line search rolls out from x0, taking the derivatives of the trajectory it
    /// produces; later iterations are the usual ones. The held trajectory ends as a rollout
    /// from x0 whatever the line search decides: a rejected first step holds the policy's
    /// rollout at α = 0, u = ū + K(x − x̄).
    pub(crate) fn solve_carried(
        &mut self,
        x0: &SVector<f64, NX>,
    ) -> Result<&Solution<NX, NU>, SolveError> {
        let started = Instant::now();
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SolveError::NonFiniteInitialState { index, value });
        }
        self.lambda = self.options.regularization.initial;
        self.lambda_change = 1.0;
        self.solution.log.clear();
        self.solution.iterations = 0;
        self.policy_fresh = false;
        // The cost of the held points (the shifted tail's knots included), which the gap's
        // terms extend to a trajectory from x0.
        let held: f64 = self.cost_derivatives.iter().map(|c| c.value).sum();
        self.plain_cost = held + self.terminal_derivatives.value;
        self.solution.cost = self.plain_cost;
        self.initial_gap = Some(x0 - self.solution.x[0]);
        let mut result = self.iterate(x0, started);
        self.initial_gap = None;
        if result.is_ok() && self.options.exact_policy && !self.policy_fresh {
            result = self.refresh_policy(self.derivatives_stale);
        }
        if self.plain_cost.is_finite() {
            self.solution.cost = self.plain_cost;
        }
        if let Err(error) = result {
            self.derivatives_stale = true;
            return Err(error);
        }
        Ok(&self.solution)
    }

    /// The merit the first step of a carried tick is measured against and the gap's term of
    /// its expected reduction: with δ = `gap`, the held points' cost J̄ extended to the
    /// policy's rollout at step length 0 from x̄_0 + δ, J̄ + v₀·δ + ½δᵀV_xx δ, and (v − v₀)·δ,
    /// what the step adds to the gradient v₀ (the reduction's coefficient of α: the cost of
    /// step length α is then the reference − α·(expected₀ + (v − v₀)·δ + α·expected₁)).
    /// Exact, clamped knots included, for linear dynamics and a quadratic cost.
    pub(super) fn gap_reference(
        &self,
        gap: &SVector<f64, NX>,
        value: &KnotZeroValue<NX>,
    ) -> (f64, f64) {
        let reference =
            self.plain_cost + value.hold_v_x.dot(gap) + 0.5 * gap.dot(&(value.v_xx * gap));
        (reference, (value.v_x - value.hold_v_x).dot(gap))
    }

    /// The line search of a carried tick's first iteration. The full step is measured against
    /// the value model's [`gap_reference`](Solver::gap_reference); when the model rejects it
    /// (or it turns non-finite), against the true reference, the policy's rollout at step
    /// length 0 from x0 (without derivatives, into the spare buffers); when that rejects it
    /// too, the step-length-0 rollout is held and the shorter steps are tried from it. The gap
    /// is closed in every case but a non-finite step-length-0 rollout after a rejected step.
    pub(super) fn carried_line_search(
        &mut self,
        x0: &SVector<f64, NX>,
        expected: [f64; 2],
        gap: &SVector<f64, NX>,
        value: &KnotZeroValue<NX>,
        entry: &mut IterationLog,
    ) -> Option<AcceptedStep> {
        let (reference, gap_term) = self.gap_reference(gap, value);
        let alpha = self.options.step_lengths[0];
        let first = self.trial_rollout(x0, alpha);
        if let Some(merit) = first {
            self.solution.cost = reference;
            entry.cost = reference;
            if let Some(step) = self.judge(alpha, merit, [expected[0] + gap_term, expected[1]]) {
                self.initial_gap = None;
                return Some(step);
            }
        }
        let (first_plain, first_linearized) = (self.plain_cost_trial, self.trial_linearized);
        self.swap_spare();
        let linearize = std::mem::replace(&mut self.linearize_trials, false);
        let hold = self.trial_rollout(x0, 0.0);
        self.linearize_trials = linearize;
        let hold = match (hold, first) {
            (Some(hold), _) => hold,
            // Only the full step is finite from x0: it closes the gap.
            (None, Some(merit)) => {
                self.swap_spare();
                self.plain_cost_trial = first_plain;
                self.trial_linearized = first_linearized;
                self.initial_gap = None;
                return Some(AcceptedStep {
                    alpha,
                    merit,
                    actual: 0.0,
                    predicted: 0.0,
                });
            }
            (None, None) => return None,
        };
        self.initial_gap = None;
        self.solution.cost = hold;
        entry.cost = hold;
        if let Some(merit) = first {
            if let Some(step) = self.judge(alpha, merit, expected) {
                self.swap_spare();
                self.plain_cost_trial = first_plain;
                self.trial_linearized = first_linearized;
                return Some(step);
            }
        }
        self.adopt_trial(hold);
        self.line_search(x0, expected, 1)
    }

    /// Exchanges the trial trajectory with the spare buffers.
    fn swap_spare(&mut self) {
        std::mem::swap(&mut self.x_trial, &mut self.x_spare);
        std::mem::swap(&mut self.u_trial, &mut self.u_spare);
    }

    /// After a carried tick's step tests passed: takes the (negligible) full step, so that the
    /// held trajectory starts at x0, and returns its merit. Nothing to do without a gap.
    pub(super) fn take_step_from(
        &mut self,
        x0: &SVector<f64, NX>,
    ) -> Result<Option<f64>, SolveError> {
        if self.initial_gap.is_none() {
            return Ok(None);
        }
        match self.trial_rollout(x0, self.options.step_lengths[0]) {
            Some(merit) => {
                self.initial_gap = None;
                self.adopt_trial(merit);
                Ok(Some(merit))
            }
            None => self.close_gap(x0).map(|_| None),
        }
    }

    /// After a carried tick's first step failed (rejected, or no backward pass): holds a
    /// rollout from x0 instead of the shifted trajectory, the policy's at step length 0, or if
    /// that turns non-finite the held controls' open-loop one (whose errors it returns).
    /// Nothing to do once the gap is closed.
    pub(super) fn close_gap(&mut self, x0: &SVector<f64, NX>) -> Result<(), SolveError> {
        if self.initial_gap.take().is_none() {
            return Ok(());
        }
        if let Some(merit) = self.trial_rollout(x0, 0.0) {
            self.adopt_trial(merit);
            return Ok(());
        }
        let linearized = self.initial_rollout(x0, WarmStart::Previous);
        self.policy_fresh = false;
        match linearized? {
            Linearized::Yes => self.derivatives_stale = false,
            Linearized::No => self.derivatives_stale = true,
            Linearized::NonFinite(error) => {
                self.derivatives_stale = true;
                self.solution.status = Status::NumericalError;
                return Err(error);
            }
        }
        Ok(())
    }
}
