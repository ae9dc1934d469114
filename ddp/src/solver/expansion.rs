//! The backward pass's arithmetic at one knot: the Gauss–Newton expansion of Q (paper eq.
//! 9–13) and the value function (15)–(17) a policy leaves, in fixed-size loops over columns
//! (contiguous in nalgebra's storage). Products are linear combinations of columns, each row
//! accumulating on its own, so that a column fills SIMD registers; f_xᵀV'_xx is formed once
//! per knot (as the transpose of V'_xx f_x) and serves Q_ux and Q_xx. The control part of Q
//! comes first (the step needs it); Q_x and Q_xx are formed in the value update. `avx`'s
//! kernel performs the same operations in the same order.

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::Linearization;

/// The control part of Q's quadratic model at one knot, what the step and the gains need, and
/// the product the value update forms Q_xx from.
pub(super) struct ControlExpansion<const NX: usize, const NU: usize> {
    /// Q_u = l_u + f_uᵀV'_x.
    pub(super) q_u: SVector<f64, NU>,
    /// Q_ux = l_ux + f_uᵀV'_xx f_x.
    pub(super) q_ux: SMatrix<f64, NU, NX>,
    /// Q_uu = l_uu + f_uᵀV'_xx f_u, exactly symmetric.
    pub(super) q_uu: SMatrix<f64, NU, NU>,
    /// The columns of (V'_xx f_x)ᵀ = f_xᵀV'_xx.
    pub(super) f_x_t_v_xx: [[f64; NX]; NX],
}

/// The columns of a fixed-size matrix, each contiguous (nalgebra stores them so).
#[inline(always)]
pub(super) fn columns<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> &[[f64; R]; C] {
    &m.data.0
}

/// a·b, the products summed in two interleaved lanes (even and odd rows).
#[inline(always)]
pub(super) fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    match N {
        0 => 0.0,
        1 => a[0] * b[0],
        _ => {
            let (mut even, mut odd) = (a[0] * b[0], a[1] * b[1]);
            let mut l = 2;
            while l + 1 < N {
                even += a[l] * b[l];
                odd += a[l + 1] * b[l + 1];
                l += 2;
            }
            if l < N {
                even += a[l] * b[l];
            }
            even + odd
        }
    }
}

/// Σ_l m[l]·y[l]: M·y from M's columns `m`, every row accumulating independently.
#[inline(always)]
fn combine<const N: usize, const C: usize>(m: &[[f64; N]; C], y: &[f64; C]) -> [f64; N] {
    let mut w = [0.0; N];
    if C == 0 {
        return w;
    }
    for i in 0..N {
        w[i] = m[0][i] * y[0];
    }
    for l in 1..C {
        for i in 0..N {
            w[i] += m[l][i] * y[l];
        }
    }
    w
}

/// The columns of the transpose of the matrix whose columns are `m`.
#[inline(always)]
fn transpose<const R: usize, const C: usize>(m: &[[f64; R]; C]) -> [[f64; C]; R] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]))
}

/// Q's control part from the cost's derivatives `c`, the linearisation `lin` and the next
/// knot's value gradient `v_x` and (symmetric) Hessian `v_xx`: Q_ux = l_ux + ((V'_xx f_x)ᵀf_u)ᵀ,
/// and Q_uu from V'_xx f_u, its upper triangle mirrored. l_uu's off-diagonal pairs enter as
/// their mean, as a symmetrised Q_uu would have them.
#[inline(always)]
pub(super) fn expand_control<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    v_x: &SVector<f64, NX>,
    v_xx: &SMatrix<f64, NX, NX>,
) -> ControlExpansion<NX, NU> {
    let (f_x, f_u, v) = (columns(&lin.f_x), columns(&lin.f_u), columns(v_xx));
    let v_f_x: [[f64; NX]; NX] = std::array::from_fn(|j| combine(v, &f_x[j]));
    let f_x_t_v_xx = transpose(&v_f_x);
    let mut q_ux = SMatrix::<f64, NU, NX>::zeros();
    let mut q_uu = SMatrix::<f64, NU, NU>::zeros();
    for b in 0..NU {
        let q_xu = combine(&f_x_t_v_xx, &f_u[b]);
        for i in 0..NX {
            q_ux[(b, i)] = c.l_ux[(b, i)] + q_xu[i];
        }
        let w = combine(v, &f_u[b]);
        for a in 0..b {
            let l = 0.5 * (c.l_uu[(a, b)] + c.l_uu[(b, a)]);
            let q = l + dot(&f_u[a], &w);
            q_uu[(a, b)] = q;
            q_uu[(b, a)] = q;
        }
        q_uu[(b, b)] = c.l_uu[(b, b)] + dot(&f_u[b], &w);
    }
    let v_x = &columns(v_x)[0];
    ControlExpansion {
        q_u: SVector::from_fn(|a, _| c.l_u[a] + dot(&f_u[a], v_x)),
        q_ux,
        q_uu,
        f_x_t_v_xx,
    }
}

/// The value function at the knot under the policy δu = step + gain·δx, in the form that stays
/// exact when the step is clamped (Tassa 2014): V_x = Q_x + Kᵀ(Q_uu k + Q_u) + Q_uxᵀk and
/// V_xx = Q_xx + KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK, with Q_x = l_x + f_xᵀV'_x and
/// Q_xx = l_xx + (f_xᵀV'_xx) f_x formed on the way. V_xx is Q_xx's symmetric part (l_xx's
/// asymmetric part drops) plus the policy's terms as ½(KᵀR + RᵀK), R = 2Q_ux + Q_uu K,
/// exactly symmetric. `q` is the knot's [`expand_control`] of the same `v_x`, `v_xx`, which
/// the result replaces; the step's terms k·Q_u and ½k·Q_uu k are added to `expected`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn value_update<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    q: &ControlExpansion<NX, NU>,
    step: &SVector<f64, NU>,
    gain: &SMatrix<f64, NU, NX>,
    expected: &mut [f64; 2],
    v_x: &mut SVector<f64, NX>,
    v_xx: &mut SMatrix<f64, NX, NX>,
) {
    let (f_x, q_uu) = (columns(&lin.f_x), columns(&q.q_uu));
    let step_entries = &columns(step)[0];
    // Q_uu k (Q_uu is symmetric: its columns are its rows).
    let q_uu_step: [f64; NU] = std::array::from_fn(|a| dot(&q_uu[a], step_entries));
    expected[0] += dot(step_entries, &columns(&q.q_u)[0]);
    expected[1] += 0.5 * dot(step_entries, &q_uu_step);
    // Q_uu K + Q_ux: what multiplies Kᵀ on the left in V_xx, and Q_uu k + Q_u, what
    // multiplies it in V_x.
    let gain_columns = columns(gain);
    let pull: [f64; NU] = std::array::from_fn(|a| q_uu_step[a] + q.q_u[a]);
    let next_v_x = &columns(v_x)[0];
    let new_v_x = SVector::<f64, NX>::from_fn(|i, _| {
        let mut g = c.l_x[i] + dot(&f_x[i], next_v_x);
        for a in 0..NU {
            g += gain[(a, i)] * pull[a] + q.q_ux[(a, i)] * step[a];
        }
        g
    });
    // KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK = ½(KᵀR + RᵀK) with R = 2Q_ux + Q_uu K: symmetric as it is
    // formed, so only l_xx + f_xᵀV'_xx f_x needs its symmetric part taken, and that does not
    // wait for the step.
    let r: [[f64; NU]; NX] = std::array::from_fn(|j| {
        std::array::from_fn(|a| (q.q_ux[(a, j)] + q.q_ux[(a, j)]) + dot(&q_uu[a], &gain_columns[j]))
    });
    let l_xx = columns(&c.l_xx);
    let whole: [[f64; NX]; NX] = std::array::from_fn(|j| {
        let mut column = combine(&q.f_x_t_v_xx, &f_x[j]);
        for i in 0..NX {
            column[i] += l_xx[j][i];
        }
        column
    });
    *v_x = new_v_x;
    *v_xx = SMatrix::from_fn(|i, j| {
        let policy = (0..NU)
            .map(|a| gain[(a, i)] * r[j][a] + r[i][a] * gain[(a, j)])
            .reduce(|sum, term| sum + term)
            .unwrap_or(0.0);
        0.5 * ((whole[j][i] + whole[i][j]) + policy)
    });
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Deterministic, well-scaled test numbers in (−1, 1) (also the sweep's tests').
    pub(in crate::solver) fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn close<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) {
        let scale = b.amax().max(1.0);
        assert!((a - b).amax() <= 1e-13 * scale, "{a} vs {b}");
    }

    /// The loops against the textbook products (eq. 9–13, 15–17 with nalgebra's operators and
    /// an explicit symmetrisation), for NX = 4 with one and with two controls and for NX = 3
    /// with two.
    fn against_products<const NX: usize, const NU: usize>(seed: u64) {
        let mut r = numbers(seed);
        let lin = Linearization::<NX, NU> {
            f: SVector::from_fn(|_, _| r()),
            f_x: SMatrix::from_fn(|_, _| r()),
            f_u: SMatrix::from_fn(|_, _| r()),
        };
        let a = SMatrix::<f64, NX, NX>::from_fn(|_, _| r());
        // An asymmetric cost Hessian l_xx enters as its symmetric part.
        let l_xx = a * a.transpose() + SMatrix::from_fn(|i, j| if i < j { 0.1 } else { 0.0 });
        let b = SMatrix::<f64, NU, NU>::from_fn(|_, _| r());
        let c = CostDerivatives::<NX, NU> {
            value: r(),
            l_x: SVector::from_fn(|_, _| r()),
            l_u: SVector::from_fn(|_, _| r()),
            l_xx,
            l_uu: b * b.transpose() + SMatrix::identity(),
            l_ux: SMatrix::from_fn(|_, _| r()),
        };
        let v = SMatrix::<f64, NX, NX>::from_fn(|_, _| r());
        let v_xx = v * v.transpose();
        let v_xx = (v_xx + v_xx.transpose()) * 0.5;
        let v_x = SVector::<f64, NX>::from_fn(|_, _| r());
        let (f_x, f_u) = (lin.f_x, lin.f_u);

        let q = expand_control(&c, &lin, &v_x, &v_xx);
        close(&q.q_u, &(c.l_u + f_u.transpose() * v_x));
        close(&q.q_ux, &(c.l_ux + f_u.transpose() * v_xx * f_x));
        close(&q.q_uu, &(c.l_uu + f_u.transpose() * v_xx * f_u));
        assert_eq!(q.q_uu, q.q_uu.transpose());

        let step = SVector::<f64, NU>::from_fn(|_, _| r());
        let gain = SMatrix::<f64, NU, NX>::from_fn(|_, _| r());
        let (mut expected, mut new_v_x, mut new_v_xx) = ([0.0; 2], v_x, v_xx);
        value_update(
            &c,
            &lin,
            &q,
            &step,
            &gain,
            &mut expected,
            &mut new_v_x,
            &mut new_v_xx,
        );
        let q_x = c.l_x + f_x.transpose() * v_x;
        let q_xx = (c.l_xx + c.l_xx.transpose()) * 0.5 + f_x.transpose() * v_xx * f_x;
        let (q_uu, q_ux) = (q.q_uu, q.q_ux);
        let q_uu_step = q_uu * step;
        let want_v_x =
            q_x + gain.transpose() * q_uu_step + gain.transpose() * q.q_u + q_ux.transpose() * step;
        let cross = gain.transpose() * q_ux;
        let want_v_xx = q_xx + gain.transpose() * q_uu * gain + cross + cross.transpose();
        close(&new_v_x, &want_v_x);
        close(&new_v_xx, &((want_v_xx + want_v_xx.transpose()) * 0.5));
        assert_eq!(new_v_xx, new_v_xx.transpose());
        assert!((expected[0] - step.dot(&q.q_u)).abs() <= 1e-14);
        assert!((expected[1] - 0.5 * step.dot(&q_uu_step)).abs() <= 1e-14);
    }

    #[test]
    fn loops_match_the_matrix_products() {
        for seed in 1..20 {
            against_products::<4, 1>(seed);
            against_products::<4, 2>(seed);
            against_products::<3, 2>(seed);
            against_products::<5, 3>(seed);
        }
    }

    /// The two-lane dot product and the column-wise matrix–vector product against nalgebra's,
    /// for odd and even sizes.
    #[test]
    fn dot_and_matrix_vector_match_nalgebra() {
        fn check<const N: usize>(seed: u64) {
            let mut r = numbers(seed);
            let m = SMatrix::<f64, N, N>::from_fn(|_, _| r());
            let (a, b) = (
                SVector::<f64, N>::from_fn(|_, _| r()),
                SVector::<f64, N>::from_fn(|_, _| r()),
            );
            assert!((dot(&columns(&a)[0], &columns(&b)[0]) - a.dot(&b)).abs() <= 1e-14);
            let w = SVector::from(combine(columns(&m), &columns(&a)[0]));
            close(&w, &(m * a));
        }
        for seed in 1..10 {
            check::<1>(seed);
            check::<2>(seed);
            check::<3>(seed);
            check::<4>(seed);
            check::<7>(seed);
        }
    }
}
