//! The backward pass's arithmetic at one knot: the Gauss–Newton expansion of Q (paper eq.
//! 9–13) and the value function (15)–(17) a policy leaves, in fixed-size loops that compute
//! each symmetric matrix (Q_xx, V_xx) once per entry pair and read columns, which are
//! contiguous, instead of building transposes.

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::Linearization;

/// The quadratic model of Q(δx, δu) at one knot.
pub(super) struct QExpansion<const NX: usize, const NU: usize> {
    /// Q_x = l_x + f_xᵀV'_x.
    pub(super) q_x: SVector<f64, NX>,
    /// Q_u = l_u + f_uᵀV'_x.
    pub(super) q_u: SVector<f64, NU>,
    /// Q_xx = l_xx + f_xᵀV'_xx f_x, exactly symmetric.
    pub(super) q_xx: SMatrix<f64, NX, NX>,
    /// Q_ux = l_ux + f_uᵀV'_xx f_x.
    pub(super) q_ux: SMatrix<f64, NU, NX>,
    /// Q_uu = l_uu + f_uᵀV'_xx f_u, exactly symmetric.
    pub(super) q_uu: SMatrix<f64, NU, NU>,
}

/// The columns of a fixed-size matrix, each contiguous (nalgebra stores them so).
#[inline(always)]
pub(super) fn columns<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> &[[f64; R]; C] {
    &m.data.0
}

/// a·b, the products summed in two interleaved lanes (even and odd rows), which the compiler
/// maps onto packed SIMD registers instead of one serial chain of additions.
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

/// M·f as the sum of M's columns scaled by f's entries: every row of the result accumulates
/// independently, so the rows share packed SIMD registers.
#[inline(always)]
fn matrix_vector<const N: usize>(m: &[[f64; N]; N], f: &[f64; N]) -> [f64; N] {
    let mut w = [0.0; N];
    if N == 0 {
        return w;
    }
    for i in 0..N {
        w[i] = m[0][i] * f[0];
    }
    for l in 1..N {
        for i in 0..N {
            w[i] += m[l][i] * f[l];
        }
    }
    w
}

/// Q's expansion from the cost's derivatives `c`, the linearisation `lin` and the next knot's
/// value gradient `v_x` and (symmetric) Hessian `v_xx`. V'_xx·f_x and V'_xx·f_u are formed a
/// column at a time and each column is used at once: Q_xx's upper triangle, Q_ux, Q_uu's
/// upper triangle. The cost Hessians' off-diagonal pairs enter as their mean, as a
/// symmetrised Q_xx, Q_uu would have them.
#[inline(always)]
pub(super) fn expand<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    v_x: &SVector<f64, NX>,
    v_xx: &SMatrix<f64, NX, NX>,
) -> QExpansion<NX, NU> {
    let (f_x, f_u, v) = (columns(&lin.f_x), columns(&lin.f_u), columns(v_xx));
    let v_x = &columns(v_x)[0];
    let mut q_xx = SMatrix::<f64, NX, NX>::zeros();
    let mut q_ux = SMatrix::<f64, NU, NX>::zeros();
    for j in 0..NX {
        let w = matrix_vector(v, &f_x[j]);
        for i in 0..j {
            let l = 0.5 * (c.l_xx[(i, j)] + c.l_xx[(j, i)]);
            let q = l + dot(&f_x[i], &w);
            q_xx[(i, j)] = q;
            q_xx[(j, i)] = q;
        }
        q_xx[(j, j)] = c.l_xx[(j, j)] + dot(&f_x[j], &w);
        for a in 0..NU {
            q_ux[(a, j)] = c.l_ux[(a, j)] + dot(&f_u[a], &w);
        }
    }
    let mut q_uu = SMatrix::<f64, NU, NU>::zeros();
    for b in 0..NU {
        let w = matrix_vector(v, &f_u[b]);
        for a in 0..b {
            let l = 0.5 * (c.l_uu[(a, b)] + c.l_uu[(b, a)]);
            let q = l + dot(&f_u[a], &w);
            q_uu[(a, b)] = q;
            q_uu[(b, a)] = q;
        }
        q_uu[(b, b)] = c.l_uu[(b, b)] + dot(&f_u[b], &w);
    }
    QExpansion {
        q_x: SVector::from_fn(|i, _| c.l_x[i] + dot(&f_x[i], v_x)),
        q_u: SVector::from_fn(|a, _| c.l_u[a] + dot(&f_u[a], v_x)),
        q_xx,
        q_ux,
        q_uu,
    }
}

/// The value function at the knot under the policy δu = step + gain·δx, in the form that stays
/// exact when the step is clamped (Tassa 2014): V_x = Q_x + Kᵀ(Q_uu k + Q_u) + Q_uxᵀk and
/// V_xx = Q_xx + KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK (computed once per symmetric pair). Adds the
/// step's terms k·Q_u and ½k·Q_uu k to `expected`.
#[inline(always)]
pub(super) fn value_update<const NX: usize, const NU: usize>(
    q: &QExpansion<NX, NU>,
    step: &SVector<f64, NU>,
    gain: &SMatrix<f64, NU, NX>,
    expected: &mut [f64; 2],
    v_x: &mut SVector<f64, NX>,
    v_xx: &mut SMatrix<f64, NX, NX>,
) {
    let q_uu = columns(&q.q_uu);
    // Q_uu k (Q_uu is symmetric: its columns are its rows).
    let q_uu_step: [f64; NU] = std::array::from_fn(|a| dot(&q_uu[a], &columns(step)[0]));
    let step_entries = &columns(step)[0];
    expected[0] += dot(step_entries, &columns(&q.q_u)[0]);
    expected[1] += 0.5 * dot(step_entries, &q_uu_step);
    // Q_uu K + Q_ux: what multiplies Kᵀ on the left in V_xx, and Q_uu k + Q_u, what
    // multiplies it in V_x.
    let gain_columns = columns(gain);
    let mut left = q.q_ux;
    for j in 0..NX {
        for a in 0..NU {
            left[(a, j)] += dot(&q_uu[a], &gain_columns[j]);
        }
    }
    let pull: [f64; NU] = std::array::from_fn(|a| q_uu_step[a] + q.q_u[a]);
    for i in 0..NX {
        let mut g = q.q_x[i];
        for a in 0..NU {
            g += gain[(a, i)] * pull[a] + q.q_ux[(a, i)] * step[a];
        }
        v_x[i] = g;
    }
    for j in 0..NX {
        for i in 0..=j {
            let mut h = q.q_xx[(i, j)];
            for a in 0..NU {
                h += gain[(a, i)] * left[(a, j)] + q.q_ux[(a, i)] * gain[(a, j)];
            }
            v_xx[(i, j)] = h;
            v_xx[(j, i)] = h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic, well-scaled test numbers in (−1, 1).
    fn numbers(seed: u64) -> impl FnMut() -> f64 {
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

        let q = expand(&c, &lin, &v_x, &v_xx);
        close(&q.q_x, &(c.l_x + f_x.transpose() * v_x));
        close(&q.q_u, &(c.l_u + f_u.transpose() * v_x));
        let want_q_xx = (c.l_xx + c.l_xx.transpose()) * 0.5 + f_x.transpose() * v_xx * f_x;
        close(&q.q_xx, &want_q_xx);
        assert_eq!(q.q_xx, q.q_xx.transpose());
        close(&q.q_ux, &(c.l_ux + f_u.transpose() * v_xx * f_x));
        close(&q.q_uu, &(c.l_uu + f_u.transpose() * v_xx * f_u));
        assert_eq!(q.q_uu, q.q_uu.transpose());

        let step = SVector::<f64, NU>::from_fn(|_, _| r());
        let gain = SMatrix::<f64, NU, NX>::from_fn(|_, _| r());
        let (mut expected, mut new_v_x, mut new_v_xx) = ([0.0; 2], v_x, v_xx);
        value_update(&q, &step, &gain, &mut expected, &mut new_v_x, &mut new_v_xx);
        let (q_uu, q_ux) = (q.q_uu, q.q_ux);
        let q_uu_step = q_uu * step;
        let want_v_x = q.q_x
            + gain.transpose() * q_uu_step
            + gain.transpose() * q.q_u
            + q_ux.transpose() * step;
        let cross = gain.transpose() * q_ux;
        let want_v_xx = q.q_xx + gain.transpose() * q_uu * gain + cross + cross.transpose();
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
            let w = SVector::from(matrix_vector(columns(&m), &columns(&a)[0]));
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
