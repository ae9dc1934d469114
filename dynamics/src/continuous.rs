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

    /// For a component that is not a velocity: the index j of the state component that is its
    /// time derivative, when ẋ_index = x_j exactly (a position and its velocity), else `None`
    /// (the default). [`SemiImplicitEuler`] reads such rates off the state instead of
    /// evaluating the model a second time per step, and carries their tangents by one row
    /// addition (for the screw-cable SEA: half the model evaluations of a step).
    #[inline]
    fn velocity_of(&self, index: usize) -> Option<usize> {
        let _ = index;
        None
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
}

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
/// unchanged. `c` holds A = ∂ẋ/∂x and B = ∂ẋ/∂u at the stage's state. Each selected row costs
/// one row-times-matrix product, NX·(NX + NU) multiplications.
#[inline(always)]
fn advance_tangent_rows<const NX: usize, const NU: usize>(
    c: &Linearization<NX, NU>,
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
            let mut d = 0.0;
            for l in 0..NX {
                d += c.f_x[(i, l)] * m_x[(l, j)];
            }
            out.f_x[(i, j)] = m_x[(i, j)] + d * dt;
        }
        for j in 0..NU {
            let mut d = c.f_u[(i, j)];
            for l in 0..NX {
                d += c.f_x[(i, l)] * m_u[(l, j)];
            }
            out.f_u[(i, j)] = m_u[(i, j)] + d * dt;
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
        self.propagate(model, u, dt, out)
    }

    /// The tangents through the two stages row by row. Stage 1 moves the velocity rows,
    /// x' = x + dt·P_v·ẋ(x): M' = M + dt·P_v·(A₁M + B₁); stage 2 the others with the new
    /// velocities, x⁺ = x' + dt·P_p·ẋ(x'): M⁺ = M' + dt·P_p·(A₂M' + B₂). A step costs NX row
    /// products of NX·(NX + NU) multiplications, where the Jacobian of the step and a chain
    /// product cost about twice as many.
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
        let mut c = Linearization::default();
        // Stage 1, velocity rows: v' = v + dt·a(x).
        if !model.jacobian(&out.f, u, &mut c) {
            return false;
        }
        for i in 0..NX {
            if model.is_velocity(i) {
                out.f[i] += c.f[i] * dt;
            }
        }
        advance_tangent_rows(&c, dt, |i| model.is_velocity(i), out);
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
            advance_tangent_rows(&c, dt, general, out);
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
        for _ in 1..n {
            if !self.integrator.propagate(&self.model, u, h, out) {
                return crate::dynamics::linearize(self, x, u, out);
            }
        }
    }
}
