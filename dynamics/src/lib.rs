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

mod autodiff;
pub mod check;
mod continuous;
mod dynamics;
pub mod math;
pub mod models;
pub mod seed;

pub use continuous::{
    ContinuousDynamics, Discretized, ExplicitEuler, Integrator, Rk4, SemiImplicitEuler,
};
pub use dynamics::{all_finite, Dynamics, Linearization, SecondOrder};

pub use nalgebra::{SMatrix, SVector};
pub use num_dual;

/// A number a model can be evaluated in: `f64`, or any num-dual number over `f64`.
///
/// Models are written once, generic over `S: Scalar`, so that the same code runs in plain
/// floating point (simulation) and in dual numbers (automatic differentiation). Arithmetic with
/// `f64` constants is written `s * 2.0` (the scalar on the left).
pub trait Scalar: num_dual::DualNum<Primitive = f64> + Copy {}

impl<T: num_dual::DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Lifts an `f64` vector into any scalar type (all derivative parts zero).
#[inline]
pub fn lift<S: Scalar, const N: usize>(v: &SVector<f64, N>) -> SVector<S, N> {
    v.map(S::from)
}

/// The real (`f64`) part of a vector of scalars.
#[inline]
pub fn real_part<S: Scalar, const N: usize>(v: &SVector<S, N>) -> SVector<f64, N> {
    v.map(|s| s.re())
}
