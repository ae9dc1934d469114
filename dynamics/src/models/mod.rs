//! Textbook models used by the tests, the benchmarks and the examples.
//!
//! - [`LinearDynamics`]: x⁺ = A x + B u + c (discrete), with analytic derivatives, also the
//!   exact zero-order-hold discretisation of a linear continuous model
//!   ([`LinearDynamics::zero_order_hold`]).
//! - [`Unicycle`]: crocoddyl's `ActionModelUnicycle` dynamics (discrete, dt = 0.1 s).
//! - [`Pendulum`]: a damped pendulum driven by a torque (continuous).
//! - [`CartPole`]: a pole on a cart pushed by a force (continuous).

mod cartpole;
mod linear;
mod pendulum;
mod unicycle;
mod zero_order_hold;

pub use cartpole::CartPole;
pub use linear::LinearDynamics;
pub use pendulum::Pendulum;
pub use unicycle::Unicycle;
pub use zero_order_hold::DiscretizationError;
