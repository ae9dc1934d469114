//! Any discrete [`Dynamics`] as the prediction model of an extended Kalman filter (host side:
//! the derivatives come from the model's `linearize`, analytic or by AD).

use nalgebra::{SMatrix, SVector};
use sinew_dynamics::{ContinuousDynamics, Discretized, Dynamics, Linearization, Rk4};

use crate::{EstimatorError, KalmanFilter, LinearSensor, TransitionModel};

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

/// The extended Kalman filter of a continuous model: [`KalmanFilter::for_model`].
pub type ModelFilter<M, const NX: usize, const NU: usize, const NY: usize> =
    KalmanFilter<Linearized<Discretized<M, Rk4>>, LinearSensor<NX, NY>, NX, NU, NY>;

impl<M, const NX: usize, const NU: usize, const NY: usize> ModelFilter<M, NX, NU, NY>
where
    M: ContinuousDynamics<NX, NU>,
{
    /// The board's filter for any continuous `model` sampled every `dt` (s): one RK4 step per
    /// sample (its Jacobian by the model's analytic `jacobian` or AD), corrected with `sensor`
    /// (its R), with white process noise of intensity `intensity` per state component (state
    /// units² per s, e.g. (rad/s²)²·s on a velocity for a random acceleration), sampled as
    /// Q = diag(intensity)·dt. Starts at x = 0, P = I ([`KalmanFilter::reset`] for a better
    /// prior).
    pub fn for_model(
        model: M,
        dt: f64,
        sensor: LinearSensor<NX, NY>,
        intensity: SVector<f64, NX>,
    ) -> Result<Self, EstimatorError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EstimatorError::InvalidSamplePeriod { dt });
        }
        let q = SMatrix::from_diagonal(&(intensity * dt));
        KalmanFilter::new(Linearized(Discretized::new(model, Rk4, dt)), sensor, q)
    }
}
