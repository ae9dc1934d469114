//! The checks and errors every filter's model matrices share: finite entries, symmetric
//! covariances with non-negative variances, positive definite measurement noise.

use core::fmt;

use nalgebra::SMatrix;

/// Which model matrix an [`EstimatorError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelMatrix {
    /// The state transition A (NX × NX).
    Transition,
    /// The input matrix B (NX × NU).
    Input,
    /// The process noise covariance Q (NX × NX).
    ProcessNoise,
    /// The measurement noise covariance R (NY × NY).
    MeasurementNoise,
    /// The initial state x₀ (NX).
    InitialState,
    /// The initial covariance P₀ (NX × NX).
    InitialCovariance,
    /// The measurement matrix H (NY × NX) of a sensor model.
    Measurement,
    /// The white-noise standard deviations of a sensor model's channels.
    SensorNoise,
    /// The quantisation steps of a sensor model's channels.
    SensorResolution,
}

/// Why an [`Estimator`](crate::Estimator) could not be built. Each variant names the offending value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorError {
    /// An entry is NaN or infinite.
    NonFinite {
        /// The matrix.
        matrix: ModelMatrix,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A covariance is not symmetric: entry (row, col) ≠ (col, row).
    NotSymmetric {
        /// The matrix.
        matrix: ModelMatrix,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A covariance has a negative variance on its diagonal.
    NegativeVariance {
        /// The matrix.
        matrix: ModelMatrix,
        /// The diagonal index.
        index: usize,
    },
    /// R is not positive definite (a pivot of its elimination is ≤ 0).
    MeasurementNoiseNotPositiveDefinite,
    /// The sample period (s) of [`Estimator::from_continuous`](crate::Estimator::from_continuous) is ≤ 0 or not finite.
    InvalidSamplePeriod {
        /// The offending period (s).
        dt: f64,
    },
    /// The spring of [`Estimator::with_spring`](crate::Estimator::with_spring) needs a finite R ≠ 0 and a finite k > 0.
    InvalidSpring {
        /// The transmission ratio R (–).
        reduction: f64,
        /// The joint-side stiffness k (N·m/rad).
        stiffness: f64,
    },
    /// A channel of [`KalmanFilter::with_correction_blocks`](crate::KalmanFilter::with_correction_blocks)
    /// is in a block that holds no state, so it would correct nothing.
    ChannelCorrectsNothing {
        /// The channel (index into y).
        channel: usize,
        /// Its block.
        block: u8,
    },
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { matrix, row, col } => {
                write!(f, "{matrix:?} entry ({row}, {col}) is not finite")
            }
            Self::NotSymmetric { matrix, row, col } => write!(
                f,
                "{matrix:?} is not symmetric: entry ({row}, {col}) differs from ({col}, {row})"
            ),
            Self::NegativeVariance { matrix, index } => {
                write!(
                    f,
                    "{matrix:?} has a negative variance at ({index}, {index})"
                )
            }
            Self::MeasurementNoiseNotPositiveDefinite => {
                write!(f, "MeasurementNoise R is not positive definite")
            }
            Self::InvalidSamplePeriod { dt } => {
                write!(f, "sample period dt = {dt} s must be finite and > 0")
            }
            Self::InvalidSpring {
                reduction,
                stiffness,
            } => write!(
                f,
                "spring needs a finite reduction ≠ 0 and a finite stiffness > 0, \
                 got R = {reduction}, k = {stiffness} N·m/rad"
            ),
            Self::ChannelCorrectsNothing { channel, block } => write!(
                f,
                "measurement channel {channel} is in correction block {block}, which holds no state"
            ),
        }
    }
}

impl core::error::Error for EstimatorError {}

pub(crate) fn check_finite<const R: usize, const C: usize>(
    matrix: ModelMatrix,
    m: &SMatrix<f64, R, C>,
) -> Result<(), EstimatorError> {
    for row in 0..R {
        for col in 0..C {
            if !m[(row, col)].is_finite() {
                return Err(EstimatorError::NonFinite { matrix, row, col });
            }
        }
    }
    Ok(())
}

/// Finite, symmetric to 1e-12 relative, non-negative diagonal.
pub(crate) fn check_covariance<const N: usize>(
    matrix: ModelMatrix,
    m: &SMatrix<f64, N, N>,
) -> Result<(), EstimatorError> {
    check_finite(matrix, m)?;
    let scale = m.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    for row in 0..N {
        if m[(row, row)] < 0.0 {
            return Err(EstimatorError::NegativeVariance { matrix, index: row });
        }
        for col in row + 1..N {
            if (m[(row, col)] - m[(col, row)]).abs() > 1e-12 * scale {
                return Err(EstimatorError::NotSymmetric { matrix, row, col });
            }
        }
    }
    Ok(())
}

/// R positive definite: every pivot of its elimination (no pivoting) is > 0.
pub(crate) fn check_positive_definite<const N: usize>(
    r: &SMatrix<f64, N, N>,
) -> Result<(), EstimatorError> {
    if spd_inverse(r).is_none() {
        return Err(EstimatorError::MeasurementNoiseNotPositiveDefinite);
    }
    Ok(())
}

/// S⁻¹ of a symmetric positive definite S, or `None` when S is not (a pivot ≤ 0 or not finite).
/// 1 × 1 and 2 × 2 in closed form; larger by Gauss–Jordan elimination, which needs no
/// pivoting on a positive definite matrix.
pub(crate) fn spd_inverse<const N: usize>(s: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    match N {
        1 => {
            let v = s[(0, 0)];
            (v.is_finite() && v > 0.0).then(|| SMatrix::from_element(1.0 / v))
        }
        2 => {
            let det = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
            if !(det.is_finite() && det > 0.0 && s[(0, 0)] > 0.0) {
                return None;
            }
            let mut inverse = SMatrix::zeros();
            inverse[(0, 0)] = s[(1, 1)] / det;
            inverse[(0, 1)] = -s[(0, 1)] / det;
            inverse[(1, 0)] = -s[(1, 0)] / det;
            inverse[(1, 1)] = s[(0, 0)] / det;
            Some(inverse)
        }
        _ => {
            let mut a = *s;
            let mut inverse = SMatrix::<f64, N, N>::identity();
            for k in 0..N {
                let pivot = a[(k, k)];
                if !(pivot.is_finite() && pivot > 0.0) {
                    return None;
                }
                for c in 0..N {
                    a[(k, c)] /= pivot;
                    inverse[(k, c)] /= pivot;
                }
                for row in 0..N {
                    if row != k {
                        let factor = a[(row, k)];
                        for c in 0..N {
                            a[(row, c)] -= factor * a[(k, c)];
                            inverse[(row, c)] -= factor * inverse[(k, c)];
                        }
                    }
                }
            }
            inverse.iter().all(|v| v.is_finite()).then_some(inverse)
        }
    }
}
