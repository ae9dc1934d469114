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
    /// Q_uu = l_uu + f_uᵀV'_xx f_u.
    pub(super) q_uu: SMatrix<f64, NU, NU>,
}

/// Σ_l a[(l, i)]·b[(l, j)]: column i of `a` against column j of `b`.
#[inline(always)]
fn column_dot<const N: usize, const CA: usize, const CB: usize>(
    a: &SMatrix<f64, N, CA>,
    i: usize,
    b: &SMatrix<f64, N, CB>,
    j: usize,
) -> f64 {
    let (a, b) = (
        &a.as_slice()[i * N..(i + 1) * N],
        &b.as_slice()[j * N..(j + 1) * N],
    );
    let mut sum = 0.0;
    for l in 0..N {
        sum += a[l] * b[l];
    }
    sum
}

/// Q's expansion from the cost's derivatives `c`, the linearisation `lin` and the next knot's
/// value gradient `v_x` and (symmetric) Hessian `v_xx`. The cost Hessian's off-diagonal
/// pairs enter as their mean, as a symmetrised Q_xx would have them.
#[inline(always)]
pub(super) fn expand<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    v_x: &SVector<f64, NX>,
    v_xx: &SMatrix<f64, NX, NX>,
) -> QExpansion<NX, NU> {
    let (f_x, f_u) = (&lin.f_x, &lin.f_u);
    let v_xx_f_x = v_xx * f_x;
    let v_xx_f_u = v_xx * f_u;
    let mut q_xx = SMatrix::<f64, NX, NX>::zeros();
    for j in 0..NX {
        for i in 0..j {
            let l = 0.5 * (c.l_xx[(i, j)] + c.l_xx[(j, i)]);
            let q = l + column_dot(f_x, i, &v_xx_f_x, j);
            q_xx[(i, j)] = q;
            q_xx[(j, i)] = q;
        }
        q_xx[(j, j)] = c.l_xx[(j, j)] + column_dot(f_x, j, &v_xx_f_x, j);
    }
    let v_x_matrix = SMatrix::<f64, NX, 1>::from_column_slice(v_x.as_slice());
    QExpansion {
        q_x: SVector::from_fn(|i, _| c.l_x[i] + column_dot(f_x, i, &v_x_matrix, 0)),
        q_u: SVector::from_fn(|a, _| c.l_u[a] + column_dot(f_u, a, &v_x_matrix, 0)),
        q_xx,
        q_ux: SMatrix::from_fn(|a, j| c.l_ux[(a, j)] + column_dot(f_u, a, &v_xx_f_x, j)),
        q_uu: SMatrix::from_fn(|a, b| c.l_uu[(a, b)] + column_dot(f_u, a, &v_xx_f_u, b)),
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
    let q_uu_step = q.q_uu * step;
    expected[0] += step.dot(&q.q_u);
    expected[1] += 0.5 * step.dot(&q_uu_step);
    // Q_uu K + Q_ux: what multiplies Kᵀ on the left in V_xx.
    let left = q.q_uu * gain + q.q_ux;
    for i in 0..NX {
        let mut g = q.q_x[i];
        for a in 0..NU {
            g += gain[(a, i)] * (q_uu_step[a] + q.q_u[a]) + q.q_ux[(a, i)] * step[a];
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
    /// an explicit symmetrisation), for NX = 4 with one and with two controls.
    fn against_products<const NU: usize>(seed: u64) {
        let mut r = numbers(seed);
        let lin = Linearization::<4, NU> {
            f: SVector::from_fn(|_, _| r()),
            f_x: SMatrix::from_fn(|_, _| r()),
            f_u: SMatrix::from_fn(|_, _| r()),
        };
        let a = SMatrix::<f64, 4, 4>::from_fn(|_, _| r());
        let l_xx = a * a.transpose();
        let b = SMatrix::<f64, NU, NU>::from_fn(|_, _| r());
        let c = CostDerivatives::<4, NU> {
            value: r(),
            l_x: SVector::from_fn(|_, _| r()),
            l_u: SVector::from_fn(|_, _| r()),
            l_xx,
            l_uu: b * b.transpose() + SMatrix::identity(),
            l_ux: SMatrix::from_fn(|_, _| r()),
        };
        let v = SMatrix::<f64, 4, 4>::from_fn(|_, _| r());
        let v_xx = v * v.transpose();
        let v_x = SVector::<f64, 4>::from_fn(|_, _| r());
        let (f_x, f_u) = (lin.f_x, lin.f_u);

        let q = expand(&c, &lin, &v_x, &v_xx);
        close(&q.q_x, &(c.l_x + f_x.transpose() * v_x));
        close(&q.q_u, &(c.l_u + f_u.transpose() * v_x));
        close(&q.q_xx, &(c.l_xx + f_x.transpose() * v_xx * f_x));
        assert_eq!(q.q_xx, q.q_xx.transpose());
        close(&q.q_ux, &(c.l_ux + f_u.transpose() * v_xx * f_x));
        close(&q.q_uu, &(c.l_uu + f_u.transpose() * v_xx * f_u));

        let step = SVector::<f64, NU>::from_fn(|_, _| r());
        let gain = SMatrix::<f64, NU, 4>::from_fn(|_, _| r());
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
            against_products::<1>(seed);
            against_products::<2>(seed);
        }
    }
}
