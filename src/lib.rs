//! # Sinew
//!
//! Optimal control of flexible robot actuators: a box-constrained DDP / iLQR engine with
//! derivatives by forward-mode automatic differentiation, written for series-elastic joints
//! such as the screw-nut-cable actuator of the humanoid Romeo.
//!
//! This facade re-exports the member crates:
//!
//! - [`dynamics`] (`sinew-dynamics`): the [`Dynamics`](dynamics::Dynamics) trait, integrators,
//!   textbook models;
//! - [`costs`] (`sinew-costs`): the [`Cost`](costs::Cost) trait and reusable terms;
//! - [`ddp`] (`sinew-ddp`): [`Problem`](ddp::Problem), [`Solver`](ddp::Solver), box-QP;
//! - [`actuators`] (`sinew-actuators`): the screw-nut-cable SEA and other actuator models,
//!   parameter files, the position and torque tasks;
//! - [`executor`] (`sinew-executor`): the two-rate deployment — policy, `no_std` feedback law
//!   and estimator, simulator backend, executor;
//! - [`can`] (`sinew-can`): the CAN FD actuator protocol, its transports, the board-side node
//!   and the host-side `CanBackend`;
//! - [`identify`] (`sinew-identify`): bench logs, excitation signals, synthetic benches,
//!   parameter fitting, the discrepancy workflow, online torque estimation;
//!
//! and a [`prelude`]. The `sinew` command line, the benchmark problems and the reports (CSV,
//! SVG, JSON) are the `sinew-cli` crate, built on this one.
//!
//! ```
//! use sinew::prelude::*;
//!
//! // A damped pendulum swung up from rest (θ = 0 hanging, θ = π up) with |τ| ≤ 5 N·m.
//! let pendulum = Discretized::new(Pendulum::default(), Rk4, 0.05);
//! let cost = TrackingCost::new(
//!     SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.0, 0.0])),
//!     SVector::from([std::f64::consts::PI, 0.0]),
//!     SMatrix::<f64, 1, 1>::from_element(0.02),
//!     SVector::<f64, 1>::zeros(),
//! )
//! .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([200.0, 20.0])));
//! let problem = Problem::new(pendulum, cost, 60).with_bounds(ControlBounds::symmetric(SVector::from([5.0])));
//! let mut solver = Solver::new(problem, Options::default()).unwrap();
//! let solution = solver.solve(&SVector::zeros(), WarmStart::Zeros).unwrap();
//! assert!((solution.x[60][0] - std::f64::consts::PI).abs() < 0.05);
//! ```
#![deny(missing_docs)]

/// The README's code, compiled and run as a doc test so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

pub use sinew_actuators as actuators;
pub use sinew_can as can;
pub use sinew_costs as costs;
pub use sinew_ddp as ddp;
pub use sinew_dynamics as dynamics;
pub use sinew_executor as executor;
pub use sinew_identify as identify;

/// The nalgebra Sinew is built on (0.35): use this one (`sinew::nalgebra::DMatrix`, …) or pin
/// the same minor version, since matrices of two nalgebra versions are different types.
pub use nalgebra;
/// The num-dual Sinew differentiates with (0.15), for models that name dual types themselves.
pub use sinew_dynamics::num_dual;

/// The names most programs need.
pub mod prelude {
    pub use sinew_actuators::{tasks, Effects, ScrewCableSea};
    pub use sinew_costs::{
        Cost, CostDerivatives, CostExt, QuadraticCost, Reference, Residual, ResidualCost,
        StateLimitBarrier, StepReference, TerminalDerivatives, TrackingCost, TrajectoryReference,
    };
    pub use sinew_ddp::{
        Constraint, ConstraintFunction, ConstraintKind, ControlBounds, Knots, LinearRows, Mode,
        Mpc, MpcUpdate, Nonlinear, Options, Problem, ProblemError, Solution, SolveError, Solver,
        Status, WarmStart,
    };
    pub use sinew_dynamics::models::{CartPole, LinearDynamics, Pendulum, Unicycle};
    pub use sinew_dynamics::{
        ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, Integrator, Rk4, SMatrix,
        SVector, Sampled, Scalar, SemiImplicitEuler, TimeStep,
    };
    // Two-rate deployment of any model, as the README's "Deploy your own actuator" does it.
    pub use sinew_executor::{
        encoder_step, ComputeDelay, Executor, ExecutorConfig, ExecutorError, FeedbackLaw,
        LinearSensor, ModelFilter, Policy, PolicyError, PolicyTerms, RunStats, SafeMode,
        SimBackend, SimSettings,
    };
}
