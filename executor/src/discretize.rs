//! Host-side discretisation of a linear model x' = A x + B u + w, w white with intensity Q_c:
//! the matrix exponential by scaling and squaring of a truncated Taylor series, and Van Loan's
//! block exponentials for B_d and Q_d (C. F. Van Loan, "Computing integrals involving the
//! matrix exponential", IEEE TAC 1978).

use nalgebra::{Matrix4, SMatrix, Vector4};

/// Taylor terms after scaling to ‖M‖₁ ≤ 1/2: the remainder is below 0.5¹⁹/19! ≈ 2e-23.
const TAYLOR_TERMS: usize = 18;

/// e^M for a square matrix with finite entries; the result is non-finite only if e^M overflows.
pub(crate) fn expm<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    // Scaling: e^M = (e^{M/2^s})^{2^s} with ‖M/2^s‖₁ ≤ 1/2.
    let norm = (0..N)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let scaled = m * scale;
    // Truncated series Σ_{k ≤ TAYLOR_TERMS} M^k / k!.
    let mut term = SMatrix::<f64, N, N>::identity();
    let mut sum = term;
    for k in 1..=TAYLOR_TERMS {
        term = term * scaled / k as f64;
        sum += term;
    }
    // Squaring.
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// (A_d, B_d, Q_d) for the sample period `dt` (s) with a zero-order hold on the input:
/// A_d = e^{A dt}, B_d = ∫₀^dt e^{A s} ds B, Q_d = ∫₀^dt e^{A s} Q_c e^{Aᵀ s} ds.
pub(crate) fn discretize(
    a: &Matrix4<f64>,
    b: &Vector4<f64>,
    q_c: &Matrix4<f64>,
    dt: f64,
) -> (Matrix4<f64>, Vector4<f64>, Matrix4<f64>) {
    // exp([[A, B], [0, 0]] dt) = [[A_d, B_d], [0, 1]].
    let mut input = SMatrix::<f64, 5, 5>::zeros();
    input.fixed_view_mut::<4, 4>(0, 0).copy_from(a);
    input.fixed_view_mut::<4, 1>(0, 4).copy_from(b);
    let input = expm(&(input * dt));
    let a_d: Matrix4<f64> = input.fixed_view::<4, 4>(0, 0).into();
    let b_d: Vector4<f64> = input.fixed_view::<4, 1>(0, 4).into();

    // exp([[−A, Q_c], [0, Aᵀ]] dt) = [[·, F12], [0, F22]], F22 = A_dᵀ, Q_d = F22ᵀ F12.
    let mut noise = SMatrix::<f64, 8, 8>::zeros();
    noise.fixed_view_mut::<4, 4>(0, 0).copy_from(&(-a));
    noise.fixed_view_mut::<4, 4>(0, 4).copy_from(q_c);
    noise.fixed_view_mut::<4, 4>(4, 4).copy_from(&a.transpose());
    let noise = expm(&(noise * dt));
    let f12: Matrix4<f64> = noise.fixed_view::<4, 4>(0, 4).into();
    let f22: Matrix4<f64> = noise.fixed_view::<4, 4>(4, 4).into();
    let q_d = f22.transpose() * f12;
    // Exactly symmetric, as the filter checks.
    let q_d = (q_d + q_d.transpose()) * 0.5;
    (a_d, b_d, q_d)
}
