//! Smooth versions of the non-smooth functions of friction and backlash, so that DDP sees
//! continuous derivatives.

use sinew_dynamics::math::tanh;
use sinew_dynamics::Scalar;

/// sgn(v) ≈ tanh(sharpness · v). `sharpness` (s/rad, or the inverse unit of v) sets the width
/// of the transition: |sgn − tanh| < 5 % once |v| > 1.8 / sharpness.
#[inline]
pub fn smooth_sign<S: Scalar>(v: S, sharpness: f64) -> S {
    tanh(v * sharpness)
}

/// |v| ≈ v · tanh(sharpness · v): even, smooth, exact far from 0.
#[inline]
pub fn smooth_abs<S: Scalar>(v: S, sharpness: f64) -> S {
    v * tanh(v * sharpness)
}

/// max(0, z) smoothed over a width `width` (same unit as z): width · ln(1 + e^{z/width}),
/// evaluated without overflow.
#[inline]
pub fn smooth_relu<S: Scalar>(z: S, width: f64) -> S {
    let scaled = z * (1.0 / width);
    if scaled.re() > 0.0 {
        z + (-scaled).exp().ln_1p() * width
    } else {
        scaled.exp().ln_1p() * width
    }
}

/// The dead zone of a backlash of half-width `half_width`: 0 for |δ| ≤ β, δ ∓ β outside,
/// smoothed over `width` (same unit as δ).
#[inline]
pub fn smooth_dead_zone<S: Scalar>(delta: S, half_width: f64, width: f64) -> S {
    smooth_relu(delta - half_width, width) - smooth_relu(-delta - half_width, width)
}
