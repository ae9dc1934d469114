//! The integration rules of this crate: explicit Euler, semi-implicit Euler and RK4, each
//! with its chain rule through its stages for models with an analytic Jacobian.

use nalgebra::{SMatrix, SVector};

use crate::continuous::{ContinuousDynamics, Integrator};
use crate::{Linearization, Scalar};

/// True when every component that is not a velocity has its rate in the state
/// ([`ContinuousDynamics::velocity_of`]).
#[inline(always)]
fn reads_all_rates<M, const NX: usize, const NU: usize>(model: &M) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    (0..NX).all(|i| model.is_velocity(i) || model.velocity_of(i).is_some())
}

/// Rows `rows` of the tangents (∂x/∂x₀, ∂x/∂u) after one explicit stage x' = x + dt·ẋ(x):
/// row i of (M_x + dt·A·M_x, M_u + dt·(A·M_u + B)) for the rows where `rows(i)`, the others
/// unchanged. `c` holds A = ∂ẋ/∂x and B = ∂ẋ/∂u at the stage's state; the products with the
/// entries of A that `nonzeros` marks as structural zeros are left out (the same sums: they add
/// only zeros). A selected row costs at most one row-times-matrix product, NX·(NX + NU)
/// multiplications.
#[inline(always)]
fn advance_tangent_rows<const NX: usize, const NU: usize>(
    c: &Linearization<NX, NU>,
    nonzeros: &[[bool; NX]; NX],
    dt: f64,
    rows: impl Fn(usize) -> bool,
    out: &mut Linearization<NX, NU>,
) {
    let (m_x, m_u) = (out.f_x, out.f_u);
    for i in 0..NX {
        if !rows(i) {
            continue;
        }
        for j in 0..NX {
            // −0 is the identity of addition (+0 is not: +0 + −0 = +0), so the first product
            // is the sum's first value.
            let mut d = -0.0;
            for l in 0..NX {
                if nonzeros[i][l] {
                    d += c.f_x[(i, l)] * m_x[(l, j)];
                }
            }
            out.f_x[(i, j)] = m_x[(i, j)] + d * dt;
        }
        for j in 0..NU {
            let mut d = c.f_u[(i, j)];
            for l in 0..NX {
                if nonzeros[i][l] {
                    d += c.f_x[(i, l)] * m_u[(l, j)];
                }
            }
            out.f_u[(i, j)] = m_u[(i, j)] + d * dt;
        }
    }
}

/// Rows `rows` of the tangents after an explicit stage taken from the start of the step, where
/// they are the identity and zero: row i of (I + dt·A, dt·B), the others left as they are
/// (the caller has set them to the identity and zero). The same numbers as
/// [`advance_tangent_rows`] from (I, 0), without its products.
#[inline(always)]
fn first_tangent_rows<const NX: usize, const NU: usize>(
    c: &Linearization<NX, NU>,
    dt: f64,
    rows: impl Fn(usize) -> bool,
    out: &mut Linearization<NX, NU>,
) {
    for i in 0..NX {
        if !rows(i) {
            continue;
        }
        for j in 0..NX {
            let identity = if i == j { 1.0 } else { 0.0 };
            out.f_x[(i, j)] = identity + c.f_x[(i, j)] * dt;
        }
        for j in 0..NU {
            out.f_u[(i, j)] = c.f_u[(i, j)] * dt;
        }
    }
}

/// Explicit (forward) Euler: x⁺ = x + dt·f(x, u). First order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExplicitEuler;

impl Integrator for ExplicitEuler {
    #[inline]
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar,
    {
        let xdot = model.derivative(x, u);
        x + xdot * S::from(dt)
    }

    fn linearize<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        let mut c = Linearization::default();
        if !model.jacobian(x, u, &mut c) {
            return false;
        }
        out.f = x + c.f * dt;
        out.f_x = SMatrix::identity() + c.f_x * dt;
        out.f_u = c.f_u * dt;
        true
    }
}

/// Semi-implicit (symplectic) Euler: velocities first, v⁺ = v + dt·a(x, u), then the other
/// components with the new velocities, p⁺ = p + dt·f_p(x with v⁺, u). First order, but it keeps
/// the energy of an undamped oscillator bounded where explicit Euler makes it grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SemiImplicitEuler;

impl Integrator for SemiImplicitEuler {
    #[inline]
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar,
    {
        let dt = S::from(dt);
        let xdot = model.derivative(x, u);
        let mut with_new_velocities = *x;
        for i in 0..NX {
            if model.is_velocity(i) {
                with_new_velocities[i] = x[i] + xdot[i] * dt;
            }
        }
        // The rates that are not state velocities need the model at the new velocities.
        let xdot_new = if reads_all_rates(model) {
            with_new_velocities
        } else {
            model.derivative(&with_new_velocities, u)
        };
        let mut next = with_new_velocities;
        for i in 0..NX {
            if !model.is_velocity(i) {
                let rate = match model.velocity_of(i) {
                    Some(j) => with_new_velocities[j],
                    None => xdot_new[i],
                };
                next[i] = x[i] + rate * dt;
            }
        }
        next
    }

    fn linearize<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        // From the identity: the stages' tangents are the step's Jacobian.
        out.f = *x;
        out.f_x = SMatrix::identity();
        out.f_u = SMatrix::zeros();
        semi_implicit_tangents(model, u, dt, true, out)
    }

    /// The tangents through the two stages row by row. Stage 1 moves the velocity rows,
    /// x' = x + dt·P_v·ẋ(x): M' = M + dt·P_v·(A₁M + B₁); stage 2 the others with the new
    /// velocities, x⁺ = x' + dt·P_p·ẋ(x'): M⁺ = M' + dt·P_p·(A₂M' + B₂). A step costs NX row
    /// products of NX·(NX + NU) multiplications (fewer with the model's
    /// [`jacobian_nonzeros`](ContinuousDynamics::jacobian_nonzeros)), where the Jacobian of
    /// the step and a chain product cost about twice as many.
    #[inline]
    fn propagate<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        semi_implicit_tangents(model, u, dt, false, out)
    }

    /// The steps in one loop around one inlined copy of the step, so that the model's
    /// coefficients and switches are read and checked once (hoisted out of the loop).
    fn linearize_steps<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        steps: usize,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        out.f = *x;
        out.f_x = SMatrix::identity();
        out.f_u = SMatrix::zeros();
        (0..steps.max(1)).all(|step| semi_implicit_tangents(model, u, dt, step == 0, out))
    }
}

/// One semi-implicit Euler step of `out` (state and tangents, see
/// [`Integrator::propagate`]); `from_identity` when the tangents on entry are (I, 0), which
/// makes stage 1's products trivial.
#[inline(always)]
fn semi_implicit_tangents<M, const NX: usize, const NU: usize>(
    model: &M,
    u: &SVector<f64, NU>,
    dt: f64,
    from_identity: bool,
    out: &mut Linearization<NX, NU>,
) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    let mut c = Linearization::default();
    // Stage 1, velocity rows: v' = v + dt·a(x).
    if !model.jacobian(&out.f, u, &mut c) {
        return false;
    }
    let nonzeros = model.jacobian_nonzeros();
    for i in 0..NX {
        if model.is_velocity(i) {
            out.f[i] += c.f[i] * dt;
        }
    }
    if from_identity {
        first_tangent_rows(&c, dt, |i| model.is_velocity(i), out);
    } else {
        advance_tangent_rows(&c, &nonzeros, dt, |i| model.is_velocity(i), out);
    }
    // Stage 2, the other rows from the state with the new velocities: p⁺ = p + dt·f_p(x').
    // A rate that is a velocity x_j moves its row by dt times row j (A₂'s row is e_j).
    let general = |i: usize| !model.is_velocity(i) && model.velocity_of(i).is_none();
    if !reads_all_rates(model) {
        if !model.jacobian(&out.f, u, &mut c) {
            return false;
        }
        let mid = out.f;
        for i in (0..NX).filter(|&i| general(i)) {
            out.f[i] = mid[i] + c.f[i] * dt;
        }
        advance_tangent_rows(&c, &nonzeros, dt, general, out);
    }
    for i in 0..NX {
        if let (false, Some(j)) = (model.is_velocity(i), model.velocity_of(i)) {
            out.f[i] += out.f[j] * dt;
            for col in 0..NX {
                out.f_x[(i, col)] += out.f_x[(j, col)] * dt;
            }
            for col in 0..NU {
                out.f_u[(i, col)] += out.f_u[(j, col)] * dt;
            }
        }
    }
    true
}

/// Classic fourth-order Runge–Kutta.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rk4;

impl Integrator for Rk4 {
    #[inline]
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar,
    {
        let h = S::from(dt);
        let half = S::from(0.5 * dt);
        let k1 = model.derivative(x, u);
        let k2 = model.derivative(&(x + k1 * half), u);
        let k3 = model.derivative(&(x + k2 * half), u);
        let k4 = model.derivative(&(x + k3 * h), u);
        x + (k1 + (k2 + k3) * S::from(2.0) + k4) * (h * (1.0 / 6.0))
    }

    fn linearize<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        // Stage j: k_j = ẋ(x + c_j·dt·k_{j−1}), dk_j/dx = A_j·(I + c_j·dt·dk_{j−1}/dx),
        // dk_j/du = A_j·c_j·dt·dk_{j−1}/du + B_j; the step is x + dt/6·(k₁ + 2k₂ + 2k₃ + k₄).
        let identity = SMatrix::<f64, NX, NX>::identity();
        let mut c = Linearization::default();
        if !model.jacobian(x, u, &mut c) {
            return false;
        }
        let (mut k, mut k_x, mut k_u) = (c.f, c.f_x, c.f_u);
        let (mut sum, mut sum_x, mut sum_u) = (k, k_x, k_u);
        for (offset, weight) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
            let a = offset * dt;
            if !model.jacobian(&(x + k * a), u, &mut c) {
                return false;
            }
            k_u = c.f_x * (k_u * a) + c.f_u;
            k_x = c.f_x * (identity + k_x * a);
            k = c.f;
            sum += k * weight;
            sum_x += k_x * weight;
            sum_u += k_u * weight;
        }
        out.f = x + sum * (dt / 6.0);
        out.f_x = identity + sum_x * (dt / 6.0);
        out.f_u = sum_u * (dt / 6.0);
        true
    }
}
