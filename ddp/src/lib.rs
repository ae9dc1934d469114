//! # sinew-ddp
//!
//! Differential dynamic programming for Sinew: iLQR (Gauss–Newton) and full DDP, with control
//! limits by Tassa's projected-Newton box-QP ([`solve_box_qp`]), general linear control
//! constraints by clarabel, nonlinear path and terminal constraints g(x, u) ≤ 0, h(x, u) = 0 by
//! an augmented Lagrangian ([`Problem::with_constraint`]), the iLQG regularisation schedule and
//! a backtracking line search.
//!
//! ```
//! use sinew_ddp::{ControlBounds, Options, Problem, Solver, WarmStart};
//! use sinew_costs::QuadraticCost;
//! use sinew_dynamics::{models::Unicycle, SMatrix, SVector};
//!
//! // crocoddyl's unicycle with |v|, |ω| ≤ 1, T = 20.
//! let cost = QuadraticCost::new(SMatrix::<f64, 3, 3>::identity() * 100.0, SMatrix::<f64, 2, 2>::identity())
//!     .with_terminal(SMatrix::identity() * 100.0, SVector::zeros());
//! let problem = Problem::new(Unicycle::default(), cost, 20)
//!     .with_bounds(ControlBounds::symmetric(SVector::from([1.0, 1.0])));
//! let mut solver = Solver::new(problem, Options::default()).unwrap();
//! let solution = solver.solve(&SVector::from([-1.0, -1.0, 1.0]), WarmStart::Zeros).unwrap();
//! assert!(solution.max_abs_control() <= 1.0);
//! ```
#![deny(missing_docs)]

mod augmented;
mod boxqp;
mod constraint;
mod error;
mod linear_qp;
mod mpc;
mod options;
mod problem;
mod solution;
mod solver;

pub use boxqp::{solve_box_qp, BoxQpOptions, BoxQpSolution, BoxQpStatus};
pub use constraint::{
    Constraint, ConstraintFunction, ConstraintKind, Knots, LinearRows, Nonlinear,
};
pub use error::{ProblemError, Quantity, SolveError};
pub use mpc::{Mpc, MpcUpdate, TickScheme};
pub use options::{ConstraintOptions, Mode, Options, Regularization, RegularizationKind};
pub use problem::{ControlBounds, LinearConstraint, Problem, StageConstraint};
pub use solution::{IterationLog, Solution, Status};
pub use solver::{Solver, WarmStart};
