//! Continuous-time models and their discretisation.

use nalgebra::{SMatrix, SVector};

use crate::{Dynamics, Linearization, Scalar};

/// A continuous-time model ẋ = f(x, u), written once for every scalar type.
///
/// Discretise it with [`Discretized`] and an [`Integrator`] to get a [`Dynamics`].
pub trait ContinuousDynamics<const NX: usize, const NU: usize> {
    /// The state derivative ẋ (state units per second).
    fn derivative<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX>;

    /// True when state component `index` is a velocity, i.e. the time derivative of another
    /// component. Used by [`SemiImplicitEuler`], which updates velocities first; the default
    /// (no velocities) makes semi-implicit Euler identical to explicit Euler.
    fn is_velocity(&self, index: usize) -> bool {
        let _ = index;
        false
    }

    /// Optional analytic first-order expansion of the continuous model: writes ẋ (state units
    /// per second) into `out.f`, ∂ẋ/∂x into `out.f_x` and ∂ẋ/∂u into `out.f_u`, and returns true.
    /// The default returns false, and [`Discretized`] then differentiates its whole step by AD.
    ///
    /// With it, [`Discretized::linearize`](Dynamics::linearize) chains these Jacobians through the
    /// integrator's stages with no dual numbers (for the screw-cable SEA at 4 sub-steps, several
    /// times cheaper than AD through the step). Check an implementation against AD or finite
    /// differences with [`check::continuous_jacobian_error`](crate::check::continuous_jacobian_error).
    fn jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) -> bool {
        let _ = (x, u, out);
        false
    }
}

impl<const NX: usize, const NU: usize, M: ContinuousDynamics<NX, NU> + ?Sized>
    ContinuousDynamics<NX, NU> for &M
{
    fn derivative<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        (**self).derivative(x, u)
    }
    fn is_velocity(&self, index: usize) -> bool {
        (**self).is_velocity(index)
    }
    fn jacobian(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) -> bool {
        (**self).jacobian(x, u, out)
    }
}

/// A one-step integration rule for a [`ContinuousDynamics`], with u held constant over the step.
pub trait Integrator {
    /// x(t + dt) from x(t), for a step `dt` in seconds.
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar;

    /// f, f_x, f_u of one step `dt` (s) from the model's analytic
    /// [`jacobian`](ContinuousDynamics::jacobian), by the chain rule through the rule's stages.
    /// Returns false when the model (or this rule: the default) provides none; the caller then
    /// uses AD. The three rules of this crate implement it.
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
        let _ = (model, x, u, dt, out);
        false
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
        let xdot_new = model.derivative(&with_new_velocities, u);
        let mut next = with_new_velocities;
        for i in 0..NX {
            if !model.is_velocity(i) {
                next[i] = x[i] + xdot_new[i] * dt;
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
        let mut c = Linearization::default();
        if !model.jacobian(x, u, &mut c) {
            return false;
        }
        // Stage 1, velocity rows: x' = x + dt·P_v·ẋ(x), so dx'/dx = I + dt·P_v·A₁, dx'/du = dt·P_v·B₁.
        let mut mid = *x;
        let mut mid_x = SMatrix::<f64, NX, NX>::identity();
        let mut mid_u = SMatrix::<f64, NX, NU>::zeros();
        for i in 0..NX {
            if model.is_velocity(i) {
                mid[i] += c.f[i] * dt;
                mid_x.set_row(i, &(mid_x.row(i) + c.f_x.row(i) * dt));
                mid_u.set_row(i, &(c.f_u.row(i) * dt));
            }
        }
        // Stage 2, the other rows: p⁺ = p + dt·f_p(x'), d/dx = e_p + dt·A₂·dx'/dx.
        if !model.jacobian(&mid, u, &mut c) {
            return false;
        }
        let through_x = c.f_x * mid_x;
        let through_u = c.f_x * mid_u + c.f_u;
        out.f = mid;
        out.f_x = mid_x;
        out.f_u = mid_u;
        for i in 0..NX {
            if !model.is_velocity(i) {
                out.f[i] = x[i] + c.f[i] * dt;
                out.f_x.set_row(i, &(mid_x.row(i) + through_x.row(i) * dt));
                out.f_u.set_row(i, &(through_u.row(i) * dt));
            }
        }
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

/// A continuous model turned into a discrete [`Dynamics`] with step `dt` (s), optionally split
/// into `substeps` integrator steps of dt/substeps each (for stiff models such as the Romeo
/// bench at 1 ms).
///
/// ```
/// use sinew_dynamics::{models::Pendulum, Discretized, Dynamics, Rk4, SVector};
///
/// let pendulum = Discretized::new(Pendulum::default(), Rk4, 0.01);
/// let x1 = pendulum.step(&SVector::from([0.1, 0.0]), &SVector::from([0.0]));
/// assert!(x1[0] < 0.1); // gravity pulls it back towards θ = 0 (hanging)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discretized<M, I> {
    /// The continuous-time model.
    pub model: M,
    /// The integration rule.
    pub integrator: I,
    /// Control period dt (s): one call of `step` advances time by dt.
    pub dt: f64,
    /// Integrator steps per control period (≥ 1).
    pub substeps: usize,
}

impl<M, I> Discretized<M, I> {
    /// One integrator step per control period `dt` (s).
    pub fn new(model: M, integrator: I, dt: f64) -> Self {
        Self {
            model,
            integrator,
            dt,
            substeps: 1,
        }
    }

    /// Splits each control period into `substeps` integrator steps (0 is treated as 1).
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        self.substeps = substeps.max(1);
        self
    }
}

impl<M, I, const NX: usize, const NU: usize> Dynamics<NX, NU> for Discretized<M, I>
where
    M: ContinuousDynamics<NX, NU>,
    I: Integrator,
{
    #[inline]
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        let n = self.substeps.max(1);
        let h = self.dt / n as f64;
        let mut state = *x;
        for _ in 0..n {
            state = self.integrator.integrate(&self.model, &state, u, h);
        }
        state
    }

    /// With an analytic [`ContinuousDynamics::jacobian`], the chain rule through the integrator's
    /// stages and the sub-steps (no dual numbers); otherwise AD through the whole step.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        let n = self.substeps.max(1);
        let h = self.dt / n as f64;
        if !self.integrator.linearize(&self.model, x, u, h, out) {
            return crate::dynamics::linearize(self, x, u, out);
        }
        let mut sub = Linearization::default();
        for _ in 1..n {
            let state = out.f;
            if !self
                .integrator
                .linearize(&self.model, &state, u, h, &mut sub)
            {
                return crate::dynamics::linearize(self, x, u, out);
            }
            out.f_u = sub.f_x * out.f_u + sub.f_u;
            out.f_x = sub.f_x * out.f_x;
            out.f = sub.f;
        }
    }
}
