//! # sinew-costs
//!
//! The [`Cost`] trait of Sinew's optimal-control problems and reusable cost terms:
//! quadratic costs with linear terms ([`QuadraticCost`]), tracking of time-varying state and
//! control references ([`TrackingCost`], [`Reference`]), weighted-residual (Gauss–Newton) costs
//! ([`ResidualCost`]), soft state limits ([`StateLimitBarrier`]) and weighted sums of any of
//! these ([`CostExt::plus`], [`CostExt::scaled`]).
//!
//! A cost is written once, generic over the scalar: its gradient and Hessian come by
//! automatic differentiation unless it provides analytic ones (all the terms here do).
//!
//! ```
//! use sinew_costs::{Cost, CostDerivatives, Scalar};
//! use sinew_dynamics::SVector;
//!
//! /// l = (x₀ − 1)² + 0.1 u₀², l_T = 10 (x₀ − 1)².
//! struct ReachOne;
//! impl Cost<1, 1> for ReachOne {
//!     fn running<S: Scalar>(&self, _k: usize, x: &SVector<S, 1>, u: &SVector<S, 1>) -> S {
//!         (x[0] - 1.0) * (x[0] - 1.0) + u[0] * u[0] * 0.1
//!     }
//!     fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, 1>) -> S {
//!         (x[0] - 1.0) * (x[0] - 1.0) * 10.0
//!     }
//! }
//!
//! let mut d = CostDerivatives::default();
//! ReachOne.running_derivatives(0, &SVector::from([0.0]), &SVector::from([2.0]), &mut d);
//! assert_eq!(d.l_x[0], -2.0);
//! assert_eq!(d.l_uu[(0, 0)], 0.2);
//! ```
#![deny(missing_docs)]

mod barrier;
mod cost;
mod quadratic;
mod reference;
mod residual;
mod sum;
mod tracking;

pub use barrier::StateLimitBarrier;
pub use cost::{Cost, CostDerivatives, TerminalDerivatives};
pub use quadratic::QuadraticCost;
pub use reference::{Reference, StepReference, TrajectoryReference};
pub use residual::{Residual, ResidualCost};
pub use sum::{CostExt, Scaled, Sum};
pub use tracking::TrackingCost;

pub use sinew_dynamics::Scalar;
