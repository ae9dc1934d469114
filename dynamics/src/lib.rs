//! # sinew-dynamics
//!
//! The dynamics side of Sinew: the [`Dynamics`] trait that every discrete-time model implements,
//! its derivatives by forward-mode automatic differentiation ([`num_dual`]), continuous-time
//! models ([`ContinuousDynamics`]) discretised by an [`Integrator`], and textbook models used by
//! the tests and benchmarks.
//!
//! A model is written **once**, generic over the [`Scalar`] it is evaluated in: `f64` for
//! simulation, a dual number for derivatives. Nothing else is needed to get `f_x`, `f_u` and the
//! second-order terms of full DDP.
//!
//! ```
//! use nalgebra::SVector;
//! use sinew_dynamics::{Dynamics, Linearization, Scalar};
//!
//! /// x⁺ = x + dt·u for a point mass driven by its velocity (dt = 0.1 s).
//! struct Integrator1D;
//! impl Dynamics<1, 1> for Integrator1D {
//!     fn step<S: Scalar>(&self, x: &SVector<S, 1>, u: &SVector<S, 1>) -> SVector<S, 1> {
//!         SVector::from([x[0] + u[0] * 0.1])
//!     }
//! }
//!
//! let mut lin = Linearization::default();
//! Integrator1D.linearize(&SVector::from([1.0]), &SVector::from([2.0]), &mut lin);
//! assert_eq!(lin.f[0], 1.2);
//! assert_eq!(lin.f_x[(0, 0)], 1.0);
//! assert_eq!(lin.f_u[(0, 0)], 0.1);
//! ```
#![deny(missing_docs)]

pub mod check;
mod continuous;
mod dynamics;
mod integrators;
mod lanes;
pub mod math;
pub mod models;
mod scalar;
pub mod seed;
mod semi_implicit;
mod time_step;

pub use continuous::{ContinuousDynamics, Discretized, Integrator};
pub use dynamics::{all_finite, Dynamics, EntrySum, Linearization, SecondOrder};
pub use integrators::{ExplicitEuler, Rk4};
pub use time_step::{Sampled, TimeStep};

pub use nalgebra::{SMatrix, SVector};
pub use num_dual;
pub use scalar::{lift, real_part, Scalar};
pub use semi_implicit::SemiImplicitEuler;
