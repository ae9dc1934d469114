//! Elementary functions that stay finite in every scalar type.
//!
//! num-dual evaluates `tanh` of a dual number as sinh/cosh, which is ∞/∞ = NaN once |z| > 710
//! (and its derivative with it). Models with a smooth sign tanh(c·v) meet such arguments at
//! high speed or sharp smoothing; use these instead.

use crate::Scalar;

/// |z| beyond which tanh(z) rounds to ±1 in f64 (2·e^{−2|z|} < 2⁻⁵³).
const SATURATION: f64 = 19.1;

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
    // Beyond |z| = 19.1, 1 − tanh(|z|) < 2⁻⁵³: tanh is ±1 in f64 and its derivatives vanish, so
    // skip the exponential (the saturated branch of a smooth sign is the common case in motion).
    if z.re().abs() > SATURATION {
        return S::from(z.re().signum());
    }
    if z.re() >= 0.0 {
        let e = (z * -2.0).exp();
        (S::from(1.0) - e) / (e + 1.0)
    } else {
        let e = (z * 2.0).exp();
        (e - 1.0) / (e + 1.0)
    }
}
