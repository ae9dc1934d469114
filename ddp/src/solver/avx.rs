//! A lean backward-pass knot of four states and one control (the SEAs' MPC) in AVX2
//! registers: a column of V_xx, f_x or Q_xx is one 256-bit register. Every operation is the
//! one the generic code ([`expansion`](super::expansion), the sweep's Newton step and gap
//! gradient) performs, in the same order (its sums of columns run left to right, its dot
//! products add the even and the odd products first), so the results are the generic code's
//! bit for bit; there is no fused multiply-add.

use std::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_broadcast_sd, _mm256_castpd256_pd128, _mm256_extractf128_pd,
    _mm256_hadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute2f128_pd, _mm256_permute4x64_pd,
    _mm256_set1_pd, _mm256_storeu_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd, _mm_add_pd,
    _mm_cvtsd_f64, _mm_unpackhi_pd,
};

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::Linearization;

use crate::ControlBounds;

/// Four columns of a 4 × 4 matrix.
type Columns = [__m256d; 4];

/// The entries of a fixed-size matrix as 4 × `N` column-major values, when it has 4 × N
/// entries (`None` for other sizes).
#[inline(always)]
fn flat<const R: usize, const C: usize, const N: usize>(
    m: &SMatrix<f64, R, C>,
) -> Option<&[f64; N]> {
    m.as_slice().try_into().ok()
}

/// The first four entries of `a`.
#[target_feature(enable = "avx2")]
#[inline]
fn load(a: &[f64]) -> __m256d {
    assert!(a.len() >= 4);
    // SAFETY: `a` holds at least four f64 (asserted, and known at compile time here).
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

/// The four lanes of `v`.
#[target_feature(enable = "avx2")]
#[inline]
fn store(v: __m256d) -> [f64; 4] {
    let mut out = [0.0; 4];
    // SAFETY: `out` holds four f64.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
    out
}

/// The columns of a 4 × 4 matrix from its column-major entries.
#[target_feature(enable = "avx2")]
#[inline]
fn load_columns(a: &[f64; 16]) -> Columns {
    [load(&a[0..]), load(&a[4..]), load(&a[8..]), load(&a[12..])]
}

/// Σ_l m[l]·y[l], left to right.
#[target_feature(enable = "avx2")]
#[inline]
fn combine(m: &Columns, y: &[f64]) -> __m256d {
    let mut w = _mm256_mul_pd(m[0], _mm256_broadcast_sd(&y[0]));
    w = _mm256_add_pd(w, _mm256_mul_pd(m[1], _mm256_broadcast_sd(&y[1])));
    w = _mm256_add_pd(w, _mm256_mul_pd(m[2], _mm256_broadcast_sd(&y[2])));
    _mm256_add_pd(w, _mm256_mul_pd(m[3], _mm256_broadcast_sd(&y[3])))
}

/// [m₀·y, m₁·y, m₂·y, m₃·y], each dot product as [`dot`]'s.
#[target_feature(enable = "avx2")]
#[inline]
fn dots(m: &Columns, y: __m256d) -> __m256d {
    let p: Columns = std::array::from_fn(|i| _mm256_mul_pd(m[i], y));
    // [a₀b₀ + a₂b₂, a₁b₁ + a₃b₃] for columns 0 and 2, then for 1 and 3.
    let even_odd_02 = _mm256_add_pd(
        _mm256_permute2f128_pd::<0x20>(p[0], p[2]),
        _mm256_permute2f128_pd::<0x31>(p[0], p[2]),
    );
    let even_odd_13 = _mm256_add_pd(
        _mm256_permute2f128_pd::<0x20>(p[1], p[3]),
        _mm256_permute2f128_pd::<0x31>(p[1], p[3]),
    );
    _mm256_hadd_pd(even_odd_02, even_odd_13)
}

/// a·b as (a₀b₀ + a₂b₂) + (a₁b₁ + a₃b₃).
#[target_feature(enable = "avx2")]
#[inline]
fn dot(a: __m256d, b: __m256d) -> f64 {
    let p = _mm256_mul_pd(a, b);
    let s = _mm_add_pd(_mm256_castpd256_pd128(p), _mm256_extractf128_pd::<1>(p));
    _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s))
}

/// The columns of the transpose.
#[target_feature(enable = "avx2")]
#[inline]
fn transpose(m: &Columns) -> Columns {
    let (t0, t1) = (
        _mm256_unpacklo_pd(m[0], m[1]),
        _mm256_unpackhi_pd(m[0], m[1]),
    );
    let (t2, t3) = (
        _mm256_unpacklo_pd(m[2], m[3]),
        _mm256_unpackhi_pd(m[2], m[3]),
    );
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
        _mm256_permute2f128_pd::<0x31>(t1, t3),
    ]
}

/// What one lean knot leaves: its policy, the value model, the gap gradient and the step's
/// terms of the expected reduction.
pub(super) struct LeanKnot<const NX: usize, const NU: usize> {
    /// k.
    pub(super) step: SVector<f64, NU>,
    /// K.
    pub(super) gain: SMatrix<f64, NU, NX>,
    /// V_x.
    pub(super) v_x: SVector<f64, NX>,
    /// V_xx, exactly symmetric.
    pub(super) v_xx: SMatrix<f64, NX, NX>,
    /// The gap gradient (the next knot's, unchanged, while no gap is open).
    pub(super) hold_v_x: SVector<f64, NX>,
    /// k·Q_u and ½k·Q_uu k.
    pub(super) expected: [f64; 2],
}

/// The inputs of one lean knot: the knot's derivatives and control, the next knot's value
/// model and gap gradient, and the pass's λ (on Q_uu), bounds and gap.
pub(super) struct LeanInputs<'a, const NX: usize, const NU: usize> {
    pub(super) c: &'a CostDerivatives<NX, NU>,
    pub(super) lin: &'a Linearization<NX, NU>,
    pub(super) u: &'a SVector<f64, NU>,
    pub(super) v_x: &'a SVector<f64, NX>,
    pub(super) v_xx: &'a SMatrix<f64, NX, NX>,
    pub(super) hold_v_x: &'a SVector<f64, NX>,
    pub(super) lambda: f64,
    pub(super) bounds: Option<&'a ControlBounds<NU>>,
    pub(super) gap: bool,
}

/// One lean knot for NX = 4, NU = 1, the sweep's with λ on Q_uu: Q's control part
/// ([`expand_control`](super::expansion::expand_control)), the Newton step when it is
/// inside the box, the gap gradient and the value update
/// ([`value_update`](super::expansion::value_update)). `None` for other sizes, or when the
/// Newton step is not the knot's (Q_uu not positive definite, a bound hit).
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn lean_knot<const NX: usize, const NU: usize>(
    knot: LeanInputs<'_, NX, NU>,
) -> Option<LeanKnot<NX, NU>> {
    let (c, lin) = (knot.c, knot.lin);
    let (f_x, f_u) = (flat::<NX, NX, 16>(&lin.f_x)?, flat::<NX, NU, 4>(&lin.f_u)?);
    let (l_x, l_xx, l_ux) = (
        load(flat::<NX, 1, 4>(&c.l_x)?),
        flat::<NX, NX, 16>(&c.l_xx)?,
        load(flat::<NU, NX, 4>(&c.l_ux)?),
    );
    let (v_x, v) = (
        load(flat::<NX, 1, 4>(knot.v_x)?),
        load_columns(flat::<NX, NX, 16>(knot.v_xx)?),
    );
    let next_hold = load(flat::<NX, 1, 4>(knot.hold_v_x)?);

    // Q's control part.
    let v_f_x = [
        combine(&v, &f_x[0..4]),
        combine(&v, &f_x[4..8]),
        combine(&v, &f_x[8..12]),
        combine(&v, &f_x[12..16]),
    ];
    let t = transpose(&v_f_x);
    let q_ux = _mm256_add_pd(l_ux, combine(&t, f_u));
    let f_u_v = load(f_u);
    let q_uu = c.l_uu[(0, 0)] + dot(f_u_v, combine(&v, f_u));
    let q_u = c.l_u[0] + dot(f_u_v, v_x);

    // The Newton step (`interior_newton_step` with one control).
    let curvature = q_uu + knot.lambda;
    if curvature.is_nan() || curvature <= 0.0 {
        return None;
    }
    let scale = -1.0 / curvature;
    let step = q_u * scale;
    if let Some(bounds) = knot.bounds {
        let u = knot.u[0];
        if !(bounds.lower[0] - u <= step && step <= bounds.upper[0] - u) {
            return None;
        }
    }
    let gain = _mm256_mul_pd(q_ux, _mm256_set1_pd(scale));

    let f_x_columns = load_columns(f_x);
    let hold_v_x = if knot.gap {
        let control = c.l_u[0] + dot(f_u_v, next_hold);
        _mm256_add_pd(
            _mm256_add_pd(l_x, dots(&f_x_columns, next_hold)),
            _mm256_mul_pd(gain, _mm256_set1_pd(control)),
        )
    } else {
        next_hold
    };

    // The value update.
    let q_uu_step = q_uu * step;
    let expected = [step * q_u, 0.5 * (step * q_uu_step)];
    let r = _mm256_add_pd(
        _mm256_add_pd(q_ux, q_ux),
        _mm256_mul_pd(_mm256_set1_pd(q_uu), gain),
    );
    let pull = q_uu_step + q_u;
    let new_v_x = _mm256_add_pd(
        _mm256_add_pd(l_x, dots(&f_x_columns, v_x)),
        _mm256_add_pd(
            _mm256_mul_pd(gain, _mm256_set1_pd(pull)),
            _mm256_mul_pd(q_ux, _mm256_set1_pd(step)),
        ),
    );
    let whole: Columns = std::array::from_fn(|j| {
        _mm256_add_pd(combine(&t, &f_x[4 * j..4 * j + 4]), load(&l_xx[4 * j..]))
    });
    let whole_t = transpose(&whole);
    let lanes = [
        (
            _mm256_permute4x64_pd::<0x00>(r),
            _mm256_permute4x64_pd::<0x00>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0x55>(r),
            _mm256_permute4x64_pd::<0x55>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0xAA>(r),
            _mm256_permute4x64_pd::<0xAA>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0xFF>(r),
            _mm256_permute4x64_pd::<0xFF>(gain),
        ),
    ];
    let half = _mm256_set1_pd(0.5);
    let mut new_v_xx = [0.0; 16];
    for j in 0..4 {
        let (r_j, gain_j) = lanes[j];
        let policy = _mm256_add_pd(_mm256_mul_pd(gain, r_j), _mm256_mul_pd(r, gain_j));
        let sum = _mm256_add_pd(_mm256_add_pd(whole[j], whole_t[j]), policy);
        new_v_xx[4 * j..4 * j + 4].copy_from_slice(&store(_mm256_mul_pd(half, sum)));
    }
    Some(LeanKnot {
        step: SVector::from_element(step),
        gain: SMatrix::from_column_slice(&store(gain)),
        v_x: SVector::from_column_slice(&store(new_v_x)),
        v_xx: SMatrix::from_column_slice(&new_v_xx),
        hold_v_x: SVector::from_column_slice(&store(hold_v_x)),
        expected,
    })
}
