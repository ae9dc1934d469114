//! Elementary functions that stay finite in every scalar type.
//!
//! num-dual evaluates `tanh` of a dual number as sinh/cosh, which is ∞/∞ = NaN once |z| > 710
//! (and its derivative with it). Models with a smooth sign tanh(c·v) meet such arguments at
//! high speed or sharp smoothing; use these instead.

use crate::Scalar;

/// |z| beyond which tanh(z) rounds to ±1 in f64 (2·e^{−2|z|} < 2⁻⁵³).
const SATURATION: f64 = 19.1;

/// |z| below which tanh(z) comes from a rational function of z², above which from e^{−2|z|}
/// (where 1 − e^{−2|z|} has no cancellation).
const SMALL: f64 = 0.625;

/// Minimax rational approximation of (tanh(z) − z)/z³ = P(z²)/Q(z²) on |z| ≤ 0.625
/// (Cephes' `tanh`, relative error below 2.5e-16): P's coefficients, highest degree first.
const P: [f64; 3] = [
    -0.964_399_179_425_052_3,
    -99.287_723_100_191_85,
    -1_614.687_684_417_084_5,
];

/// Q's coefficients below its leading 1, highest degree first.
const Q: [f64; 3] = [
    112.811_678_491_632_93,
    2_235.488_390_601_004_5,
    4_844.063_053_251_255,
];

/// tanh(z), finite for every finite z in every scalar type, within 4 ulp of `f64::tanh`.
///
/// The value is that of an f64 evaluation of the real part with no library call (a rational
/// function near 0, (1 − e)/(1 + e) with e = e^{−2|z|} beyond, ±1 past saturation); dual parts
/// follow from tanh' = 1 − tanh² (and the higher derivatives from it), so the real part is the
/// same in every scalar type and the derivative is exactly the 1 − tanh² models write in their
/// analytic Jacobians.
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
    let t = tanh_f64(z.re());
    if S::NDERIV == 0 {
        return S::from(t);
    }
    if S::NDERIV > 3 {
        return tanh_by_exp(z);
    }
    // tanh(z₀ + d) as a Taylor polynomial in the infinitesimal part d (d^(n+1) = 0 in a number
    // carrying n derivatives): tanh' = s = 1 − t², tanh'' = −2ts, tanh''' = −2s(1 − 3t²).
    let d = z - z.re();
    let s = 1.0 - t * t;
    let mut value = d * s + t;
    if S::NDERIV >= 2 {
        let d2 = d * d;
        value += d2 * (-t * s);
        if S::NDERIV == 3 {
            value += d2 * d * (s * (3.0 * t * t - 1.0) / 3.0);
        }
    }
    value
}

/// tanh(z) in f64 (see [`tanh`]).
#[inline(always)]
fn tanh_f64(z: f64) -> f64 {
    let a = z.abs();
    // Beyond |z| = 19.1, 1 − tanh(|z|) < 2⁻⁵³: tanh is ±1 in f64 and its derivatives vanish (the
    // saturated branch of a smooth sign is the common case in motion). A NaN goes on below.
    if a > SATURATION {
        return z.signum();
    }
    if a < SMALL {
        // P and Q by Estrin's scheme (the pairs and z⁴ side by side), not Horner's: a smooth
        // sign's tanh is on the rollouts' dependency chain from a sub-step's velocity to the
        // next, and so is every multiply-add before the division.
        let z2 = z * z;
        let z4 = z2 * z2;
        let p = P[0] * z4 + (P[1] * z2 + P[2]);
        let q = (z2 + Q[0]) * z4 + (Q[1] * z2 + Q[2]);
        return z + z * z2 * (p / q);
    }
    let e = exp_of_negative(-2.0 * a);
    ((1.0 - e) / (1.0 + e)).copysign(z)
}

/// e^x for x in [−38.2, −1.25] (the range `tanh_f64` asks for), within an ulp, inline: x =
/// k·ln 2 + r with |r| ≤ ln 2 / 2, e^r from fdlibm's rational form, times 2^k by its bits.
#[inline(always)]
fn exp_of_negative(x: f64) -> f64 {
    // ln 2 split so that k·LN2_HI is exact for |k| < 2¹¹.
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Adding and subtracting 1.5·2⁵² rounds to the nearest integer (no SSE4.1 `round`).
    const ROUND: f64 = 6_755_399_441_055_744.0;
    const R: [f64; 5] = [
        0.166_666_666_666_666_02,
        -0.002_777_777_777_701_559_3,
        6.613_756_321_437_934e-5,
        -1.653_390_220_546_525_2e-6,
        4.138_136_797_057_238_5e-8,
    ];
    let k = (x * std::f64::consts::LOG2_E + ROUND) - ROUND;
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let r2 = r * r;
    let c = r - r2 * (R[0] + r2 * (R[1] + r2 * (R[2] + r2 * (R[3] + r2 * R[4]))));
    let e_r = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    // k is in [−56, −1] here: 2^k is a normal number. A NaN x gives k = 0 and a NaN e_r.
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    e_r * scale
}

/// tanh(z) as (1 − e^{−2|z|})/(1 + e^{−2|z|}) in the scalar type itself (for numbers carrying
/// more than three derivatives, beyond [`tanh`]'s Taylor polynomial).
fn tanh_by_exp<S: Scalar>(z: S) -> S {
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
