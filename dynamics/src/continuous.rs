//! Continuous-time models and their discretisation.

use nalgebra::SVector;

use crate::{Dynamics, Scalar};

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
}
