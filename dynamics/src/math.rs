//! Elementary functions that stay finite in every scalar type.
//!
//! num-dual evaluates `tanh` of a dual number as sinh/cosh, which is ∞/∞ = NaN once |z| > 710
//! (and its derivative with it). Models with a smooth sign tanh(c·v) meet such arguments at
//! high speed or sharp smoothing; use these instead.

use crate::Scalar;

/// tanh(z), finite for every finite z in every scalar type: (1 − e^{−2|z|})/(1 + e^{−2|z|})
/// with the sign of z, so the exponential never overflows.
///
/// ```
/// use sinew_dynamics::{math::tanh, num_dual::{DualNum, Dual64}};
/// let z = Dual64::new(800.0, 1.0);
/// assert!(z.tanh().eps.is_nan());      // num-dual's own: NaN derivative
/// let t = tanh(z);
/// assert_eq!((t.re, t.eps), (1.0, 0.0)); // saturated, derivative 0
/// ```
#[inline]
pub fn tanh<S: Scalar>(z: S) -> S {
    if z.re() >= 0.0 {
        let e = (z * -2.0).exp();
        (S::from(1.0) - e) / (e + 1.0)
    } else {
        let e = (z * 2.0).exp();
        (e - 1.0) / (e + 1.0)
    }
}
