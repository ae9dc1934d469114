//! Errors of problem construction and of a solve.

use thiserror::Error;

/// A problem or option that cannot be solved as given. Each variant names the offending value.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ProblemError {
    /// The horizon has no knot.
    #[error("horizon must have at least 1 knot, got 0")]
    ZeroHorizon,
    /// A control bound is NaN.
    #[error("control bound u[{index}]: {side} bound is NaN")]
    NanBound {
        /// Control index.
        index: usize,
        /// "lower" or "upper".
        side: &'static str,
    },
    /// A lower bound is above its upper bound (or the box is empty because of an infinity).
    #[error("control bound u[{index}]: lower bound {lower} is above upper bound {upper}")]
    InvertedBounds {
        /// Control index.
        index: usize,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// A general linear constraint row has a non-finite coefficient or inverted limits.
    #[error("linear constraint row {row}: {reason}")]
    InvalidConstraint {
        /// Row index.
        row: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// An option value is out of its range.
    #[error("option `{name}` = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// The dynamics' time step ([`TimeStep::time_step`](sinew_dynamics::TimeStep::time_step)),
    /// the knot period of an [`Mpc`](crate::Mpc), is not a positive finite number of seconds.
    #[error("the dynamics' time step dt = {dt} s (the MPC's knot period) must be finite and > 0")]
    InvalidTimeStep {
        /// The offending dt (s).
        dt: f64,
    },
}

/// Which quantity turned non-finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The next state x_{k+1} = f(x_k, u_k).
    State,
    /// The running cost l(k, x_k, u_k).
    RunningCost,
    /// The terminal cost l_T(x_T).
    TerminalCost,
    /// The dynamics Jacobians f_x, f_u.
    DynamicsDerivatives,
    /// The second-order dynamics terms λᵀf_xx, λᵀf_ux, λᵀf_uu.
    DynamicsSecondOrder,
    /// The running-cost gradient or Hessian.
    RunningCostDerivatives,
    /// The terminal-cost gradient or Hessian.
    TerminalCostDerivatives,
    /// A path or terminal constraint's Jacobian.
    Constraint,
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::State => "state x[k+1] = f(x[k], u[k])",
            Self::RunningCost => "running cost l(k, x, u)",
            Self::TerminalCost => "terminal cost l_T(x)",
            Self::DynamicsDerivatives => "dynamics Jacobian (f_x, f_u)",
            Self::DynamicsSecondOrder => "second-order dynamics terms",
            Self::RunningCostDerivatives => "running-cost derivatives",
            Self::TerminalCostDerivatives => "terminal-cost derivatives",
            Self::Constraint => "constraint Jacobian",
        })
    }
}

/// A solve that could not run or had to stop on bad numbers. After an error the solver's
/// [`solution`](crate::Solver::solution) still holds the last valid trajectory.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SolveError {
    /// The initial state has a NaN or infinite entry.
    #[error("initial state x0[{index}] = {value} is not finite")]
    NonFiniteInitialState {
        /// State index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A warm-start control has a NaN or infinite entry.
    #[error("warm-start control u[{knot}][{index}] = {value} is not finite")]
    NonFiniteWarmStart {
        /// Knot.
        knot: usize,
        /// Control index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The warm start does not cover the horizon.
    #[error("warm start has {got} controls, the horizon needs {expected}")]
    WarmStartLength {
        /// Controls given.
        got: usize,
        /// Horizon T.
        expected: usize,
    },
    /// A model or cost evaluation returned NaN or ∞.
    #[error("non-finite {quantity} at knot {knot} ({phase})")]
    NonFinite {
        /// The knot k where it happened.
        knot: usize,
        /// What was evaluated.
        quantity: Quantity,
        /// "initial rollout", "derivatives" or "backward pass".
        phase: &'static str,
    },
    /// The path or terminal constraints could not be met: the penalty reached its maximum
    /// and the violation stopped shrinking. The solver's
    /// [`solution`](crate::Solver::solution) holds the last (least violating) trajectory.
    #[error("infeasible: constraint `{constraint}` row {row} is violated by {max_violation:e} at knot {knot} after the penalty reached {penalty:e}")]
    Infeasible {
        /// The name of the most violated constraint.
        constraint: String,
        /// Its row.
        row: usize,
        /// The knot.
        knot: usize,
        /// The violation (constraint units).
        max_violation: f64,
        /// The penalty ρ reached.
        penalty: f64,
    },
}

/// The [`SolveError::NonFinite`] of `quantity` at `knot` in `phase`.
pub(crate) fn non_finite(knot: usize, quantity: Quantity, phase: &'static str) -> SolveError {
    SolveError::NonFinite {
        knot,
        quantity,
        phase,
    }
}
