//! The DDP / iLQR solver: Tassa's control-limited DDP (ICRA 2014) with the paper's backward
//! pass (eq. 9–17), the iLQG regularisation schedule and a backtracking line search.

use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use sinew_costs::{Cost, CostDerivatives, TerminalDerivatives};
use sinew_dynamics::{all_finite, Dynamics, Linearization};

use crate::augmented::{shift_blocks, AugmentedLagrangian};
use crate::linear_qp::LinearQp;
use crate::{IterationLog, Options, Problem, ProblemError, Quantity, Solution, SolveError, Status};

/// Outer iterations at the largest penalty without progress before a problem is declared
/// infeasible.
const STALLED_OUTER_ITERATIONS: usize = 5;

/// How the controls of a solve are initialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WarmStart<'a, const NU: usize> {
    /// u = 0 (clamped into the bounds).
    Zeros,
    /// The controls of the previous solve (zeros before the first one).
    Previous,
    /// These controls (T of them, clamped into the bounds).
    Controls(&'a [SVector<f64, NU>]),
}

/// The outcome of one backward pass.
pub(crate) enum BackwardPass {
    Done {
        expected: [f64; 2],
        gradient_norm: f64,
    },
    /// Q_uu not positive definite, or the stage QP failed, at this knot.
    Failed,
}

/// A DDP / iLQR solver that owns its problem and every buffer it needs.
///
/// [`Solver::new`] allocates once; [`Solver::solve`] then runs without heap allocation on
/// problems with box bounds only (general linear constraints go through clarabel, which
/// allocates).
///
/// ```
/// use sinew_ddp::{ControlBounds, Options, Problem, Solver, WarmStart};
/// use sinew_costs::QuadraticCost;
/// use sinew_dynamics::{models::Unicycle, SMatrix, SVector};
///
/// // crocoddyl's unicycle towards the origin, T = 20.
/// let cost = QuadraticCost::new(SMatrix::<f64, 3, 3>::identity() * 100.0, SMatrix::<f64, 2, 2>::identity())
///     .with_terminal(SMatrix::identity() * 100.0, SVector::zeros());
/// let problem = Problem::new(Unicycle::default(), cost, 20);
/// let mut solver = Solver::new(problem, Options::default()).unwrap();
/// let solution = solver.solve(&SVector::from([-1.0, -1.0, 1.0]), WarmStart::Zeros).unwrap();
/// assert!(solution.converged());
/// assert!((solution.cost - 249.5608979).abs() < 1e-4);
/// ```
pub struct Solver<D, C, const NX: usize, const NU: usize> {
    pub(crate) problem: Problem<D, C, NX, NU>,
    pub(crate) options: Options,
    pub(crate) solution: Solution<NX, NU>,
    pub(crate) x_trial: Vec<SVector<f64, NX>>,
    pub(crate) u_trial: Vec<SVector<f64, NU>>,
    pub(crate) feedforward_work: Vec<SVector<f64, NU>>,
    pub(crate) gains_work: Vec<SMatrix<f64, NU, NX>>,
    pub(crate) linearizations: Vec<Linearization<NX, NU>>,
    pub(crate) cost_derivatives: Vec<CostDerivatives<NX, NU>>,
    pub(crate) terminal_derivatives: TerminalDerivatives<NX>,
    pub(crate) linear_qp: Option<LinearQp<NU>>,
    pub(crate) augmented: Option<AugmentedLagrangian<NX, NU>>,
    /// J of the current trajectory without constraint terms (solution.cost holds the merit
    /// J + Σφ while iterating).
    pub(crate) plain_cost: f64,
    pub(crate) plain_cost_trial: f64,
    pub(crate) derivatives_stale: bool,
    /// True when solution.feedforward/gains come from an unregularised backward pass at the
    /// current trajectory.
    pub(crate) policy_fresh: bool,
    pub(crate) lambda: f64,
    pub(crate) lambda_change: f64,
    /// Set by `Mpc` after its full solve: warm-started solves keep ρ as it is.
    pub(crate) fixed_penalty: bool,
}

impl<D, C, const NX: usize, const NU: usize> Solver<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// Validates the problem and options and allocates every buffer.
    pub fn new(problem: Problem<D, C, NX, NU>, options: Options) -> Result<Self, ProblemError> {
        problem.validate()?;
        options.validate()?;
        let t = problem.horizon;
        let linear_qp = (!problem.constraints.is_empty())
            .then(|| LinearQp::new(&problem.bounds, &problem.constraints));
        let augmented = (!problem.path_constraints.is_empty())
            .then(|| AugmentedLagrangian::new(&problem.path_constraints, t));
        let rows = augmented.as_ref().map_or(0, |a| a.rows);
        Ok(Self {
            solution: Solution::with_capacity(t, options.max_iterations, rows),
            x_trial: vec![SVector::zeros(); t + 1],
            u_trial: vec![SVector::zeros(); t],
            feedforward_work: vec![SVector::zeros(); t],
            gains_work: vec![SMatrix::zeros(); t],
            linearizations: vec![Linearization::default(); t],
            cost_derivatives: vec![CostDerivatives::default(); t],
            terminal_derivatives: TerminalDerivatives::default(),
            linear_qp,
            augmented,
            plain_cost: f64::NAN,
            plain_cost_trial: f64::NAN,
            derivatives_stale: true,
            policy_fresh: false,
            lambda: options.regularization.initial,
            lambda_change: 1.0,
            fixed_penalty: false,
            problem,
            options,
        })
    }

    /// The problem.
    pub fn problem(&self) -> &Problem<D, C, NX, NU> {
        &self.problem
    }

    /// The problem, mutable: change references, disturbances or weights in place between
    /// solves (the horizon and constraint structure are fixed at construction).
    pub fn problem_mut(&mut self) -> &mut Problem<D, C, NX, NU> {
        &mut self.problem
    }

    /// The options.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Limits the iterations of the next solves to `iterations` (at least 1, at most the
    /// `max_iterations` the solver was built with, which sized the log).
    pub fn set_iteration_limit(&mut self, iterations: usize) {
        let capacity = self.solution.log.capacity().saturating_sub(1).max(1);
        self.options.max_iterations = iterations.clamp(1, capacity);
    }

    /// Sets the wall-time budget of the next solves (`None`: no limit).
    pub fn set_time_budget(&mut self, budget: Option<std::time::Duration>) {
        self.options.time_budget = budget;
    }

    /// The solution, mutable, for receding-horizon shifting inside the crate.
    pub(crate) fn solution_mut(&mut self) -> &mut Solution<NX, NU> {
        &mut self.solution
    }

    /// The last solution: after an error, the last valid trajectory.
    pub fn solution(&self) -> &Solution<NX, NU> {
        &self.solution
    }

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

    /// The outer loop: inner DDP solves on J + Σφ, each followed by the multiplier update
    /// λ ← μ and ρ ← min(φρ, ρ_max), until the violation is below the tolerance.
    fn augmented_lagrangian(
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
            self.derivatives_stale = true;
            self.policy_fresh = false;
            // An MPC tick updates λ once per trajectory it holds.
            if status == Status::MaxIterations || self.fixed_penalty {
                return Ok(());
            }
        }
    }

    /// DDP iterations on the current trajectory until a stopping test, the iteration limit
    /// (counted over the whole solve) or the time budget; sets `solution.status`.
    fn iterate(&mut self, x0: &SVector<f64, NX>, started: Instant) -> Result<(), SolveError> {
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
            let (expected, gradient_norm) = loop {
                match self.backward_pass() {
                    Ok(BackwardPass::Done {
                        expected,
                        gradient_norm,
                    }) => break (Some(expected), gradient_norm),
                    Ok(BackwardPass::Failed) => {
                        failures += 1;
                        self.increase_regularization();
                        if self.lambda > regularization.max {
                            break (None, f64::NAN);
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
                break;
            };
            std::mem::swap(&mut self.solution.feedforward, &mut self.feedforward_work);
            std::mem::swap(&mut self.solution.gains, &mut self.gains_work);
            self.policy_fresh = self.lambda == 0.0;

            // Stopping tests on the step itself, trusted only when λ is small. Both are
            // horizon-independent: the largest feedforward over the knots, and the expected
            // reduction per knot.
            if self.lambda < 1e-5 {
                // A step that is small against u can still carry a violation that matters
                // (the penalty grows); with constraints only the expected reduction stops.
                if self.augmented.is_none() && gradient_norm < self.options.tolerance_gradient {
                    self.decrease_regularization();
                    self.solution.status = Status::ConvergedGradient;
                    self.push_log(entry, started);
                    break;
                }
                let per_knot = -(expected[0] + expected[1]) / self.problem.horizon as f64;
                if per_knot < self.options.tolerance_expected_reduction {
                    self.solution.status = Status::ConvergedExpectedReduction;
                    self.push_log(entry, started);
                    break;
                }
            }

            // Backtracking line search on the ratio of actual to expected reduction.
            let mut accepted = None;
            for index in 0..self.options.step_lengths.len() {
                let alpha = self.options.step_lengths[index];
                let Some(trial_cost) = self.trial_rollout(x0, alpha) else {
                    continue;
                };
                let actual = self.solution.cost - trial_cost;
                let predicted = -alpha * (expected[0] + alpha * expected[1]);
                let ratio = if predicted > 0.0 {
                    actual / predicted
                } else {
                    actual.signum()
                };
                // Below the cost's round-off the comparison says nothing: trust the model.
                let round_off = 1e-12 * self.solution.cost.abs().max(1.0);
                let within_round_off = predicted.abs() <= round_off && actual >= -round_off;
                if ratio > self.options.min_reduction_ratio || within_round_off {
                    accepted = Some((alpha, trial_cost, actual, predicted));
                    break;
                }
            }

            match accepted {
                Some((alpha, trial_cost, actual, predicted)) => {
                    self.decrease_regularization();
                    std::mem::swap(&mut self.solution.x, &mut self.x_trial);
                    std::mem::swap(&mut self.solution.u, &mut self.u_trial);
                    if let Some(al) = &mut self.augmented {
                        std::mem::swap(&mut self.solution.constraint_values, &mut al.values_trial);
                    }
                    self.solution.cost = trial_cost;
                    self.plain_cost = self.plain_cost_trial;
                    self.derivatives_stale = true;
                    self.policy_fresh = false;
                    entry.cost = trial_cost;
                    entry.step_length = alpha;
                    entry.actual_reduction = actual;
                    entry.expected_reduction = predicted;
                    self.push_log(entry, started);
                    // With constraints a small cost change can still move the violation (a
                    // large penalty makes the merit flat in the cost): only the step tests stop.
                    if self.augmented.is_none() && actual < self.options.tolerance_cost {
                        self.solution.status = Status::ConvergedCost;
                        break;
                    }
                }
                None => {
                    self.increase_regularization();
                    self.push_log(entry, started);
                    if self.lambda > regularization.max {
                        self.solution.status = Status::RegularizationLimit;
                        break;
                    }
                }
            }
        }
        Ok(())
    }

    /// Recomputes k and K at the returned trajectory without regularisation, so that the
    /// published policy is the Riccati policy of that trajectory (falls back to the current λ
    /// if Q_uu is not positive definite there).
    fn refresh_policy(&mut self, derivatives_stale: bool) -> Result<(), SolveError> {
        if derivatives_stale {
            if let Err(error) = self.compute_derivatives() {
                self.solution.status = Status::NumericalError;
                return Err(error);
            }
        }
        let lambda = self.lambda;
        for trial in [0.0, lambda] {
            self.lambda = trial;
            let pass = self.backward_pass().inspect_err(|_| {
                self.solution.status = Status::NumericalError;
            })?;
            if let BackwardPass::Done { .. } = pass {
                std::mem::swap(&mut self.solution.feedforward, &mut self.feedforward_work);
                std::mem::swap(&mut self.solution.gains, &mut self.gains_work);
                break;
            }
        }
        self.lambda = lambda;
        Ok(())
    }

    fn push_log(&mut self, mut entry: IterationLog, started: Instant) {
        entry.elapsed_s = started.elapsed().as_secs_f64();
        // Capacity is max_iterations + 1: this never reallocates.
        if self.solution.log.len() < self.solution.log.capacity() {
            self.solution.log.push(entry);
        }
    }

    /// λ ← max(λ·dλ, λ_min) with dλ ← max(dλ·factor, factor) (iLQG).
    fn increase_regularization(&mut self) {
        let r = &self.options.regularization;
        self.lambda_change = (self.lambda_change * r.factor).max(r.factor);
        self.lambda = (self.lambda * self.lambda_change).max(r.min);
    }

    /// dλ ← min(dλ/factor, 1/factor), λ ← λ·dλ, 0 below λ_min (iLQG).
    fn decrease_regularization(&mut self) {
        let r = &self.options.regularization;
        self.lambda_change = (self.lambda_change / r.factor).min(1.0 / r.factor);
        self.lambda *= self.lambda_change;
        if self.lambda <= r.min {
            self.lambda = 0.0;
        }
    }

    /// Rolls out the warm-start controls from x0 into the trial buffers, then adopts them.
    ///
    /// Without path constraints the first iteration's derivatives are taken along the way: the
    /// linearisation's f is the next state, so the rollout costs no extra model evaluation
    /// (with 4 sub-steps of semi-implicit Euler, 8 of the 16 per knot in an MPC tick). A
    /// non-finite derivative on the (finite, adopted) trajectory comes back as
    /// [`Linearized::NonFinite`], after the rollout's own errors, as when the derivatives were a
    /// separate pass.
    fn initial_rollout(
        &mut self,
        x0: &SVector<f64, NX>,
        warm_start: WarmStart<'_, NU>,
    ) -> Result<Linearized, SolveError> {
        let t = self.problem.horizon;
        match warm_start {
            WarmStart::Zeros => self.u_trial.iter_mut().for_each(|u| *u = SVector::zeros()),
            WarmStart::Previous => self.u_trial.copy_from_slice(&self.solution.u),
            WarmStart::Controls(controls) => {
                if controls.len() != t {
                    return Err(SolveError::WarmStartLength {
                        got: controls.len(),
                        expected: t,
                    });
                }
                for (knot, u) in controls.iter().enumerate() {
                    if let Some((index, &value)) =
                        u.iter().enumerate().find(|(_, v)| !v.is_finite())
                    {
                        return Err(SolveError::NonFiniteWarmStart { knot, index, value });
                    }
                }
                self.u_trial.copy_from_slice(controls);
            }
        }
        let problem = &self.problem;
        let linearize = self.augmented.is_none();
        let mut derivative_error = None;
        self.x_trial[0] = *x0;
        let mut cost = 0.0;
        for k in 0..t {
            let u = problem.bounds.clamp(&self.u_trial[k]);
            let u = match &self.linear_qp {
                Some(qp) => qp.project_feasible(&u),
                None => u,
            };
            self.u_trial[k] = u;
            let x = self.x_trial[k];
            let l = problem.cost.running(problem.start_knot + k, &x, &u);
            if !l.is_finite() {
                return Err(non_finite(k, Quantity::RunningCost, "initial rollout"));
            }
            cost += l;
            let next = if linearize {
                let lin = &mut self.linearizations[k];
                problem.dynamics.linearize(&x, &u, lin);
                let cd = &mut self.cost_derivatives[k];
                problem
                    .cost
                    .running_derivatives(problem.start_knot + k, &x, &u, cd);
                if derivative_error.is_none() {
                    derivative_error = derivatives_error(k, lin, cd);
                }
                lin.f
            } else {
                problem.dynamics.step(&x, &u)
            };
            if !next.iter().all(|v| v.is_finite()) {
                return Err(non_finite(k, Quantity::State, "initial rollout"));
            }
            self.x_trial[k + 1] = next;
        }
        let terminal = problem
            .cost
            .terminal(problem.start_knot + t, &self.x_trial[t]);
        if !terminal.is_finite() {
            return Err(non_finite(t, Quantity::TerminalCost, "initial rollout"));
        }
        if linearize {
            let td = &mut self.terminal_derivatives;
            problem
                .cost
                .terminal_derivatives(problem.start_knot + t, &self.x_trial[t], td);
            if derivative_error.is_none() && !td.is_finite() {
                derivative_error = Some(non_finite(
                    t,
                    Quantity::TerminalCostDerivatives,
                    "derivatives",
                ));
            }
        }
        let plain = cost + terminal;
        let penalty = self.trial_penalty();
        if let Some(al) = &mut self.augmented {
            std::mem::swap(&mut self.solution.constraint_values, &mut al.values_trial);
        }
        std::mem::swap(&mut self.solution.x, &mut self.x_trial);
        std::mem::swap(&mut self.solution.u, &mut self.u_trial);
        self.plain_cost = plain;
        self.solution.cost = plain + penalty;
        Ok(match derivative_error {
            _ if !linearize => Linearized::No,
            Some(error) => Linearized::NonFinite(error),
            None => Linearized::Yes,
        })
    }

    /// f_x, f_u and the cost derivatives along the current trajectory.
    pub fn compute_derivatives(&mut self) -> Result<(), SolveError> {
        let problem = &self.problem;
        let (x, u) = (&self.solution.x, &self.solution.u);
        for k in 0..problem.horizon {
            let lin = &mut self.linearizations[k];
            problem.dynamics.linearize(&x[k], &u[k], lin);
            if !lin.is_finite() {
                return Err(non_finite(k, Quantity::DynamicsDerivatives, "derivatives"));
            }
            let cd = &mut self.cost_derivatives[k];
            problem
                .cost
                .running_derivatives(problem.start_knot + k, &x[k], &u[k], cd);
            if let Some(al) = &mut self.augmented {
                let block = k * al.rows..(k + 1) * al.rows;
                let finite = al.add_running_derivatives(
                    &problem.path_constraints,
                    problem.horizon,
                    k,
                    &x[k],
                    &u[k],
                    &mut self.solution.constraint_values[block.clone()],
                    &self.solution.multipliers[block],
                    cd,
                );
                if !finite {
                    return Err(non_finite(k, Quantity::Constraint, "derivatives"));
                }
            }
            if !cost_derivatives_finite(cd) {
                return Err(non_finite(
                    k,
                    Quantity::RunningCostDerivatives,
                    "derivatives",
                ));
            }
        }
        let t = problem.horizon;
        problem.cost.terminal_derivatives(
            problem.start_knot + t,
            &x[t],
            &mut self.terminal_derivatives,
        );
        if let Some(al) = &mut self.augmented {
            let block = t * al.rows..(t + 1) * al.rows;
            let finite = al.add_terminal_derivatives(
                &problem.path_constraints,
                t,
                &x[t],
                &mut self.solution.constraint_values[block.clone()],
                &self.solution.multipliers[block],
                &mut self.terminal_derivatives,
            );
            if !finite {
                return Err(non_finite(t, Quantity::Constraint, "derivatives"));
            }
        }
        if !self.terminal_derivatives.is_finite() {
            return Err(non_finite(
                t,
                Quantity::TerminalCostDerivatives,
                "derivatives",
            ));
        }
        Ok(())
    }

    /// One backward pass about the current trajectory with the current λ (paper eq. 9–17).
    /// Public for benchmarking; [`Solver::solve`] drives it.
    #[doc(hidden)]
    pub fn bench_backward_pass(&mut self) -> Result<bool, SolveError> {
        Ok(matches!(self.backward_pass()?, BackwardPass::Done { .. }))
    }

    /// Rolls out u = u + α·k + K(x_trial − x) into the trial buffers; `None` if it turns
    /// non-finite. Controls are clamped to the box (and kept inside general constraints).
    fn trial_rollout(&mut self, x0: &SVector<f64, NX>, alpha: f64) -> Option<f64> {
        let problem = &self.problem;
        let s = &self.solution;
        let t = problem.horizon;
        self.x_trial[0] = *x0;
        let mut cost = 0.0;
        for k in 0..t {
            let x = self.x_trial[k];
            let feedback = s.gains[k] * (x - s.x[k]);
            let u = match &self.linear_qp {
                Some(qp) => qp.feasible_update(&s.u[k], &(s.feedforward[k] * alpha), &feedback),
                None => problem
                    .bounds
                    .clamp(&(s.u[k] + s.feedforward[k] * alpha + feedback)),
            };
            self.u_trial[k] = u;
            cost += problem.cost.running(problem.start_knot + k, &x, &u);
            let next = problem.dynamics.step(&x, &u);
            if !(cost.is_finite() && next.iter().all(|v| v.is_finite())) {
                return None;
            }
            self.x_trial[k + 1] = next;
        }
        cost += problem
            .cost
            .terminal(problem.start_knot + t, &self.x_trial[t]);
        if !cost.is_finite() {
            return None;
        }
        self.plain_cost_trial = cost;
        let merit = cost + self.trial_penalty();
        merit.is_finite().then_some(merit)
    }

    /// Evaluates the path and terminal constraints along the trial trajectory into the
    /// workspace and returns Σφ under the current multipliers (0 without constraints).
    fn trial_penalty(&mut self) -> f64 {
        let Some(al) = &mut self.augmented else {
            return 0.0;
        };
        let constraints = &self.problem.path_constraints;
        let t = self.problem.horizon;
        let rows = al.rows;
        let mut values = std::mem::take(&mut al.values_trial);
        let mut total = 0.0;
        for k in 0..=t {
            let block = k * rows..(k + 1) * rows;
            let u = if k < t {
                self.u_trial[k]
            } else {
                SVector::zeros()
            };
            al.evaluate_knot(
                constraints,
                t,
                k,
                &self.x_trial[k],
                &u,
                &mut values[block.clone()],
            );
            total += al.penalty_of(
                constraints,
                &values[block.clone()],
                &self.solution.multipliers[block],
            );
        }
        al.values_trial = values;
        total
    }

    /// Holds ρ at `penalty` for the following warm-started solves (until a cold start).
    pub(crate) fn fix_constraint_penalty(&mut self, penalty: f64) {
        if let Some(al) = &mut self.augmented {
            al.penalty = penalty;
            self.fixed_penalty = true;
        }
    }

    /// Moves the constraint values and multipliers `knots` forward like the trajectory
    /// (receding horizon); rows that do not apply at their new knot get λ = 0.
    pub(crate) fn shift_constraints(&mut self, knots: usize) {
        let Some(al) = &self.augmented else { return };
        let t = self.problem.horizon;
        let s = &mut self.solution;
        shift_blocks(&mut s.multipliers, al.rows, t, knots);
        shift_blocks(&mut s.constraint_values, al.rows, t, knots);
        al.mask_multipliers(&self.problem.path_constraints, t, &mut s.multipliers);
    }
}

/// [`CostDerivatives::is_finite`] without a branch per entry.
#[inline]
fn cost_derivatives_finite<const NX: usize, const NU: usize>(cd: &CostDerivatives<NX, NU>) -> bool {
    all_finite(&[
        std::slice::from_ref(&cd.value),
        cd.l_x.as_slice(),
        cd.l_u.as_slice(),
        cd.l_xx.as_slice(),
        cd.l_uu.as_slice(),
        cd.l_ux.as_slice(),
    ])
}

/// Whether [`Solver::initial_rollout`] left the first iteration's derivatives in place.
enum Linearized {
    /// Yes: f_x, f_u and the cost's derivatives along the adopted trajectory.
    Yes,
    /// No (path constraints: their values and derivatives come with the derivative pass).
    No,
    /// Taken, but not finite: the error the derivative pass reports.
    NonFinite(SolveError),
}

/// The derivative pass's error for a non-finite linearisation or running-cost derivative at
/// knot `k` (without constraint terms), if any.
fn derivatives_error<const NX: usize, const NU: usize>(
    k: usize,
    lin: &Linearization<NX, NU>,
    cd: &CostDerivatives<NX, NU>,
) -> Option<SolveError> {
    if !lin.is_finite() {
        Some(non_finite(k, Quantity::DynamicsDerivatives, "derivatives"))
    } else if !cost_derivatives_finite(cd) {
        Some(non_finite(
            k,
            Quantity::RunningCostDerivatives,
            "derivatives",
        ))
    } else {
        None
    }
}

pub(crate) fn non_finite(knot: usize, quantity: Quantity, phase: &'static str) -> SolveError {
    SolveError::NonFinite {
        knot,
        quantity,
        phase,
    }
}
