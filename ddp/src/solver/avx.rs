//! The lean backward pass's arithmetic for four states and one control (the SEAs' MPC) in
//! AVX2 registers: a column of V_xx, f_x or Q_xx is one 256-bit register. Every operation is
//! the one [`expansion`](super::expansion) performs, in the same order (its sums of columns
//! run left to right, its dot products add the even and the odd products first), so the
//! results are the generic code's bit for bit; there is no fused multiply-add.

use std::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_broadcast_sd, _mm256_castpd256_pd128, _mm256_extractf128_pd,
    _mm256_hadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute2f128_pd, _mm256_permute4x64_pd,
    _mm256_set1_pd, _mm256_storeu_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd, _mm_add_pd,
    _mm_cvtsd_f64, _mm_unpackhi_pd,
};

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::Linearization;

use super::expansion::ControlExpansion;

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

#[target_feature(enable = "avx2")]
#[inline]
fn load(a: &[f64]) -> __m256d {
    assert!(a.len() >= 4);
    // SAFETY: `a` holds at least four f64 (asserted, and known at compile time here).
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

#[target_feature(enable = "avx2")]
#[inline]
fn store(v: __m256d) -> [f64; 4] {
    let mut out = [0.0; 4];
    // SAFETY: `out` holds four f64.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
    out
}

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

/// [`expand_control`](super::expansion::expand_control) for NX = 4, NU = 1; `None` for other
/// sizes.
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn expand_control<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    v_x: &SVector<f64, NX>,
    v_xx: &SMatrix<f64, NX, NX>,
) -> Option<ControlExpansion<NX, NU>> {
    let (f_x, f_u, v_x_flat) = (
        flat::<NX, NX, 16>(&lin.f_x)?,
        flat::<NX, NU, 4>(&lin.f_u)?,
        flat::<NX, 1, 4>(v_x)?,
    );
    let (v, l_ux) = (
        load_columns(flat::<NX, NX, 16>(v_xx)?),
        flat::<NU, NX, 4>(&c.l_ux)?,
    );
    let v_f_x = [
        combine(&v, &f_x[0..4]),
        combine(&v, &f_x[4..8]),
        combine(&v, &f_x[8..12]),
        combine(&v, &f_x[12..16]),
    ];
    let t = transpose(&v_f_x);
    let q_ux = _mm256_add_pd(load(l_ux), combine(&t, f_u));
    let f_u_v = load(f_u);
    let w = combine(&v, f_u);
    let q_uu = c.l_uu[(0, 0)] + dot(f_u_v, w);
    let q_u = c.l_u[0] + dot(f_u_v, load(v_x_flat));
    let t: [[f64; 4]; 4] = [store(t[0]), store(t[1]), store(t[2]), store(t[3])];
    Some(ControlExpansion {
        q_u: SVector::from_element(q_u),
        q_ux: SMatrix::from_column_slice(&store(q_ux)),
        q_uu: SMatrix::from_element(q_uu),
        f_x_t_v_xx: std::array::from_fn(|m| std::array::from_fn(|i| t[m % 4][i % 4])),
    })
}

/// [`value_update`](super::expansion::value_update) for NX = 4, NU = 1; false (and nothing
/// written) for other sizes.
///
/// # Safety
/// The CPU must have AVX2.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn value_update<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    q: &ControlExpansion<NX, NU>,
    step: &SVector<f64, NU>,
    gain: &SMatrix<f64, NU, NX>,
    expected: &mut [f64; 2],
    v_x: &mut SVector<f64, NX>,
    v_xx: &mut SMatrix<f64, NX, NX>,
) -> bool {
    let (Some(f_x), Some(l_x), Some(l_xx), Some(gain_flat), Some(q_ux_flat), Some(v_x_flat)) = (
        flat::<NX, NX, 16>(&lin.f_x),
        flat::<NX, 1, 4>(&c.l_x),
        flat::<NX, NX, 16>(&c.l_xx),
        flat::<NU, NX, 4>(gain),
        flat::<NU, NX, 4>(&q.q_ux),
        flat::<NX, 1, 4>(v_x),
    ) else {
        return false;
    };
    if NX != 4 || NU != 1 {
        return false;
    }
    let (step, q_uu, q_u) = (step[0], q.q_uu[(0, 0)], q.q_u[0]);
    let q_uu_step = q_uu * step;
    expected[0] += step * q_u;
    expected[1] += 0.5 * (step * q_uu_step);
    let (gain, q_ux) = (load(gain_flat), load(q_ux_flat));
    let left = _mm256_add_pd(q_ux, _mm256_mul_pd(_mm256_set1_pd(q_uu), gain));
    let pull = q_uu_step + q_u;
    let new_v_x = _mm256_add_pd(
        _mm256_add_pd(load(l_x), dots(&load_columns(f_x), load(v_x_flat))),
        _mm256_add_pd(
            _mm256_mul_pd(gain, _mm256_set1_pd(pull)),
            _mm256_mul_pd(q_ux, _mm256_set1_pd(step)),
        ),
    );
    let t: Columns = std::array::from_fn(|m| load(&q.f_x_t_v_xx[m % NX]));
    let lanes = [
        (
            _mm256_permute4x64_pd::<0x00>(left),
            _mm256_permute4x64_pd::<0x00>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0x55>(left),
            _mm256_permute4x64_pd::<0x55>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0xAA>(left),
            _mm256_permute4x64_pd::<0xAA>(gain),
        ),
        (
            _mm256_permute4x64_pd::<0xFF>(left),
            _mm256_permute4x64_pd::<0xFF>(gain),
        ),
    ];
    let whole: Columns = std::array::from_fn(|j| {
        let (left_j, gain_j) = lanes[j];
        let mut column = combine(&t, &f_x[4 * j..4 * j + 4]);
        column = _mm256_add_pd(column, load(&l_xx[4 * j..]));
        _mm256_add_pd(
            column,
            _mm256_add_pd(_mm256_mul_pd(gain, left_j), _mm256_mul_pd(q_ux, gain_j)),
        )
    });
    let whole_t = transpose(&whole);
    let half = _mm256_set1_pd(0.5);
    let mut new_v_xx = [0.0; 16];
    for j in 0..4 {
        let column = store(_mm256_mul_pd(half, _mm256_add_pd(whole[j], whole_t[j])));
        new_v_xx[4 * j..4 * j + 4].copy_from_slice(&column);
    }
    v_x.as_mut_slice().copy_from_slice(&store(new_v_x));
    v_xx.as_mut_slice().copy_from_slice(&new_v_xx);
    true
}

/// The gap gradient of the sweep for NX = 4, NU = 1: l_x + f_xᵀ·next + Kᵀ(l_u + f_uᵀ·next);
/// `None` for other sizes.
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn hold_gradient<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    gain: &SMatrix<f64, NU, NX>,
    next: &SVector<f64, NX>,
) -> Option<SVector<f64, NX>> {
    let (f_x, f_u, l_x) = (
        flat::<NX, NX, 16>(&lin.f_x)?,
        flat::<NX, NU, 4>(&lin.f_u)?,
        flat::<NX, 1, 4>(&c.l_x)?,
    );
    let (gain, next) = (
        load(flat::<NU, NX, 4>(gain)?),
        load(flat::<NX, 1, 4>(next)?),
    );
    let control = c.l_u[0] + dot(load(f_u), next);
    let hold = _mm256_add_pd(
        _mm256_add_pd(load(l_x), dots(&load_columns(f_x), next)),
        _mm256_mul_pd(gain, _mm256_set1_pd(control)),
    );
    Some(SVector::from_column_slice(&store(hold)))
}
