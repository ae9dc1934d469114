//! Explicit Euler and RK4, each with its chain rule through its stages for models with an
//! analytic Jacobian (semi-implicit Euler is in `semi_implicit`).

use nalgebra::{SMatrix, SVector};

use crate::continuous::{ContinuousDynamics, Integrator};
use crate::{Linearization, Scalar};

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
