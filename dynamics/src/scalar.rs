//! The number type models are written in, and moving vectors in and out of it.

use nalgebra::SVector;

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
