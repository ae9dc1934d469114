//! The board's state estimator for any model: a discrete Kalman filter on a linear model, or
//! an extended Kalman filter on the linearisation of a nonlinear one, corrected with any
//! [`MeasurementModel`]. Fixed-size matrices only: no allocation, `no_std`.

use nalgebra::{SMatrix, SVector};

use crate::model_check::{check_covariance, check_finite, check_positive_definite, spd_inverse};
use crate::{EstimatorError, MeasurementModel, ModelMatrix};

/// The prediction model of a [`KalmanFilter`]: one sample of x⁺ = f(x, u) and its Jacobian.
///
/// [`LinearTransition`] is x⁺ = A x + B u; on the host, [`Linearized`](crate::Linearized)
/// turns any discrete `Dynamics` (e.g. a `Discretized` continuous model) into one.
pub trait TransitionModel<const NX: usize, const NU: usize> {
    /// x⁺ = f(x, u) (state units) and, in `jacobian`, F = ∂f/∂x at (x, u).
    fn predict(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        jacobian: &mut SMatrix<f64, NX, NX>,
    ) -> SVector<f64, NX>;
}

/// The linear sampled model x⁺ = A x + B u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearTransition<const NX: usize, const NU: usize> {
    /// The transition A (–, per sample).
    pub a: SMatrix<f64, NX, NX>,
    /// The input matrix B (state units per input unit).
    pub b: SMatrix<f64, NX, NU>,
}

impl<const NX: usize, const NU: usize> TransitionModel<NX, NU> for LinearTransition<NX, NU> {
    fn predict(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        jacobian: &mut SMatrix<f64, NX, NX>,
    ) -> SVector<f64, NX> {
        *jacobian = self.a;
        self.a * x + self.b * u
    }
}

/// A Kalman filter on the model `T` (NX states, NU inputs) measured by the sensor `H` (NY
/// channels):
///
///   x_{k+1} = f(x_k, u_k) + w_k,   w ~ N(0, Q),
///   y_k = h(x_k) + v_k,   v ~ N(0, R),
///
/// with R from the sensor model. On a [`LinearTransition`] and a
/// [`LinearSensor`](crate::LinearSensor) it is the exact Kalman filter; on a nonlinear model
/// it is the extended one (prediction through f, covariance through F = ∂f/∂x, correction
/// through ∂h/∂x at the prediction). The covariance update is Joseph's form, kept symmetric.
///
/// The filter starts at x = 0 with P = I, a vague prior; use [`KalmanFilter::reset`] for a
/// better one. A sample with a non-finite channel is skipped (predict only) and counted; a
/// non-finite input component is replaced by its last finite value and counted.
///
/// By default every channel corrects every state. [`KalmanFilter::with_correction_blocks`]
/// splits states and channels into blocks (a decoupled update): each block's states are
/// corrected by the best linear estimate from its own channels' innovations alone,
/// K_b = P H_bᵀ (H_b P H_bᵀ + R_bb)⁻¹ on its rows, and since Joseph's form is the error
/// covariance for any gain, P stays honest, cross-block correlations included. This keeps a
/// state measured directly (e.g. a pressure) from being pulled by the innovation of another
/// sensor whose model is biased (e.g. a joint encoder behind an uncertain torque model), at the
/// price of the information that innovation carries on an exact model.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_executor::{KalmanFilter, LinearSensor, LinearTransition};
///
/// // A double integrator at 1 kHz, position measured with 1 mm noise: the filter finds the
/// // velocity of a constant-speed motion.
/// let dt = 1e-3;
/// let model = LinearTransition { a: SMatrix::<f64, 2, 2>::new(1.0, dt, 0.0, 1.0), b: SMatrix::<f64, 2, 1>::new(0.0, dt) };
/// let sensor = LinearSensor::new(SMatrix::<f64, 1, 2>::new(1.0, 0.0), SVector::from([1e-3]), SVector::zeros()).unwrap();
/// let q = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.0, 1e-6]));
/// let mut filter = KalmanFilter::new(model, sensor, q).unwrap();
/// for k in 0..3000 {
///     filter.update(&SVector::from([0.5 * k as f64 * dt]), &SVector::from([0.0]));
/// }
/// assert!((filter.state()[1] - 0.5).abs() < 1e-2);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanFilter<T, H, const NX: usize, const NU: usize, const NY: usize> {
    model: T,
    sensor: H,
    q: SMatrix<f64, NX, NX>,
    x: SVector<f64, NX>,
    p: SMatrix<f64, NX, NX>,
    /// 1 where channel j (column) may correct state i (row), else 0.
    correction_mask: SMatrix<f64, NX, NY>,
    /// 1 where channels j and k are in the same block, else 0: S is inverted block by block.
    channel_mask: SMatrix<f64, NY, NY>,
    last_input: SVector<f64, NU>,
    rejected_measurements: u64,
    rejected_inputs: u64,
}

impl<T, H, const NX: usize, const NU: usize, const NY: usize> KalmanFilter<T, H, NX, NU, NY>
where
    T: TransitionModel<NX, NU>,
    H: MeasurementModel<NX, NY>,
{
    /// A filter on `model` measured by `sensor` with process noise covariance `q` (state
    /// units², per sample; symmetric, non-negative variances). Checks `q` and the sensor's R
    /// (finite, symmetric, positive definite).
    pub fn new(model: T, sensor: H, q: SMatrix<f64, NX, NX>) -> Result<Self, EstimatorError> {
        check_covariance(ModelMatrix::ProcessNoise, &q)?;
        check_covariance(ModelMatrix::MeasurementNoise, sensor.covariance())?;
        check_positive_definite(sensor.covariance())?;
        Ok(Self {
            model,
            sensor,
            q,
            x: SVector::zeros(),
            p: SMatrix::identity(),
            correction_mask: SMatrix::from_element(1.0),
            channel_mask: SMatrix::from_element(1.0),
            last_input: SVector::zeros(),
            rejected_measurements: 0,
            rejected_inputs: 0,
        })
    }

    /// The filter with a decoupled update: state i belongs to block `state_blocks[i]`, channel
    /// j to block `channel_blocks[j]`, and a channel's innovation corrects only the states of
    /// its block (the prediction still couples them all). Fails with
    /// [`EstimatorError::ChannelCorrectsNothing`] if a channel's block holds no state.
    pub fn with_correction_blocks(
        mut self,
        state_blocks: [u8; NX],
        channel_blocks: [u8; NY],
    ) -> Result<Self, EstimatorError> {
        for (channel, &block) in channel_blocks.iter().enumerate() {
            if !state_blocks.contains(&block) {
                return Err(EstimatorError::ChannelCorrectsNothing { channel, block });
            }
            for (state, &state_block) in state_blocks.iter().enumerate() {
                self.correction_mask[(state, channel)] = f64::from(u8::from(state_block == block));
            }
            for (other, &other_block) in channel_blocks.iter().enumerate() {
                self.channel_mask[(channel, other)] = f64::from(u8::from(other_block == block));
            }
        }
        Ok(self)
    }

    /// Restarts the filter from the estimate `x0` (state units) with covariance `p0` (state
    /// units²; symmetric, non-negative variances). The counters and the last input stay.
    pub fn reset(
        &mut self,
        x0: SVector<f64, NX>,
        p0: SMatrix<f64, NX, NX>,
    ) -> Result<(), EstimatorError> {
        check_finite(ModelMatrix::InitialState, &x0)?;
        check_covariance(ModelMatrix::InitialCovariance, &p0)?;
        self.x = x0;
        self.p = p0;
        Ok(())
    }

    /// One filter step: predicts with `input` (the input that acted since the previous sample:
    /// the last command, or a measured one), then corrects with the sample `y` taken now.
    /// Returns the new estimate.
    pub fn update(&mut self, y: &SVector<f64, NY>, input: &SVector<f64, NU>) -> &SVector<f64, NX> {
        let mut replaced = false;
        for i in 0..NU {
            if input[i].is_finite() {
                self.last_input[i] = input[i];
            } else {
                replaced = true;
            }
        }
        self.rejected_inputs += u64::from(replaced);
        let u = self.last_input;
        self.predict(&u);
        if !(y.iter().all(|v| v.is_finite()) && self.correct(y)) {
            self.rejected_measurements += 1;
        }
        &self.x
    }

    /// x⁻ = f(x, u), P⁻ = F P Fᵀ + Q.
    fn predict(&mut self, u: &SVector<f64, NU>) {
        let mut f = SMatrix::zeros();
        let next = self.model.predict(&self.x, u, &mut f);
        // A model that leaves the finite numbers keeps the last estimate (and says so through
        // the covariance, which keeps growing by Q).
        if next.iter().all(|v| v.is_finite()) && f.iter().all(|v| v.is_finite()) {
            self.x = next;
            self.p = f * self.p * f.transpose() + self.q;
        } else {
            self.p += self.q;
        }
    }

    /// The measurement update in Joseph form; false (and no change) if the innovation
    /// covariance is not invertible, which a valid R rules out unless P has overflowed.
    fn correct(&mut self, y: &SVector<f64, NY>) -> bool {
        let h = self.sensor.jacobian(&self.x);
        let r = self.sensor.covariance();
        let p_ht = self.p * h.transpose();
        // S = H P Hᵀ + R, without its cross-block entries when the update is decoupled (still
        // positive definite: a block-diagonal of principal sub-matrices).
        let s = (h * p_ht + r).component_mul(&self.channel_mask);
        let Some(s_inv) = spd_inverse(&s) else {
            return false;
        };
        // K = P Hᵀ S⁻¹, each block's rows from its own channels only.
        let gain = (p_ht * s_inv).component_mul(&self.correction_mask);
        let innovation = y - self.sensor.output(&self.x);
        self.x += gain * innovation;
        // P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ.
        let i_kh = SMatrix::<f64, NX, NX>::identity() - gain * h;
        let p = i_kh * self.p * i_kh.transpose() + gain * r * gain.transpose();
        self.p = (p + p.transpose()) * 0.5;
        true
    }

    /// The estimate x̂ (state units).
    pub fn state(&self) -> &SVector<f64, NX> {
        &self.x
    }

    /// The error covariance P after the last update (state units²).
    pub fn covariance(&self) -> &SMatrix<f64, NX, NX> {
        &self.p
    }

    /// The prediction model.
    pub fn model(&self) -> &T {
        &self.model
    }

    /// The sensor model.
    pub fn sensor(&self) -> &H {
        &self.sensor
    }

    /// Which states each channel corrects: entry (i, j) is 1 if channel j corrects state i,
    /// else 0 (all 1 unless [`KalmanFilter::with_correction_blocks`] set blocks).
    pub fn correction_mask(&self) -> &SMatrix<f64, NX, NY> {
        &self.correction_mask
    }

    /// The process noise covariance Q (state units², per sample).
    pub fn process_noise(&self) -> &SMatrix<f64, NX, NX> {
        &self.q
    }

    /// Samples rejected so far because a channel was not finite (–).
    pub fn rejected_measurements(&self) -> u64 {
        self.rejected_measurements
    }

    /// Input vectors with a component replaced by its last finite value so far (–).
    pub fn rejected_inputs(&self) -> u64 {
        self.rejected_inputs
    }
}
