//! The hardware abstraction of the executor: read sensors, write the command, keep time; and
//! the state estimator the executor feeds with the sensor samples.
//!
//! Design: a [`Backend`] names its sample type ([`Backend::Measurement`]) and a
//! [`StateEstimator`] names the sample type it reads; the executor pairs the two by that type.
//! A simulated or sensor-model backend reads a [`SensorReading`] (the NY channels of its
//! [`MeasurementModel`](crate::MeasurementModel) and the NU inputs applied), which any
//! [`KalmanFilter`] on that sensor reads. All of this is host-side (`std`); the board's
//! `no_std` [`Policy`](crate::Policy), [`FeedbackLaw`](crate::FeedbackLaw) and filter are
//! unchanged.

use nalgebra::SVector;

use crate::{Command, Estimator, KalmanFilter, MeasurementModel, Policy, TransitionModel};

/// One sample of an actuator's sensors: NY channels of its sensor model and the NU inputs
/// that were applied (e.g. the measured motor current).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorReading<const NY: usize, const NU: usize> {
    /// Time of the sample (s).
    pub time: f64,
    /// The sensor channels y (sensor units: [θm, q] (rad) for the two-mass encoders).
    pub outputs: SVector<f64, NY>,
    /// The inputs applied to the plant (input units: A, Pa), noise included.
    pub applied: SVector<f64, NU>,
}

/// Why a backend call failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// A non-finite command was refused.
    #[error("refused non-finite command {value}")]
    BadCommand {
        /// The offending command component (input units: A, Pa).
        value: f64,
    },
    /// The simulated plant produced NaN or ∞ (unstable integration or parameters).
    #[error("simulated plant diverged at t = {time} s")]
    PlantDiverged {
        /// Time (s).
        time: f64,
    },
    /// The backend's board does not run the feedback law (it takes commands, not policies).
    #[error("this backend takes commands, not policies")]
    NoBoardFeedback,
    /// The bus or link to the actuator failed.
    #[error("actuator `{name}`: {reason}")]
    Link {
        /// Actuator name.
        name: String,
        /// What failed.
        reason: String,
    },
    /// The actuator stopped answering.
    #[error("actuator `{name}` stopped answering at t = {time} s")]
    Lost {
        /// Actuator name.
        name: String,
        /// Time (s).
        time: f64,
    },
}

/// What the executor needs from an actuator with `NX` states and `NU` inputs: the simulator,
/// or a bus to real hardware.
///
/// Two kinds: a backend that takes commands (the default: the executor runs the feedback law
/// and calls [`Backend::write_command`] at the feedback rate), and one whose board runs the
/// feedback law itself ([`Backend::runs_feedback`] true, e.g. a CAN actuator): the executor
/// then hands it every policy the MPC publishes ([`Backend::send_policy`]) and reads back what
/// the board commanded ([`Backend::board_command`]).
pub trait Backend<const NX: usize, const NU: usize> {
    /// The sensor sample (a [`SensorReading`] for the simulator).
    type Measurement;
    /// Reads the latest sensor sample.
    fn read(&mut self) -> Result<Self::Measurement, BackendError>;
    /// Sends the command (input units: A for a current, Pa for pressure references).
    fn write_command(&mut self, command: &SVector<f64, NU>) -> Result<(), BackendError>;
    /// Lets time pass until `t` (s): a simulator integrates, real hardware waits.
    fn advance_to(&mut self, t: f64) -> Result<(), BackendError>;
    /// The backend's clock (s).
    fn time(&self) -> f64;
    /// True if the actuator's board runs the feedback law on its own estimate: the executor
    /// then sends policies instead of commands. Default: false.
    fn runs_feedback(&self) -> bool {
        false
    }
    /// Sends a policy to the board as soon as the MPC publishes it (only called when
    /// [`Backend::runs_feedback`]); the bus supplies the latency. Default: refused.
    fn send_policy<const CAP: usize>(
        &mut self,
        _policy: &Policy<NX, NU, CAP>,
    ) -> Result<(), BackendError> {
        Err(BackendError::NoBoardFeedback)
    }
    /// What the board commanded at the last [`Backend::read`], and how (only when
    /// [`Backend::runs_feedback`]). Default: `None`.
    fn board_command(&self) -> Option<Command<NU>> {
        None
    }
}

/// A borrowed backend is a backend: the executor can run on `&mut backend` and leave it to
/// the caller afterwards (e.g. to read a bus backend's counters).
impl<B: Backend<NX, NU>, const NX: usize, const NU: usize> Backend<NX, NU> for &mut B {
    type Measurement = B::Measurement;

    fn read(&mut self) -> Result<Self::Measurement, BackendError> {
        (**self).read()
    }
    fn write_command(&mut self, command: &SVector<f64, NU>) -> Result<(), BackendError> {
        (**self).write_command(command)
    }
    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        (**self).advance_to(t)
    }
    fn time(&self) -> f64 {
        (**self).time()
    }
    fn runs_feedback(&self) -> bool {
        (**self).runs_feedback()
    }
    fn send_policy<const CAP: usize>(
        &mut self,
        policy: &Policy<NX, NU, CAP>,
    ) -> Result<(), BackendError> {
        (**self).send_policy(policy)
    }
    fn board_command(&self) -> Option<Command<NU>> {
        (**self).board_command()
    }
}

/// A state estimator the executor runs once per feedback tick: x̂ (NX states) from the sensor
/// sample and the command applied since the previous sample (NU inputs).
pub trait StateEstimator<const NX: usize, const NU: usize> {
    /// The sensor sample it reads (the [`Backend::Measurement`] of its backend).
    type Measurement;
    /// One step: predict with `last_command`, correct with `measurement`; returns x̂.
    fn update(
        &mut self,
        measurement: &Self::Measurement,
        last_command: &SVector<f64, NU>,
    ) -> SVector<f64, NX>;

    /// The disturbance this estimator estimates, in whatever form the model takes it (e.g. a
    /// joint torque (N·m) as `SVector<f64, 1>`); `()` for an estimator without disturbance
    /// states.
    type Disturbance: Copy + Send;

    /// The estimated disturbance the model misses, if this estimator has disturbance states
    /// (default: none). The [`Executor`](crate::Executor) feeds it to the MPC's model when
    /// given a [`with_disturbance_input`](crate::Executor::with_disturbance_input).
    fn disturbance(&self) -> Option<Self::Disturbance> {
        None
    }
}

/// The two-mass Kalman filter on the motor and joint encoders [θm, q], predicted with the last
/// current command.
impl StateEstimator<4, 1> for Estimator {
    type Measurement = SensorReading<2, 1>;
    type Disturbance = ();

    fn update(
        &mut self,
        measurement: &SensorReading<2, 1>,
        last_command: &SVector<f64, 1>,
    ) -> SVector<f64, 4> {
        *Estimator::update(
            self,
            [measurement.outputs[0], measurement.outputs[1]],
            last_command[0],
        )
    }
}

/// Any Kalman filter reads the sensor channels of its sensor model, predicted with the last
/// command.
impl<T, H, const NX: usize, const NU: usize, const NY: usize> StateEstimator<NX, NU>
    for KalmanFilter<T, H, NX, NU, NY>
where
    T: TransitionModel<NX, NU>,
    H: MeasurementModel<NX, NY>,
{
    type Measurement = SensorReading<NY, NU>;
    type Disturbance = ();

    fn update(
        &mut self,
        measurement: &SensorReading<NY, NU>,
        last_command: &SVector<f64, NU>,
    ) -> SVector<f64, NX> {
        *KalmanFilter::update(self, &measurement.outputs, last_command)
    }
}
