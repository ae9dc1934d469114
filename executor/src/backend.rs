//! The hardware abstraction of the executor: read sensors, write the current, keep time.

/// One sample of the actuator's sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Time of the sample (s).
    pub time: f64,
    /// Motor encoder θm (rad).
    pub motor_angle: f64,
    /// Joint encoder q (rad).
    pub joint_angle: f64,
    /// Measured motor current (A).
    pub current: f64,
}

/// Why a backend call failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// A non-finite command was refused.
    #[error("refused non-finite current command {value} A")]
    BadCommand {
        /// The command.
        value: f64,
    },
    /// The simulated plant produced NaN or ∞ (unstable integration or parameters).
    #[error("simulated plant diverged at t = {time} s")]
    PlantDiverged {
        /// Time (s).
        time: f64,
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

/// What the executor needs from an actuator: the simulator, or a bus to real hardware.
pub trait Backend {
    /// Reads the latest sensor sample.
    fn read(&mut self) -> Result<Measurement, BackendError>;
    /// Sends the motor current command (A).
    fn write_current(&mut self, current: f64) -> Result<(), BackendError>;
    /// Lets time pass until `t` (s): a simulator integrates, real hardware waits.
    fn advance_to(&mut self, t: f64) -> Result<(), BackendError>;
    /// The backend's clock (s).
    fn time(&self) -> f64;
}
