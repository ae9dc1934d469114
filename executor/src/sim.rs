//! The simulator backend for any continuous model: the plant integrated at a high rate (RK4)
//! from its own parameter set, sampled through a sensor model (noise, quantisation), with
//! input noise, optional input limits and disturbances as explicit inputs.

use std::f64::consts::TAU;

use nalgebra::{SMatrix, SVector};
use sinew_actuators::{McKibbenPair, ScrewCableSea, StiffSea};
use sinew_dynamics::{
    ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, Integrator, Linearization, Rk4,
};

use crate::backend::{Backend, BackendError, SensorReading};
use crate::measurement::encoder_step;
use crate::{
    two_mass_encoders, Estimator, EstimatorError, LinearSensor, MeasurementModel, Rounding,
};

/// A plant model whose external joint torque can be set (N·m): the MPC's model of an
/// offset-free executor, and (through [`DisturbanceInputs`]) a simulated plant's disturbance.
pub trait ExternalTorqueInput {
    /// Sets the external joint torque τ_ext (N·m).
    fn set_external_torque(&mut self, torque: f64);
}

impl ExternalTorqueInput for ScrewCableSea {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

impl ExternalTorqueInput for McKibbenPair {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

impl ExternalTorqueInput for StiffSea {
    fn set_external_torque(&mut self, torque: f64) {
        self.external_torque = torque;
    }
}

/// A plant with `NW` disturbance inputs w besides its `NU` commanded inputs: ẋ = f(x, u, w).
/// A simulator feeds w from a profile w(t) ([`SimBackend::with_disturbance`]); the model
/// itself is not changed.
pub trait DisturbanceInputs<const NX: usize, const NU: usize, const NW: usize>:
    ContinuousDynamics<NX, NU>
{
    /// ẋ (state units per s) with the disturbance `w` (its own units, e.g. N·m).
    fn derivative_disturbed(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        w: &SVector<f64, NW>,
    ) -> SVector<f64, NX>;
}

/// A model with an external joint torque has one disturbance input: τ_ext (N·m), applied to a
/// copy of the model.
impl<M, const NX: usize, const NU: usize> DisturbanceInputs<NX, NU, 1> for M
where
    M: ContinuousDynamics<NX, NU> + ExternalTorqueInput + Clone,
{
    fn derivative_disturbed(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        w: &SVector<f64, 1>,
    ) -> SVector<f64, NX> {
        let mut disturbed = self.clone();
        disturbed.set_external_torque(w[0]);
        disturbed.derivative(x, u)
    }
}

/// Settings of a [`SimBackend`] with `NX` states, `NU` inputs and `NY` sensor channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings<const NX: usize, const NU: usize, const NY: usize> {
    /// The sensor model the samples are drawn from.
    pub sensor: LinearSensor<NX, NY>,
    /// Integration rate of the plant (Hz).
    pub rate_hz: f64,
    /// Standard deviation of each input actually applied around its command (input units).
    pub input_noise_std: SVector<f64, NU>,
    /// Bounds [lower, upper] the applied inputs are clamped to (a regulator cannot do more);
    /// `None`: unbounded.
    pub input_limits: Option<(SVector<f64, NU>, SVector<f64, NU>)>,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl<const NX: usize, const NU: usize, const NY: usize> SimSettings<NX, NU, NY> {
    /// `sensor` at 20 kHz, no input noise, no limits, seed 1.
    pub fn new(sensor: LinearSensor<NX, NY>) -> Self {
        Self {
            sensor,
            rate_hz: 20_000.0,
            input_noise_std: SVector::zeros(),
            input_limits: None,
            seed: 1,
        }
    }
}

/// Settings a [`SimBackend`] can be built from: [`SimSettings`] itself, the two-mass
/// [`SimConfig`] or the McKibben pair's [`McKibbenSimConfig`](crate::McKibbenSimConfig).
pub trait SimSetup<const NX: usize, const NU: usize, const NY: usize> {
    /// The generic settings.
    fn settings(&self) -> SimSettings<NX, NU, NY>;
}

impl<const NX: usize, const NU: usize, const NY: usize> SimSetup<NX, NU, NY>
    for SimSettings<NX, NU, NY>
{
    fn settings(&self) -> SimSettings<NX, NU, NY> {
        *self
    }
}

/// Settings of the two-mass actuators' simulator: encoders on θm and q, noise on the current.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    /// Integration rate of the plant (Hz), 20 kHz by default.
    pub rate_hz: f64,
    /// Motor encoder resolution (counts per revolution); 0 = no quantisation.
    pub motor_encoder_counts: u32,
    /// Joint encoder resolution (counts per revolution); 0 = no quantisation.
    pub joint_encoder_counts: u32,
    /// How both encoders round an angle to their counts.
    pub encoder_rounding: Rounding,
    /// Standard deviation of the current actually applied around the command (A).
    pub current_noise_std: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for SimConfig {
    /// 20 kHz, 4096-count motor encoder (12 bit), 2^19-count joint encoder, both rounding down
    /// ([`Rounding::Floor`]), 10 mA current noise.
    fn default() -> Self {
        Self {
            rate_hz: 20_000.0,
            motor_encoder_counts: 4096,
            joint_encoder_counts: 1 << 19,
            encoder_rounding: Rounding::Floor,
            current_noise_std: 0.01,
            seed: 1,
        }
    }
}

impl SimConfig {
    /// The two encoders [θm, q] (rad), quantised, without white noise.
    pub fn sensor(&self) -> LinearSensor<4, 2> {
        LinearSensor::new(
            two_mass_encoders(),
            SVector::zeros(),
            SVector::from([
                encoder_step(self.motor_encoder_counts),
                encoder_step(self.joint_encoder_counts),
            ]),
        )
        .expect("encoder steps are finite and ≥ 0")
        .with_rounding(self.encoder_rounding)
    }
}

impl SimSetup<4, 1, 2> for SimConfig {
    fn settings(&self) -> SimSettings<4, 1, 2> {
        SimSettings {
            sensor: self.sensor(),
            rate_hz: self.rate_hz,
            input_noise_std: SVector::from([self.current_noise_std]),
            input_limits: None,
            seed: self.seed,
        }
    }
}

/// A simulated actuator: the "real" plant of a simulation, any [`ContinuousDynamics`] with
/// `NX` states and `NU` inputs, integrated with RK4 at [`SimSettings::rate_hz`] from its own
/// (possibly biased) parameters and read through its [`LinearSensor`] (`NY` channels):
/// y = quantise(H x + σ·n), rounded to each channel's step by the sensor's [`Rounding`]. Each command is applied
/// with the input noise and clamped to the input limits; a non-finite command is refused.
///
/// ```
/// use nalgebra::SVector;
/// use sinew_actuators::ScrewCableSea;
/// use sinew_executor::{Backend, SimBackend, SimConfig};
///
/// let mut sim = SimBackend::new(ScrewCableSea::paper(), SimConfig::default());
/// sim.write_command(&SVector::from([0.5])).unwrap(); // A
/// sim.advance_to(0.01).unwrap();
/// let reading = sim.read().unwrap();
/// assert!(reading.outputs[0] > 0.0); // the motor turned
/// ```
pub struct SimBackend<M, const NX: usize, const NU: usize, const NY: usize> {
    plant: M,
    settings: SimSettings<NX, NU, NY>,
    state: SVector<f64, NX>,
    time: f64,
    applied: SVector<f64, NU>,
    rng: u64,
    /// One RK4 step of length h (s) from time t with the disturbance profile's w(t).
    disturbed_step: Option<DisturbedStep<M, NX, NU>>,
}

type DisturbedStep<M, const NX: usize, const NU: usize> =
    Box<dyn Fn(&M, f64, &SVector<f64, NX>, &SVector<f64, NU>, f64) -> SVector<f64, NX> + Send>;

/// The simulator of the two-mass actuators: 4 states, one current, the two encoders.
pub type TwoMassSim<M> = SimBackend<M, 4, 1, 2>;

impl<M, const NX: usize, const NU: usize, const NY: usize> SimBackend<M, NX, NU, NY>
where
    M: ContinuousDynamics<NX, NU>,
{
    /// A simulator of `plant` with `setup` (e.g. [`SimConfig`] or [`SimSettings`]), starting
    /// at x0 = 0, t = 0.
    pub fn new(plant: M, setup: impl SimSetup<NX, NU, NY>) -> Self {
        let settings = setup.settings();
        Self {
            plant,
            settings,
            state: SVector::zeros(),
            time: 0.0,
            applied: SVector::zeros(),
            rng: settings.seed.max(1),
            disturbed_step: None,
        }
    }

    /// Starts from state x0 (the plant's state units).
    pub fn with_state(mut self, x0: SVector<f64, NX>) -> Self {
        self.state = x0;
        self
    }

    /// Disturbance inputs w(t) (their own units, e.g. N·m of external torque; t in s), held
    /// over each integration step.
    pub fn with_disturbance<const NW: usize>(
        mut self,
        profile: impl Fn(f64) -> SVector<f64, NW> + Send + 'static,
    ) -> Self
    where
        M: DisturbanceInputs<NX, NU, NW>,
    {
        self.disturbed_step = Some(Box::new(move |plant: &M, t, x, u, h| {
            let w = profile(t);
            let f = |x: &SVector<f64, NX>| plant.derivative_disturbed(x, u, &w);
            let k1 = f(x);
            let k2 = f(&(x + k1 * (0.5 * h)));
            let k3 = f(&(x + k2 * (0.5 * h)));
            let k4 = f(&(x + k3 * h));
            x + (k1 + (k2 + k3) * 2.0 + k4) * (h * (1.0 / 6.0))
        }));
        self
    }

    /// The true plant state (for evaluation; a controller must use [`Backend::read`]).
    pub fn true_state(&self) -> &SVector<f64, NX> {
        &self.state
    }

    /// The inputs the plant is driven with (input units), noise and limits included.
    pub fn applied(&self) -> &SVector<f64, NU> {
        &self.applied
    }

    /// The plant model.
    pub fn plant(&self) -> &M {
        &self.plant
    }

    /// The settings, sensor model included.
    pub fn settings(&self) -> &SimSettings<NX, NU, NY> {
        &self.settings
    }
}

/// The board's Kalman filter for a two-mass [`SimBackend`] plant, sampled at `rate_hz` (Hz):
/// the linearisation at rest of `linear_model` (the caller removes its Coulomb friction, which
/// then enters as process noise), a random acceleration of intensity 10⁴ (rad/s²)²·s on the
/// motor and 10² on the joint, encoder variances step²/12 from the sensor model of `sim`, and
/// the spring (`reduction` R (–), `stiffness` k (N·m/rad)) for the torque estimate.
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_executor::{sim_estimator, SimConfig};
///
/// let mut linear = ScrewCableSea::paper();
/// linear.parameters.coulomb_friction = 0.0;
/// let p = linear.parameters;
/// let estimator = sim_estimator(linear, p.reduction, p.stiffness, &SimConfig::default(), 5000.0).unwrap();
/// assert_eq!(estimator.spring(), Some((p.reduction, p.stiffness)));
/// ```
pub fn sim_estimator<M: ContinuousDynamics<4, 1>>(
    linear_model: M,
    reduction: f64,
    stiffness: f64,
    sim: &SimConfig,
    rate_hz: f64,
) -> Result<Estimator, EstimatorError> {
    // Continuous A_c, B_c by AD: an explicit-Euler step of 1 s is x + ẋ.
    let mut lin = Linearization::default();
    Discretized::new(linear_model, ExplicitEuler, 1.0).linearize(
        &SVector::zeros(),
        &SVector::zeros(),
        &mut lin,
    );
    Estimator::from_continuous(
        lin.f_x - SMatrix::<f64, 4, 4>::identity(),
        lin.f_u.column(0).into_owned(),
        1.0 / rate_hz,
        SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        *sim.sensor().covariance(),
    )?
    .with_spring(reduction, stiffness)
}

/// Gaussian noise by Box–Muller on a xorshift64* stream (deterministic per seed).
pub(crate) fn gaussian(rng: &mut u64) -> f64 {
    let mut uniform = || {
        *rng ^= *rng >> 12;
        *rng ^= *rng << 25;
        *rng ^= *rng >> 27;
        ((rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (u1, u2) = (uniform(), uniform());
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// `value` rounded down to a multiple of `step` (sensor units); `step` = 0: unchanged
/// ([`Rounding::Floor`]).
pub fn quantise(value: f64, step: f64) -> f64 {
    Rounding::Floor.apply(value, step)
}

impl<M, const NX: usize, const NU: usize, const NY: usize> Backend<NX, NU>
    for SimBackend<M, NX, NU, NY>
where
    M: ContinuousDynamics<NX, NU>,
{
    type Measurement = SensorReading<NY, NU>;

    fn read(&mut self) -> Result<SensorReading<NY, NU>, BackendError> {
        let sensor = &self.settings.sensor;
        let (noise, step, rounding) = (sensor.noise_std(), sensor.resolution(), sensor.rounding());
        let mut outputs = sensor.output(&self.state);
        for i in 0..NY {
            if noise[i] > 0.0 {
                outputs[i] += noise[i] * gaussian(&mut self.rng);
            }
            outputs[i] = rounding.apply(outputs[i], step[i]);
        }
        Ok(SensorReading {
            time: self.time,
            outputs,
            applied: self.applied,
        })
    }

    fn write_command(&mut self, command: &SVector<f64, NU>) -> Result<(), BackendError> {
        if let Some(value) = command.iter().find(|v| !v.is_finite()) {
            return Err(BackendError::BadCommand { value: *value });
        }
        let noise = self.settings.input_noise_std;
        for i in 0..NU {
            self.applied[i] = command[i];
            if noise[i] > 0.0 {
                self.applied[i] += noise[i] * gaussian(&mut self.rng);
            }
        }
        if let Some((lower, upper)) = self.settings.input_limits {
            for i in 0..NU {
                self.applied[i] = self.applied[i].clamp(lower[i], upper[i]);
            }
        }
        Ok(())
    }

    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        let h = 1.0 / self.settings.rate_hz;
        while self.time + 0.5 * h < t {
            self.state = match &self.disturbed_step {
                Some(step) => step(&self.plant, self.time, &self.state, &self.applied, h),
                None => Rk4.integrate(&self.plant, &self.state, &self.applied, h),
            };
            self.time += h;
            if !self.state.iter().all(|v| v.is_finite()) {
                return Err(BackendError::PlantDiverged { time: self.time });
            }
        }
        self.time = self.time.max(t);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }
}
