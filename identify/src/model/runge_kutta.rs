//! The integrator continuous-time models step with.

use nalgebra::SVector;
use sinew_dynamics::Scalar;

/// One classical Runge–Kutta step of `x' = f(x)` over `dt`, for any scalar: continuous-time
/// models implement [`Parametric::step`](super::Parametric::step) with it (sub-stepped if `dt` is large).
pub fn rk4<S: Scalar, const NX: usize>(
    f: impl Fn(&SVector<S, NX>) -> SVector<S, NX>,
    x: &SVector<S, NX>,
    dt: f64,
) -> SVector<S, NX> {
    let h = S::from(dt);
    let half = S::from(0.5 * dt);
    let k1 = f(x);
    let k2 = f(&(x + k1 * half));
    let k3 = f(&(x + k2 * half));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * S::from(2.0) + k3 * S::from(2.0) + k4) * S::from(dt / 6.0)
}
