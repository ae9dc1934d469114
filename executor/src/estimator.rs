//! The drive-side Kalman filter on the linear two-mass model of a series-elastic actuator,
//! x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)], input the motor current (A), measured by
//! the motor and joint encoders z = [θm, q] (rad): one instance of the generic
//! [`KalmanFilter`].

use nalgebra::{Matrix2, Matrix4, SVector, Vector4};

use crate::measurement::two_mass_encoders;
#[cfg(feature = "std")]
use crate::model_check::check_covariance;
use crate::model_check::check_finite;
use crate::{
    EstimatorError, KalmanFilter, LinearSensor, LinearTransition, MeasurementModel, ModelMatrix,
};

/// The two-mass Kalman filter: a [`KalmanFilter`] on the linear two-mass actuator model
///
///   x_{k+1} = A x_k + B i_k + w_k,   w ~ N(0, Q),
///   z_k = H x_k + v_k,   H = [[1, 0, 0, 0], [0, 0, 1, 0]],   v ~ N(0, R),
///
/// with x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)], i the motor current (A) and z the
/// motor and joint encoders (rad), plus the spring for the torque estimate and named
/// accessors. Fixed-size matrices only: no allocation, `no_std`.
///
/// The host computes A, B, Q, R for the drive's sample period (see
/// [`Estimator::from_continuous`]). The filter starts at x = 0 with P = I (unit variances in
/// rad², (rad/s)²), a vague prior that the first encoder samples overrule; use
/// [`Estimator::reset`] for a better one.
///
/// ```
/// use nalgebra::{Matrix2, Matrix4, Vector4};
/// use sinew_executor::Estimator;
///
/// // Two free inertias at 5 kHz (a double integrator each, 100 rad/s² per A on the motor).
/// let dt = 2e-4;
/// let a = Matrix4::new(1.0, dt, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 0.0, 1.0);
/// let b = Vector4::new(0.5 * 100.0 * dt * dt, 100.0 * dt, 0.0, 0.0);
/// let q = Matrix4::from_diagonal(&Vector4::new(0.0, 1e-4, 0.0, 1e-4));
/// let r = Matrix2::from_diagonal_element(1e-8);
/// let mut estimator = Estimator::new(a, b, q, r).unwrap().with_spring(96.1, 588.0).unwrap();
/// // Both shafts turn at 10 rad/s.
/// for k in 0..2000 {
///     let angle = 10.0 * dt * k as f64;
///     estimator.update([angle, angle], 0.0);
/// }
/// assert!((estimator.motor_velocity() - 10.0).abs() < 1e-6);
/// assert!((estimator.joint_velocity() - 10.0).abs() < 1e-6);
/// // The load lags the motor behind the reduction: δ = θm/R − q < 0.
/// assert!(estimator.spring_deflection().unwrap() < 0.0);
/// // A NaN sample is skipped and counted.
/// estimator.update([f64::NAN, 0.0], 0.0);
/// assert_eq!(estimator.rejected_measurements(), 1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator {
    filter: TwoMassFilter,
    spring: Option<(f64, f64)>,
}

/// The generic filter the two-mass [`Estimator`] is: a linear model with one current input
/// and the two encoders.
pub type TwoMassFilter = KalmanFilter<LinearTransition<4, 1>, LinearSensor<4, 2>, 4, 1, 2>;

impl Estimator {
    /// A filter from the discrete model: transition `a` (–, per sample), input `b` (state units
    /// per A), process noise covariance `q` (state units², per sample; symmetric positive
    /// semi-definite) and encoder noise covariance `r` (rad²; symmetric positive definite).
    /// Checks: finite entries, symmetric covariances, non-negative variances, R > 0.
    pub fn new(
        a: Matrix4<f64>,
        b: Vector4<f64>,
        q: Matrix4<f64>,
        r: Matrix2<f64>,
    ) -> Result<Self, EstimatorError> {
        check_finite(ModelMatrix::Transition, &a)?;
        check_finite(ModelMatrix::Input, &b)?;
        let sensor = LinearSensor::new(two_mass_encoders(), SVector::zeros(), SVector::zeros())?
            .with_covariance(r)?;
        Ok(Self {
            filter: KalmanFilter::new(LinearTransition { a, b }, sensor, q)?,
            spring: None,
        })
    }

    /// A filter from the continuous model x' = A_c x + B_c i + w (host side, `std` only),
    /// sampled every `dt` (s) with the current held constant over each sample:
    ///
    /// - A = e^{A_c dt} and B = ∫₀^dt e^{A_c s} ds B_c, from one exponential of the block
    ///   matrix [[A_c, B_c], [0, 0]]·dt;
    /// - Q = ∫₀^dt e^{A_c s} Q_c e^{A_cᵀ s} ds (Van Loan), where `q_c` is the intensity of the
    ///   continuous white process noise (state units² per s: `Q_c[1][1]` in (rad/s²)²·s for a
    ///   random acceleration on the motor);
    /// - `r` is the per-sample encoder noise covariance (rad²), used as given.
    ///
    /// The matrix exponential is a degree-18 Taylor series after scaling the matrix to
    /// ‖M‖₁ ≤ 1/2, then squared back: accurate to a few ulps times ‖A_c dt‖.
    #[cfg(feature = "std")]
    pub fn from_continuous(
        a_c: Matrix4<f64>,
        b_c: Vector4<f64>,
        dt: f64,
        q_c: Matrix4<f64>,
        r: Matrix2<f64>,
    ) -> Result<Self, EstimatorError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EstimatorError::InvalidSamplePeriod { dt });
        }
        check_finite(ModelMatrix::Transition, &a_c)?;
        check_finite(ModelMatrix::Input, &b_c)?;
        check_covariance(ModelMatrix::ProcessNoise, &q_c)?;
        let (a, b, q) = crate::discretize::discretize(&a_c, &b_c, &q_c, dt);
        Self::new(a, b, q, r)
    }

    /// Stores the spring for [`Estimator::spring_deflection`] and [`Estimator::output_torque`]:
    /// transmission ratio `reduction` R (–, finite, ≠ 0) and joint-side stiffness `stiffness`
    /// k (N·m/rad, finite, > 0).
    pub fn with_spring(mut self, reduction: f64, stiffness: f64) -> Result<Self, EstimatorError> {
        if !(reduction.is_finite() && reduction != 0.0 && stiffness.is_finite() && stiffness > 0.0)
        {
            return Err(EstimatorError::InvalidSpring {
                reduction,
                stiffness,
            });
        }
        self.spring = Some((reduction, stiffness));
        Ok(self)
    }

    /// Restarts the filter from the estimate `x0` (state units) with covariance `p0` (state
    /// units²; symmetric, non-negative variances). The counters and the last current stay.
    pub fn reset(&mut self, x0: Vector4<f64>, p0: Matrix4<f64>) -> Result<(), EstimatorError> {
        self.filter.reset(x0, p0)
    }

    /// One filter step: predicts with `current` (A), the motor current that flowed since the
    /// previous sample (the last command, or the measured current), then corrects with
    /// `encoders` = [θm, q] (rad) read now. Returns the new estimate.
    ///
    /// A non-finite encoder sample is rejected: the filter predicts only and counts it
    /// ([`Estimator::rejected_measurements`]). A non-finite current is replaced by the last
    /// finite one and counted ([`Estimator::rejected_currents`]).
    pub fn update(&mut self, encoders: [f64; 2], current: f64) -> &SVector<f64, 4> {
        self.filter
            .update(&SVector::from(encoders), &SVector::from([current]))
    }

    /// The generic filter this estimator runs.
    pub fn filter(&self) -> &TwoMassFilter {
        &self.filter
    }

    /// The estimate x̂ = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)].
    pub fn state(&self) -> &SVector<f64, 4> {
        self.filter.state()
    }

    /// The error covariance P after the last update (state units², e.g. rad², (rad/s)²).
    pub fn covariance(&self) -> &Matrix4<f64> {
        self.filter.covariance()
    }

    /// Motor angle estimate θm (rad).
    pub fn motor_angle(&self) -> f64 {
        self.state()[0]
    }

    /// Motor velocity estimate θ̇m (rad/s).
    pub fn motor_velocity(&self) -> f64 {
        self.state()[1]
    }

    /// Joint angle estimate q (rad).
    pub fn joint_angle(&self) -> f64 {
        self.state()[2]
    }

    /// Joint velocity estimate q̇ (rad/s).
    pub fn joint_velocity(&self) -> f64 {
        self.state()[3]
    }

    /// Spring deflection δ = θm/R − q (rad, joint side); `None` without
    /// [`Estimator::with_spring`].
    pub fn spring_deflection(&self) -> Option<f64> {
        self.spring
            .map(|(reduction, _)| self.state()[0] / reduction - self.state()[2])
    }

    /// Output (spring) torque k·δ at the joint (N·m); `None` without
    /// [`Estimator::with_spring`].
    pub fn output_torque(&self) -> Option<f64> {
        let (_, stiffness) = self.spring?;
        self.spring_deflection().map(|delta| stiffness * delta)
    }

    /// The (reduction R (–), stiffness k (N·m/rad)) given to [`Estimator::with_spring`].
    pub fn spring(&self) -> Option<(f64, f64)> {
        self.spring
    }

    /// The discrete transition A (–, per sample).
    pub fn transition(&self) -> &Matrix4<f64> {
        &self.filter.model().a
    }

    /// The discrete input matrix B (state units per A).
    pub fn input(&self) -> &Vector4<f64> {
        &self.filter.model().b
    }

    /// The discrete process noise covariance Q (state units², per sample).
    pub fn process_noise(&self) -> &Matrix4<f64> {
        self.filter.process_noise()
    }

    /// The encoder noise covariance R (rad²).
    pub fn measurement_noise(&self) -> &Matrix2<f64> {
        self.filter.sensor().covariance()
    }

    /// Encoder samples rejected so far because one was not finite (–).
    pub fn rejected_measurements(&self) -> u64 {
        self.filter.rejected_measurements()
    }

    /// Currents replaced so far by the last finite one (–).
    pub fn rejected_currents(&self) -> u64 {
        self.filter.rejected_inputs()
    }
}
