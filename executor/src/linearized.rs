//! Any discrete [`Dynamics`] as the prediction model of an extended Kalman filter (host side:
//! the derivatives come from the model's `linearize`, analytic or by AD).

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::{Dynamics, Linearization};

use crate::TransitionModel;

/// A discrete model (e.g. `Discretized::new(model, Rk4, dt)` at the filter's sample period) as
/// a [`TransitionModel`]: x⁺ = f(x, u) and F = ∂f/∂x from [`Dynamics::linearize`].
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_dynamics::{models::Pendulum, Discretized, Rk4};
/// use sinew_executor::{KalmanFilter, Linearized, LinearSensor};
///
/// // A pendulum at 1 kHz, its angle measured: the EKF finds the angular velocity.
/// let model = Linearized(Discretized::new(Pendulum::default(), Rk4, 1e-3));
/// let sensor = LinearSensor::new(SMatrix::<f64, 1, 2>::new(1.0, 0.0), SVector::from([1e-4]), SVector::zeros()).unwrap();
/// let mut ekf = KalmanFilter::new(model, sensor, SMatrix::from_diagonal(&SVector::from([0.0, 1e-8]))).unwrap();
/// let truth = Discretized::new(Pendulum::default(), Rk4, 1e-3);
/// let mut x = SVector::from([0.5, 0.0]);
/// for _ in 0..2000 {
///     x = sinew_dynamics::Dynamics::step(&truth, &x, &SVector::from([0.0]));
///     ekf.update(&SVector::from([x[0]]), &SVector::from([0.0]));
/// }
/// assert!((ekf.state()[1] - x[1]).abs() < 1e-2);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearized<D>(pub D);

impl<D: Dynamics<NX, NU>, const NX: usize, const NU: usize> TransitionModel<NX, NU>
    for Linearized<D>
{
    fn predict(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        jacobian: &mut SMatrix<f64, NX, NX>,
    ) -> SVector<f64, NX> {
        let mut lin = Linearization::default();
        self.0.linearize(x, u, &mut lin);
        *jacobian = lin.f_x;
        lin.f
    }
}
