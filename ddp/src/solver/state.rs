//! The solver's state: the problem, the options, the solution and every work buffer,
//! allocated once at construction, and the accessors of the public API.

use nalgebra::{SMatrix, SVector};
use sinew_costs::{Cost, CostDerivatives, TerminalDerivatives};
use sinew_dynamics::{Dynamics, Linearization};

use crate::augmented::{shift_blocks, AugmentedLagrangian};
use crate::linear_qp::LinearQp;
use crate::{Options, Problem, ProblemError, Solution};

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
    /// A second trial trajectory: a carried tick's full step while its reference is rolled out.
    pub(crate) x_spare: Vec<SVector<f64, NX>>,
    pub(crate) u_spare: Vec<SVector<f64, NU>>,
    pub(crate) feedforward_work: Vec<SVector<f64, NU>>,
    pub(crate) gains_work: Vec<SMatrix<f64, NU, NX>>,
    pub(crate) linearizations: Vec<Linearization<NX, NU>>,
    pub(crate) cost_derivatives: Vec<CostDerivatives<NX, NU>>,
    pub(crate) terminal_derivatives: TerminalDerivatives<NX>,
    /// Knot k's entries of `linearizations` and `cost_derivatives` are at index
    /// (k + offset) mod T: a receding-horizon shift moves the offset instead of the entries.
    pub(crate) derivative_offset: usize,
    /// The derivatives a linearising trial rollout takes along its trajectory, adopted with it.
    pub(crate) linearizations_trial: Vec<Linearization<NX, NU>>,
    pub(crate) cost_derivatives_trial: Vec<CostDerivatives<NX, NU>>,
    pub(crate) terminal_derivatives_trial: TerminalDerivatives<NX>,
    /// The line search's rollouts take the derivatives along the way (set for an MPC tick).
    pub(crate) linearize_trials: bool,
    /// The last trial rollout left finite derivatives of its trajectory in the trial buffers.
    pub(crate) trial_linearized: bool,
    /// x0 − x̄_0 while the first iteration of a carried tick has yet to close it.
    pub(crate) initial_gap: Option<SVector<f64, NX>>,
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
            x_spare: vec![SVector::zeros(); t + 1],
            u_spare: vec![SVector::zeros(); t],
            feedforward_work: vec![SVector::zeros(); t],
            gains_work: vec![SMatrix::zeros(); t],
            linearizations: vec![Linearization::default(); t],
            cost_derivatives: vec![CostDerivatives::default(); t],
            terminal_derivatives: TerminalDerivatives::default(),
            derivative_offset: 0,
            linearizations_trial: vec![Linearization::default(); t],
            cost_derivatives_trial: vec![CostDerivatives::default(); t],
            terminal_derivatives_trial: TerminalDerivatives::default(),
            linearize_trials: false,
            trial_linearized: false,
            initial_gap: None,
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

    /// The index of knot `k`'s derivatives (k < T).
    #[inline(always)]
    pub(crate) fn derivative_index(&self, k: usize) -> usize {
        let index = k + self.derivative_offset;
        if index >= self.problem.horizon {
            index - self.problem.horizon
        } else {
            index
        }
    }

    /// The problem.
    pub fn problem(&self) -> &Problem<D, C, NX, NU> {
        &self.problem
    }

    /// The problem, mutable: change references, disturbances or weights in place between
    /// solves (the horizon and constraint structure are fixed at construction).
    pub fn problem_mut(&mut self) -> &mut Problem<D, C, NX, NU> {
        // The held derivatives may no longer be the problem's.
        self.derivatives_stale = true;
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
