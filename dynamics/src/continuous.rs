//! Continuous-time models and their discretisation.

use nalgebra::SVector;

use crate::{Dynamics, Linearization, Scalar};

/// A continuous-time model ẋ = f(x, u), written once for every scalar type.
///
/// Discretise it with [`Discretized`] and an [`Integrator`] to get a [`Dynamics`].
pub trait ContinuousDynamics<const NX: usize, const NU: usize> {
    /// The state derivative ẋ (state units per second).
    fn derivative<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX>;

    /// True when state component `index` is a velocity, i.e. the time derivative of another
    /// component. Used by [`SemiImplicitEuler`](crate::SemiImplicitEuler), which updates velocities first; the default
    /// (no velocities) makes semi-implicit Euler identical to explicit Euler.
    fn is_velocity(&self, index: usize) -> bool {
        let _ = index;
        false
    }

    /// For a component that is not a velocity: the index j of the state component that is its
    /// time derivative, when ẋ_index = x_j exactly (a position and its velocity), else `None`
    /// (the default). [`SemiImplicitEuler`](crate::SemiImplicitEuler) reads such rates off the state instead of
    /// evaluating the model a second time per step, and carries their tangents by one row
    /// addition (for the screw-cable SEA: half the model evaluations of a step).
    #[inline]
    fn velocity_of(&self, index: usize) -> Option<usize> {
        let _ = index;
        None
    }

    /// The entries of ∂ẋ/∂x that [`jacobian`](ContinuousDynamics::jacobian) can make
    /// non-zero: `false` at (i, j) promises that its `f_x[(i, j)]` is exactly 0 at every (x, u).
    /// [`SemiImplicitEuler`](crate::SemiImplicitEuler) leaves those products out when it
    /// carries the tangents (for the screw-cable SEA, 6 of the 16 entries are non-zero on its
    /// velocity rows). Default: every entry. `check::continuous_jacobian_error` verifies the
    /// promise against AD.
    #[inline]
    fn jacobian_nonzeros(&self) -> [[bool; NX]; NX] {
        [[true; NX]; NX]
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
    fn velocity_of(&self, index: usize) -> Option<usize> {
        (**self).velocity_of(index)
    }
    fn jacobian_nonzeros(&self) -> [[bool; NX]; NX] {
        (**self).jacobian_nonzeros()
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

/// ẋ, ∂ẋ/∂x and ∂ẋ/∂u at (x, u) by forward-mode AD of the model's `derivative` (its analytic
/// [`jacobian`](ContinuousDynamics::jacobian) is not consulted).
pub(crate) fn rate_expansion_by_ad<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    out: &mut Linearization<NX, NU>,
) where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    /// ẋ = f(x, u) seen as a "step", so that the AD default differentiates f itself.
    struct Rate<'a, M: ?Sized>(&'a M);
    impl<M: ContinuousDynamics<NX, NU> + ?Sized, const NX: usize, const NU: usize> Dynamics<NX, NU>
        for Rate<'_, M>
    {
        fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
            self.0.derivative(x, u)
        }
    }
    Rate(model).linearize(x, u, out);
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

    /// Advances a linearisation by one step `dt` (s): on entry `out` holds a state x_j (`f`)
    /// and its sensitivities to the start of the control period (`f_x` = ∂x_j/∂x₀, `f_u` =
    /// ∂x_j/∂u); on exit x_{j+1} and ∂x_{j+1}/∂x₀, ∂x_{j+1}/∂u. [`Discretized`] chains its
    /// sub-steps with it. Returns false (leaving `out` unspecified) when
    /// [`linearize`](Integrator::linearize) does. Default: the step's own Jacobian from
    /// `linearize`, then the chain rule as matrix products; a rule may carry the tangents
    /// through its stages instead (fewer products).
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
        let mut step = Linearization::default();
        if !self.linearize(model, &out.f, u, dt, &mut step) {
            return false;
        }
        out.f_u = step.f_x * out.f_u + step.f_u;
        out.f_x = step.f_x * out.f_x;
        out.f = step.f;
        true
    }

    /// f, f_x, f_u of `steps` steps of `dt` (s) each from x (≥ 1; [`Discretized`]'s sub-steps):
    /// [`linearize`](Integrator::linearize), then [`propagate`](Integrator::propagate) for the
    /// others (the default). Returns false (leaving `out` unspecified) when either does. A rule
    /// may run the steps in one loop instead, where what does not change from one step to the
    /// next (the model's coefficients and switches) is computed once.
    #[inline]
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
        self.linearize(model, x, u, dt, out)
            && (1..steps).all(|_| self.propagate(model, u, dt, out))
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
    /// Always inlined, so that a caller's loop over the knots (the warm start's rollout) sets
    /// up the model's coefficients once, not once per knot (the AD fallback stays a call).
    #[inline(always)]
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        let n = self.substeps.max(1);
        let h = self.dt / n as f64;
        if !self
            .integrator
            .linearize_steps(&self.model, x, u, h, n, out)
        {
            crate::dynamics::linearize(self, x, u, out);
        }
    }
}
