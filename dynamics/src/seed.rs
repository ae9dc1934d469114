//! Seeded dual-number inputs for forward-mode AD, shared by the dynamics and cost defaults
//! (and usable by any model that wants its own derivative passes).

use nalgebra::SVector;
use num_dual::{Dual, Dual2SVec64, DualSVec64};

/// Duals seeded with the identity: entry i carries ∂/∂v_i = 1 (first order).
#[inline]
pub fn dual<const N: usize>(v: &SVector<f64, N>) -> SVector<DualSVec64<N>, N> {
    SVector::from_fn(|i, _| DualSVec64::<N>::from_re(v[i]).derivative(i))
}

/// Second-order duals seeded with the identity (gradient and Hessian in one pass).
#[inline]
pub fn dual2<const N: usize>(v: &SVector<f64, N>) -> SVector<Dual2SVec64<N>, N> {
    SVector::from_fn(|i, _| Dual2SVec64::<N>::from_re(v[i]).derivative(i))
}

/// x for a forward-over-forward cross pass: the inner dual carries ∂/∂x.
#[inline]
pub fn cross_x<const NX: usize>(x: &SVector<f64, NX>) -> SVector<Dual<DualSVec64<NX>>, NX> {
    SVector::from_fn(|i, _| Dual::from_re(DualSVec64::<NX>::from_re(x[i]).derivative(i)))
}

/// u for the same pass with the outer dual on u_j: the result's `eps.eps` is row j of
/// ∂²/∂u∂x (one pass per control, cheaper than a hyper-dual pass).
#[inline]
pub fn cross_u<const NX: usize, const NU: usize>(
    u: &SVector<f64, NU>,
    j: usize,
) -> SVector<Dual<DualSVec64<NX>>, NU> {
    SVector::from_fn(|index, _| {
        let value = DualSVec64::<NX>::from_re(u[index]);
        if index == j {
            Dual::new(value, DualSVec64::<NX>::from_re(1.0))
        } else {
            Dual::from_re(value)
        }
    })
}
