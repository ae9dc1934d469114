//! The sensor model of a deployed actuator: what it measures, y = h(x), how noisy each channel
//! is and how finely it is quantised. The simulator draws its samples from it and the Kalman
//! filter takes its measurement matrix and noise covariance from it, so both see one sensor.

use nalgebra::{SMatrix, SVector};

use crate::model_check::{check_covariance, check_finite, check_positive_definite};
use crate::{EstimatorError, ModelMatrix};

/// A sensor model with `NY` channels on a state of `NX` components.
///
/// The filter uses [`output`](MeasurementModel::output), its
/// [`jacobian`](MeasurementModel::jacobian) (an extended Kalman filter for a nonlinear h) and
/// [`covariance`](MeasurementModel::covariance); a simulator also uses
/// [`noise_std`](MeasurementModel::noise_std) and [`resolution`](MeasurementModel::resolution)
/// to make its samples: y = quantise(h(x) + σ·n), n ~ N(0, I), rounded to the step by its
/// [`rounding`](MeasurementModel::rounding).
pub trait MeasurementModel<const NX: usize, const NY: usize> {
    /// The noise-free output y = h(x) (sensor units: rad, Pa, A, …).
    fn output(&self, x: &SVector<f64, NX>) -> SVector<f64, NY>;
    /// ∂h/∂x at `x` (sensor units per state unit).
    fn jacobian(&self, x: &SVector<f64, NX>) -> SMatrix<f64, NY, NX>;
    /// The measurement noise covariance R the filter assumes (sensor units²): white noise and
    /// quantisation together.
    fn covariance(&self) -> &SMatrix<f64, NY, NY>;
    /// The standard deviation of each channel's white noise (sensor units); 0 = none.
    fn noise_std(&self) -> SVector<f64, NY>;
    /// The quantisation step of each channel (sensor units, e.g. 2π/counts rad); 0 = none.
    fn resolution(&self) -> SVector<f64, NY>;
    /// How a reading is rounded to its step; [`Rounding::Floor`] unless the model says
    /// otherwise.
    fn rounding(&self) -> Rounding {
        Rounding::Floor
    }
}

/// How a quantised channel rounds a value to its step. Both describe a real encoder: the
/// count of an incremental encoder is reached when the angle passes it (`Floor`, a bias of
/// −s/2 on average); a reading centred on its count (`Nearest`) is unbiased. The two differ
/// by a zero offset of half a step, which no log can tell apart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Rounding {
    /// Down to the multiple of the step below.
    #[default]
    Floor,
    /// To the nearest multiple of the step (halves away from zero).
    Nearest,
}

#[cfg(feature = "std")]
impl Rounding {
    /// `value` rounded to a multiple of `step` (sensor units); `step` = 0: unchanged.
    ///
    /// ```
    /// use sinew_executor::Rounding;
    ///
    /// assert_eq!(Rounding::Floor.apply(0.7, 0.5), 0.5);
    /// assert_eq!(Rounding::Nearest.apply(0.8, 0.5), 1.0);
    /// assert_eq!(Rounding::Nearest.apply(-0.8, 0.5), -1.0);
    /// assert_eq!(Rounding::Floor.apply(0.7, 0.0), 0.7);
    /// ```
    pub fn apply(self, value: f64, step: f64) -> f64 {
        if step == 0.0 {
            return value;
        }
        match self {
            Rounding::Floor => (value / step).floor() * step,
            Rounding::Nearest => (value / step).round() * step,
        }
    }
}

/// The quantisation step (rad) of an encoder with `counts` per revolution; 0 for none.
///
/// ```
/// assert_eq!(sinew_executor::encoder_step(4), std::f64::consts::FRAC_PI_2);
/// assert_eq!(sinew_executor::encoder_step(0), 0.0);
/// ```
pub fn encoder_step(counts: u32) -> f64 {
    if counts == 0 {
        0.0
    } else {
        core::f64::consts::TAU / counts as f64
    }
}

/// A linear sensor y = H x, each channel with white noise of standard deviation σᵢ and a
/// quantisation step sᵢ; the filter's covariance is R = diag(σᵢ² + sᵢ²/12) (the variance of
/// a uniform rounding error) unless set with [`LinearSensor::with_covariance`].
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_executor::{LinearSensor, MeasurementModel};
///
/// // Motor and joint encoders of a two-mass actuator, x = [θm, θ̇m, q, q̇]: 4096 and 2^19 counts.
/// let h = SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
/// let step = SVector::from([std::f64::consts::TAU / 4096.0, std::f64::consts::TAU / 524288.0]);
/// let encoders = LinearSensor::new(h, SVector::zeros(), step).unwrap();
/// assert_eq!(encoders.output(&SVector::from([1.0, 2.0, 3.0, 4.0])), SVector::from([1.0, 3.0]));
/// assert!((encoders.covariance()[(0, 0)] - step[0] * step[0] / 12.0).abs() < 1e-20);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSensor<const NX: usize, const NY: usize> {
    h: SMatrix<f64, NY, NX>,
    noise_std: SVector<f64, NY>,
    resolution: SVector<f64, NY>,
    rounding: Rounding,
    covariance: SMatrix<f64, NY, NY>,
}

/// The variance given to a channel with neither noise nor quantisation (sensor units²): R
/// must stay positive definite.
pub const MIN_VARIANCE: f64 = 1e-12;

impl<const NX: usize, const NY: usize> LinearSensor<NX, NY> {
    /// y = `h` x with white noise `noise_std` σ (sensor units, ≥ 0) and quantisation steps
    /// `resolution` (sensor units, ≥ 0; 0 = none) per channel, rounded down
    /// ([`with_rounding`](Self::with_rounding) to change it). R = diag(σ² + s²/12), at least
    /// [`MIN_VARIANCE`] per channel.
    pub fn new(
        h: SMatrix<f64, NY, NX>,
        noise_std: SVector<f64, NY>,
        resolution: SVector<f64, NY>,
    ) -> Result<Self, EstimatorError> {
        check_finite(ModelMatrix::Measurement, &h)?;
        for (matrix, v) in [
            (ModelMatrix::SensorNoise, &noise_std),
            (ModelMatrix::SensorResolution, &resolution),
        ] {
            check_finite(matrix, v)?;
            if let Some(index) = v.iter().position(|s| *s < 0.0) {
                return Err(EstimatorError::NegativeVariance { matrix, index });
            }
        }
        let mut covariance = SMatrix::zeros();
        for i in 0..NY {
            let variance = noise_std[i] * noise_std[i] + resolution[i] * resolution[i] / 12.0;
            covariance[(i, i)] = if variance > 0.0 {
                variance
            } else {
                MIN_VARIANCE
            };
        }
        Ok(Self {
            h,
            noise_std,
            resolution,
            rounding: Rounding::Floor,
            covariance,
        })
    }

    /// The same sensor rounding its readings by `rounding` (R does not change: both rules
    /// leave an error uniform over one step).
    pub fn with_rounding(mut self, rounding: Rounding) -> Self {
        self.rounding = rounding;
        self
    }

    /// Replaces the filter's covariance R (sensor units²; symmetric positive definite), e.g.
    /// to inflate it for a model error the sensor alone does not explain.
    pub fn with_covariance(mut self, r: SMatrix<f64, NY, NY>) -> Result<Self, EstimatorError> {
        check_covariance(ModelMatrix::MeasurementNoise, &r)?;
        check_positive_definite(&r)?;
        self.covariance = r;
        Ok(self)
    }

    /// The measurement matrix H (sensor units per state unit).
    pub fn matrix(&self) -> &SMatrix<f64, NY, NX> {
        &self.h
    }
}

impl<const NX: usize, const NY: usize> MeasurementModel<NX, NY> for LinearSensor<NX, NY> {
    fn output(&self, x: &SVector<f64, NX>) -> SVector<f64, NY> {
        self.h * x
    }
    fn jacobian(&self, _x: &SVector<f64, NX>) -> SMatrix<f64, NY, NX> {
        self.h
    }
    fn covariance(&self) -> &SMatrix<f64, NY, NY> {
        &self.covariance
    }
    fn noise_std(&self) -> SVector<f64, NY> {
        self.noise_std
    }
    fn resolution(&self) -> SVector<f64, NY> {
        self.resolution
    }
    fn rounding(&self) -> Rounding {
        self.rounding
    }
}

/// The motor and joint encoders [θm, q] (rad) of a two-mass actuator x = [θm, θ̇m, q, q̇].
pub fn two_mass_encoders() -> SMatrix<f64, 2, 4> {
    SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}
