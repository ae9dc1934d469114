//! The backward pass's arithmetic at one knot: the Gauss–Newton expansion of Q (paper eq.
//! 9–13) and the value function (15)–(17) a policy leaves, in fixed-size loops that compute
//! each symmetric matrix (Q_uu, Q_xx, V_xx) once per entry pair and read columns, which are
//! contiguous, instead of building transposes. The control part of Q comes first (the step
//! needs it); Q_x and Q_xx are formed inside the value update, each entry used as it is made,
//! so that no NX × NX intermediate is held across the step's computation.

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::Linearization;

/// The control part of Q's quadratic model at one knot: what the step and the gains need.
pub(super) struct ControlExpansion<const NX: usize, const NU: usize> {
    /// Q_u = l_u + f_uᵀV'_x.
    pub(super) q_u: SVector<f64, NU>,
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

/// Q's control part from the cost's derivatives `c`, the linearisation `lin` and the next
/// knot's value gradient `v_x` and (symmetric) Hessian `v_xx`: V'_xx·f_u a column at a time,
/// each column used at once for Q_ux and Q_uu's upper triangle. l_uu's off-diagonal pairs
/// enter as their mean, as a symmetrised Q_uu would have them.
#[inline(always)]
pub(super) fn expand_control<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    v_x: &SVector<f64, NX>,
    v_xx: &SMatrix<f64, NX, NX>,
) -> ControlExpansion<NX, NU> {
    let (f_x, f_u, v) = (columns(&lin.f_x), columns(&lin.f_u), columns(v_xx));
    let mut q_ux = SMatrix::<f64, NU, NX>::zeros();
    let mut q_uu = SMatrix::<f64, NU, NU>::zeros();
    for b in 0..NU {
        let w = matrix_vector(v, &f_u[b]);
        for j in 0..NX {
            q_ux[(b, j)] = c.l_ux[(b, j)] + dot(&w, &f_x[j]);
        }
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
    }
}

/// The value function at the knot under the policy δu = step + gain·δx, in the form that stays
/// exact when the step is clamped (Tassa 2014): V_x = Q_x + Kᵀ(Q_uu k + Q_u) + Q_uxᵀk and
/// V_xx = Q_xx + KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK, with Q_x = l_x + f_xᵀV'_x and
/// Q_xx = l_xx + f_xᵀV'_xx f_x formed on the way: V'_xx·f_x a column at a time, each column
/// giving one column of V_xx's upper triangle (mirrored below). l_xx's off-diagonal pairs
/// enter as their mean. `q` is the knot's [`expand_control`] of the same `v_x`, `v_xx`,
/// which the result replaces; the step's terms k·Q_u and ½k·Q_uu k are added to `expected`.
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
    let mut left = q.q_ux;
    for j in 0..NX {
        for a in 0..NU {
            left[(a, j)] += dot(&q_uu[a], &gain_columns[j]);
        }
    }
    let pull: [f64; NU] = std::array::from_fn(|a| q_uu_step[a] + q.q_u[a]);
    let next_v_x = &columns(v_x)[0];
    let new_v_x = SVector::<f64, NX>::from_fn(|i, _| {
        let mut g = c.l_x[i] + dot(&f_x[i], next_v_x);
        for a in 0..NU {
            g += gain[(a, i)] * pull[a] + q.q_ux[(a, i)] * step[a];
        }
        g
    });
    let mut new_v_xx = SMatrix::<f64, NX, NX>::zeros();
    let (v, q_ux) = (columns(v_xx), columns(&q.q_ux));
    for j in 0..NX {
        let w = matrix_vector(v, &f_x[j]);
        // The policy's terms of V_xx(i, j): K_iᵀ(Q_uu K + Q_ux)_j + Q_ux,iᵀK_j.
        let (left_j, gain_j) = (&columns(&left)[j], &gain_columns[j]);
        let policy = |i: usize| dot(&gain_columns[i], left_j) + dot(&q_ux[i], gain_j);
        for i in 0..j {
            let l = 0.5 * (c.l_xx[(i, j)] + c.l_xx[(j, i)]);
            let h = l + dot(&f_x[i], &w) + policy(i);
            new_v_xx[(i, j)] = h;
            new_v_xx[(j, i)] = h;
        }
        new_v_xx[(j, j)] = c.l_xx[(j, j)] + dot(&f_x[j], &w) + policy(j);
    }
    *v_x = new_v_x;
    *v_xx = new_v_xx;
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
