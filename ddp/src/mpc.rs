//! Receding-horizon (MPC) use of the solver: the paper's §3.3 upper layer.

use std::time::{Duration, Instant};

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::{Dynamics, TimeStep};

use crate::{Options, Problem, ProblemError, Solution, SolveError, Solver, Status, WarmStart};

/// What one [`Mpc::update`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcUpdate {
    /// Knots the horizon moved forward since the previous update.
    pub shifted_knots: usize,
    /// Solver iterations run.
    pub iterations: usize,
    /// How the solve ended (iteration or time limits are normal here).
    pub status: Status,
    /// Cost of the held trajectory.
    pub cost: f64,
    /// Wall time of the update (s).
    pub compute_s: f64,
}

/// How an [`Mpc`] tick gets the derivatives of its first iteration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TickScheme {
    /// The line search's rollouts take the derivatives of the trajectory they produce, and the
    /// next tick's first backward pass runs on those of the accepted one, shifted with it (the
    /// knots the shift repeats are linearised anew and rolled forward with the model, the
    /// terminal knot's derivatives taken at its new absolute knot). Its line search starts from
    /// the new state estimate with u = ū + α·k + K(x − x̄): the gains close the gap x̂ − x̄_0,
    /// and the full step is measured against the held points' cost extended to x̂ by the
    /// backward pass's value model, or, when that rejects it, against the true rollout at step
    /// length 0. One rollout per tick in most ticks (the real-time iteration of Diehl et
    /// al.). A tick after a full solve, an error or a change through
    /// [`Mpc::problem_mut`] takes the [`Rollout`](TickScheme::Rollout) path, and so does every
    /// tick with path constraints (their terms come with the derivative pass).
    #[default]
    Carried,
    /// Each tick first rolls out the shifted controls from the new state estimate, linearising
    /// along the way, then runs the backward pass and the line search: two rollouts per tick.
    Rollout,
}

/// A DDP running as model-predictive control.
///
/// It holds a valid (possibly suboptimal) trajectory at all times. Each [`update`](Mpc::update)
/// shifts it by the knots elapsed since the previous one, moves the problem's
/// [`start_knot`](Problem::start_knot) by as many (the cost reads its references at the
/// absolute knots the solver passes, so an owned, borrowed or wrapped cost moves along alike),
/// restarts from the latest state estimate and runs a bounded number of iterations (and
/// optionally a time budget); the first iteration's derivatives are carried from the previous
/// tick or taken along a rollout of the shifted controls ([`TickScheme`]). The knot period is the
/// dynamics' [`TimeStep`] (a [`Discretized`](sinew_dynamics::Discretized) model's `dt`). The
/// result, [`solution`](Mpc::solution) with knot 0 at time [`t0`](Mpc::t0), is the policy
/// u(t) = u*(t) + K(t)(x̂ − x*(t)) to publish. No heap allocation per update on problems with
/// box bounds.
///
/// ```
/// use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
/// use sinew_costs::TrackingCost;
/// use sinew_dynamics::{models::Pendulum, Discretized, Rk4, SMatrix, SVector};
///
/// // Hold a pendulum at 0.5 rad with a 50-knot horizon at 10 ms.
/// let cost = TrackingCost::new(
///     SMatrix::from_diagonal(&SVector::from([100.0, 1.0])),
///     SVector::from([0.5, 0.0]),
///     SMatrix::from_element(0.01),
///     SVector::<f64, 1>::zeros(),
/// );
/// let problem = Problem::new(Discretized::new(Pendulum::default(), Rk4, 0.01), cost, 50)
///     .with_bounds(ControlBounds::symmetric(SVector::from([20.0])));
/// let mut mpc = Mpc::new(problem, Options::default(), 2).unwrap(); // knots 10 ms apart
/// assert_eq!(mpc.dt(), 0.01);
/// mpc.initialize(0.0, &SVector::zeros()).unwrap();
/// let update = mpc.update(0.01, &SVector::from([0.01, 0.5])).unwrap();
/// assert_eq!(update.shifted_knots, 1);
/// assert!(mpc.solution().u[0][0] > 0.0); // pushes up towards 0.5 rad
/// ```
pub struct Mpc<D, C, const NX: usize, const NU: usize> {
    solver: Solver<D, C, NX, NU>,
    dt: f64,
    t0: f64,
    iterations_per_update: usize,
    initialized: bool,
    scheme: TickScheme,
}

impl<D, C, const NX: usize, const NU: usize> Mpc<D, C, NX, NU>
where
    D: Dynamics<NX, NU> + TimeStep,
    C: Cost<NX, NU>,
{
    /// An MPC whose knots are the dynamics' [`time_step`](TimeStep::time_step) apart, running
    /// at most `iterations_per_update` solver iterations per update; `options.max_iterations`
    /// bounds the first, full solve ([`initialize`](Mpc::initialize)).
    ///
    /// Errors: [`ProblemError::InvalidTimeStep`] when that step is not a positive finite
    /// number of seconds, and the problem's and options' errors of [`Solver::new`].
    pub fn new(
        problem: Problem<D, C, NX, NU>,
        options: Options,
        iterations_per_update: usize,
    ) -> Result<Self, ProblemError> {
        let dt = problem.dynamics().time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ProblemError::InvalidTimeStep { dt });
        }
        Ok(Self {
            solver: Solver::new(problem, options)?,
            dt,
            t0: 0.0,
            iterations_per_update: iterations_per_update.max(1),
            initialized: false,
            scheme: TickScheme::default(),
        })
    }
}

impl<D, C, const NX: usize, const NU: usize> Mpc<D, C, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    /// A full solve from `x0` at time `t0` (s) with zero initial controls: the trajectory every
    /// later update refines. Knot 0 of the references is at `t0`: the problem's start knot is
    /// reset to 0.
    pub fn initialize(
        &mut self,
        t0: f64,
        x0: &SVector<f64, NX>,
    ) -> Result<&Solution<NX, NU>, SolveError> {
        self.t0 = t0;
        self.solver.problem_mut().set_start_knot(0);
        let limit = self.solver.solution().log.capacity().saturating_sub(1);
        self.solver.set_iteration_limit(limit);
        let result = self.solver.solve(x0, WarmStart::Zeros).map(|_| ());
        // Ticks run at a fixed, moderate penalty with the multipliers of the full solve: one
        // iteration per tick at ρ up to 1e12 would be ill-conditioned and barely move.
        let penalty = self.solver.options().constraints.penalty_mpc;
        self.solver.fix_constraint_penalty(penalty);
        result?;
        self.initialized = true;
        Ok(self.solver.solution())
    }

    /// One MPC step at time `t` (s) from the state estimate `x` taken at `t`. Before
    /// [`initialize`](Mpc::initialize) it initialises. On an error the previous (valid)
    /// trajectory is kept, shifted to `t`.
    pub fn update(&mut self, t: f64, x: &SVector<f64, NX>) -> Result<MpcUpdate, SolveError> {
        let started = Instant::now();
        if !self.initialized {
            let s = self.initialize(t, x)?;
            return Ok(MpcUpdate {
                shifted_knots: 0,
                iterations: s.iterations,
                status: s.status,
                cost: s.cost,
                compute_s: started.elapsed().as_secs_f64(),
            });
        }
        // Whole knots elapsed; the horizon restarts at t (sub-knot phase is not carried).
        let elapsed = ((t - self.t0) / self.dt + 1e-9).floor();
        let shift = if elapsed.is_finite() && elapsed > 0.0 {
            elapsed as usize
        } else {
            0
        };
        self.shift(shift);
        self.t0 = t;
        self.solver.set_iteration_limit(self.iterations_per_update);
        let carried = self.scheme == TickScheme::Carried;
        self.solver.linearize_trials = carried;
        let result = if carried && self.solver.derivatives_carried() {
            self.solver.solve_carried(x).map(|_| ())
        } else {
            self.solver.solve(x, WarmStart::Previous).map(|_| ())
        };
        self.solver.linearize_trials = false;
        result?;
        let s = self.solver.solution();
        Ok(MpcUpdate {
            shifted_knots: shift,
            iterations: s.iterations,
            status: s.status,
            cost: s.cost,
            compute_s: started.elapsed().as_secs_f64(),
        })
    }

    /// Moves the held trajectory `knots` forward in place (the tail repeats the last knot; with
    /// carried derivatives its states become the model's steps) and the horizon's start knot
    /// with it; constraint multipliers and carried derivatives move
    /// with their knots.
    fn shift(&mut self, knots: usize) {
        if knots == 0 {
            return;
        }
        // The start knot moves with the carried derivatives: not a change of the problem.
        let problem = &mut self.solver.problem;
        problem.set_start_knot(problem.start_knot() + knots);
        let s = self.solver.solution_mut();
        shift_left(&mut s.u, knots);
        shift_left(&mut s.x, knots);
        shift_left(&mut s.feedforward, knots);
        shift_left(&mut s.gains, knots);
        self.solver.shift_constraints(knots);
        match self.scheme {
            TickScheme::Carried => self.solver.shift_derivatives(knots),
            TickScheme::Rollout => self.solver.derivatives_stale = true,
        }
    }

    /// The same MPC with its ticks run by `scheme` ([`TickScheme::Carried`] unless set).
    pub fn with_tick_scheme(mut self, scheme: TickScheme) -> Self {
        self.scheme = scheme;
        self.solver.derivatives_stale = true;
        self
    }

    /// How the ticks get their first iteration's derivatives.
    pub fn tick_scheme(&self) -> TickScheme {
        self.scheme
    }

    /// Sets the wall-time budget of each update (`None`: iterations only).
    pub fn set_time_budget(&mut self, budget: Option<Duration>) {
        self.solver.set_time_budget(budget);
    }

    /// The held trajectory and its gains; knot 0 is at [`t0`](Mpc::t0).
    pub fn solution(&self) -> &Solution<NX, NU> {
        self.solver.solution()
    }

    /// Absolute time of knot 0 of [`solution`](Mpc::solution) (s).
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// The knot period (s): the dynamics' [`time_step`](TimeStep::time_step).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The absolute knot of knot 0 of [`solution`](Mpc::solution): the knots the horizon has
    /// moved since [`initialize`](Mpc::initialize) (the problem's
    /// [`start_knot`](Problem::start_knot)).
    pub fn start_knot(&self) -> usize {
        self.solver.problem().start_knot()
    }

    /// The problem.
    pub fn problem(&self) -> &Problem<D, C, NX, NU> {
        self.solver.problem()
    }

    /// The problem, mutable: change references, weights or a known disturbance in place (the
    /// next tick then rolls out first: the carried derivatives may no longer be the problem's).
    pub fn problem_mut(&mut self) -> &mut Problem<D, C, NX, NU> {
        self.solver.problem_mut()
    }
}

/// v[i] ← v[i + n], the last n entries repeating the last element. No allocation.
fn shift_left<T: Copy>(v: &mut [T], n: usize) {
    let Some(&last) = v.last() else { return };
    let n = n.min(v.len());
    v.rotate_left(n);
    let len = v.len();
    for item in &mut v[len - n..] {
        *item = last;
    }
}
