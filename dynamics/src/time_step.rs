//! The time a discrete-time model's step spans, for receding-horizon controllers.

use nalgebra::SVector;

use crate::{Discretized, Dynamics, Linearization, Scalar, SecondOrder};

/// A discrete-time model whose [`Dynamics::step`] advances time by a fixed period.
///
/// A receding-horizon controller (`sinew_ddp::Mpc`) reads its knot period here, so the period
/// is written once, with the model. [`Discretized`] carries its `dt`; any other discrete model
/// gets one from [`Sampled`].
///
/// ```
/// use sinew_dynamics::{models::{LinearDynamics, Pendulum}, Discretized, Rk4, Sampled, SMatrix, SVector, TimeStep};
///
/// assert_eq!(Discretized::new(Pendulum::default(), Rk4, 0.01).time_step(), 0.01);
/// let lqr = LinearDynamics::<2, 1>::new(SMatrix::identity(), SMatrix::identity(), SVector::zeros());
/// assert_eq!(Sampled::new(lqr, 0.05).time_step(), 0.05);
/// ```
pub trait TimeStep {
    /// The period one step spans (s).
    fn time_step(&self) -> f64;
}

impl<M, I> TimeStep for Discretized<M, I> {
    fn time_step(&self) -> f64 {
        self.dt
    }
}

impl<T: TimeStep + ?Sized> TimeStep for &T {
    fn time_step(&self) -> f64 {
        (**self).time_step()
    }
}

/// A discrete-time model with the period its step spans: the model's [`Dynamics`] unchanged
/// (analytic derivatives included) plus [`TimeStep`].
///
/// ```
/// use sinew_dynamics::{models::LinearDynamics, Dynamics, Sampled, SMatrix, SVector, TimeStep};
///
/// // x⁺ = x + 0.1·u, sampled at 0.1 s.
/// let model = Sampled::new(LinearDynamics::<1, 1>::new(SMatrix::identity(), SMatrix::from_element(0.1), SVector::zeros()), 0.1);
/// assert_eq!(model.step(&SVector::from([1.0]), &SVector::from([2.0]))[0], 1.2);
/// assert_eq!(model.time_step(), 0.1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampled<D> {
    /// The discrete-time model.
    pub dynamics: D,
    /// The period of one step (s).
    pub dt: f64,
}

impl<D> Sampled<D> {
    /// `dynamics`, one step of which spans `dt` seconds.
    pub fn new(dynamics: D, dt: f64) -> Self {
        Self { dynamics, dt }
    }
}

impl<D> TimeStep for Sampled<D> {
    fn time_step(&self) -> f64 {
        self.dt
    }
}

impl<const NX: usize, const NU: usize, D: Dynamics<NX, NU>> Dynamics<NX, NU> for Sampled<D> {
    #[inline]
    fn step<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        self.dynamics.step(x, u)
    }
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut Linearization<NX, NU>,
    ) {
        self.dynamics.linearize(x, u, out)
    }
    fn contract_second_order(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        lambda: &SVector<f64, NX>,
        out: &mut SecondOrder<NX, NU>,
    ) {
        self.dynamics.contract_second_order(x, u, lambda, out)
    }
}
