//! A simulated MIT motor: the board of a quasi-direct-drive actuator that speaks the MIT
//! protocol, on a simulated plant. Its impedance loop runs at 20 kHz on the plant's motor
//! encoder: τ = kp·(p_des − p) + kd·(v_des − v) + τ_ff, saturated to the model's torque range
//! and the plant's current limit, with a watchdog that falls back to a safe command when the
//! host goes silent.

use nalgebra::SVector;
use sinew_dynamics::ContinuousDynamics;
use sinew_executor::{Backend, BackendError, ExternalTorqueInput, TwoMassSim};

use super::{decode_command, encode_reply, Command, Limits, MitMessage, Reply};
use crate::protocol::Frame;

/// What the motor does once the host has been silent for the watchdog time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafeCommand {
    /// A pure damper τ = −kd·v (kd in N·m·s/rad, output side): the load is slowed, not held.
    Damping {
        /// Damping (N·m·s/rad).
        kd: f32,
    },
    /// τ = 0.
    ZeroTorque,
}

/// Settings of a [`MitMotor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MitMotorConfig {
    /// The motor's CAN id: commands come on it, and replies carry it in byte 0 (1–127).
    pub motor_id: u8,
    /// The CAN id replies are sent on (the firmware's "master id", 0).
    pub master_id: u16,
    /// The id of the optional output-encoder frame (the joint angle q as f32 rad, little-endian;
    /// not part of the MIT protocol: a separate joint encoder on the same bus), sent after every
    /// reply when set.
    pub joint_encoder_id: Option<u16>,
    /// The field ranges.
    pub limits: Limits,
    /// Plant motor angle per protocol position, N (–): p = θm/N − zero, the torque at the
    /// protocol's output is N·K_T·i.
    pub reduction: f64,
    /// The plant's torque constant K_T (N·m/A, motor side).
    pub torque_constant: f64,
    /// The plant's current limit (A).
    pub current_limit: f64,
    /// Rate of the impedance loop (Hz), 20 kHz; it is also the plant's integration step.
    pub loop_rate_hz: f64,
    /// Time constant of the first-order filter on the encoder difference that gives v (s).
    pub velocity_filter_s: f64,
    /// Silence after which the safe command takes over (s): two periods of a 5 kHz host.
    pub watchdog_s: f64,
    /// The safe command.
    pub safe: SafeCommand,
}

impl MitMotorConfig {
    /// A motor `motor_id` with `limits` on a plant of reduction N (–), torque constant K_T
    /// (N·m/A) and current limit (A): master id 0, no joint encoder, 20 kHz loop, 50 µs
    /// velocity filter, 0.4 ms watchdog, damping safe command with the model's largest kd/10.
    pub fn new(
        motor_id: u8,
        limits: Limits,
        reduction: f64,
        torque_constant: f64,
        current_limit: f64,
    ) -> Self {
        Self {
            motor_id,
            master_id: 0,
            joint_encoder_id: None,
            limits,
            reduction,
            torque_constant,
            current_limit,
            loop_rate_hz: 20_000.0,
            velocity_filter_s: 5e-5,
            watchdog_s: 4e-4,
            safe: SafeCommand::Damping {
                kd: 0.1 * limits.kd.max,
            },
        }
    }
}

/// Why a [`MitMotor`] cannot be built or run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MitMotorError {
    /// A setting is out of range.
    #[error("MIT motor setting `{field}` = {value}: {reason}")]
    Config {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule.
        reason: &'static str,
    },
    /// The plant failed (diverged).
    #[error(transparent)]
    Plant(#[from] BackendError),
}

/// The motor's mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorMode {
    /// Out of motor mode: zero torque, commands ignored (the state at power-up).
    Rest,
    /// Tracking the last command.
    Tracking,
    /// In motor mode, but no command for the watchdog time: the safe command.
    Safe,
}

/// What the motor counted (–).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MotorCounters {
    /// Frames on the motor's id.
    pub received: u64,
    /// Commands applied.
    pub commands: u64,
    /// Frames on its id that were not 8 bytes (dropped).
    pub malformed: u64,
    /// Commands ignored because the motor was not in motor mode.
    pub ignored: u64,
    /// Times the watchdog switched to the safe command.
    pub watchdog_trips: u64,
    /// Loop ticks whose torque was saturated to the torque range or the current limit.
    pub saturated_ticks: u64,
}

/// A simulated MIT motor on the plant of a [`TwoMassSim`] (4 states x = [θm, θ̇m, q, q̇],
/// one current).
///
/// ```
/// use sinew_actuators::StiffSea;
/// use sinew_can::mit::{encode_command, model, Command, MitMotor, MitMotorConfig, ENTER_MOTOR_MODE};
/// use sinew_can::protocol::Frame;
/// use sinew_executor::{SimBackend, SimConfig};
///
/// let plant = StiffSea::preset();
/// let p = plant.parameters;
/// let limits = model("sinew-stiff-sea").unwrap().limits;
/// let config = MitMotorConfig::new(1, limits, p.reduction, p.torque_constant, p.current_limit);
/// let mut motor = MitMotor::new(config, SimBackend::new(plant, SimConfig::default())).unwrap();
/// motor.receive(&Frame::new(1, &ENTER_MOTOR_MODE).unwrap());
/// let push = Command { position: 0.0, velocity: 0.0, kp: 0.0, kd: 0.0, torque: 20.0 };
/// let (bytes, _) = encode_command(&limits, &push);
/// assert!(motor.receive(&Frame::new(1, &bytes).unwrap()).is_some());
/// motor.advance(2e-4).unwrap();
/// assert!(motor.true_state()[1] > 0.0); // 20 N·m turn the motor
/// ```
pub struct MitMotor<M> {
    config: MitMotorConfig,
    plant: TwoMassSim<M>,
    mode: MotorMode,
    command: Command,
    /// Time of the last command (s), for the watchdog.
    last_command_at: f64,
    /// The protocol position of the plant's zero (rad).
    zero: f64,
    position: f64,
    velocity: f64,
    /// Σ τ·h and Σ h since the last reply (torque averaged over the reply interval).
    torque_integral: f64,
    torque_time: f64,
    last_torque: f64,
    counters: MotorCounters,
}

impl<M: ContinuousDynamics<4, 1> + ExternalTorqueInput> MitMotor<M> {
    /// A motor at rest (out of motor mode) on `plant`.
    pub fn new(config: MitMotorConfig, plant: TwoMassSim<M>) -> Result<Self, MitMotorError> {
        let check = |field, value: f64, ok: bool, reason| {
            if ok {
                Ok(())
            } else {
                Err(MitMotorError::Config {
                    field,
                    value,
                    reason,
                })
            }
        };
        let c = &config;
        check(
            "motor_id",
            c.motor_id as f64,
            (1..=127).contains(&c.motor_id),
            "must be 1–127",
        )?;
        check(
            "master_id",
            c.master_id as f64,
            c.master_id <= 0x7FF,
            "must fit 11 bits",
        )?;
        for (field, value) in [
            ("reduction", c.reduction),
            ("torque_constant", c.torque_constant),
            ("current_limit", c.current_limit),
            ("loop_rate_hz", c.loop_rate_hz),
            ("watchdog_s", c.watchdog_s),
        ] {
            check(
                field,
                value,
                value.is_finite() && value > 0.0,
                "must be > 0",
            )?;
        }
        check(
            "velocity_filter_s",
            c.velocity_filter_s,
            c.velocity_filter_s.is_finite() && c.velocity_filter_s >= 0.0,
            "must be ≥ 0",
        )?;
        let mut motor = Self {
            config,
            plant,
            mode: MotorMode::Rest,
            command: Command {
                position: 0.0,
                velocity: 0.0,
                kp: 0.0,
                kd: 0.0,
                torque: 0.0,
            },
            last_command_at: f64::NEG_INFINITY,
            zero: 0.0,
            position: 0.0,
            velocity: 0.0,
            torque_integral: 0.0,
            torque_time: 0.0,
            last_torque: 0.0,
            counters: MotorCounters::default(),
        };
        motor.position = motor.encoder_position()?;
        Ok(motor)
    }

    /// The settings.
    pub fn config(&self) -> &MitMotorConfig {
        &self.config
    }

    /// The mode.
    pub fn mode(&self) -> MotorMode {
        self.mode
    }

    /// The motor's clock (s).
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The counters.
    pub fn counters(&self) -> MotorCounters {
        self.counters
    }

    /// The plant's true state (for evaluation only).
    pub fn true_state(&self) -> &SVector<f64, 4> {
        self.plant.true_state()
    }

    /// The torque of the last loop tick (N·m, output side).
    pub fn torque(&self) -> f64 {
        self.last_torque
    }

    /// The position of the motor encoder on the protocol's scale (rad, output side).
    fn encoder_position(&mut self) -> Result<f64, BackendError> {
        Ok(self.plant.read()?.outputs[0] / self.config.reduction - self.zero)
    }

    /// Takes one frame from the bus: frames on other ids are not for this motor (`None`), nor
    /// are malformed ones (counted); on its id, a mode frame or a command is applied and
    /// returned. Commands outside motor mode are ignored, as by the firmware. The caller sends
    /// the [`MitMotor::reply`] (at once on real hardware; after the command period in
    /// lock-step simulation).
    pub fn receive(&mut self, frame: &Frame) -> Option<MitMessage> {
        if frame.id() != u16::from(self.config.motor_id) {
            return None;
        }
        self.counters.received += 1;
        let Ok(message) = decode_command(&self.config.limits, frame.data()) else {
            self.counters.malformed += 1;
            return None;
        };
        match message {
            MitMessage::EnterMotorMode => {
                self.mode = MotorMode::Safe;
                self.last_command_at = f64::NEG_INFINITY;
            }
            MitMessage::ExitMotorMode => self.mode = MotorMode::Rest,
            MitMessage::SetZero => {
                self.zero += self.position;
                self.position = 0.0;
            }
            MitMessage::Command(command) => {
                if self.mode == MotorMode::Rest {
                    self.counters.ignored += 1;
                } else {
                    self.command = command;
                    self.last_command_at = self.time();
                    self.mode = MotorMode::Tracking;
                    self.counters.commands += 1;
                }
            }
        }
        Some(message)
    }

    /// The reply frame now: p, v and the torque averaged since the previous reply (the
    /// firmware reports a filtered current); starts a new averaging interval.
    pub fn reply(&mut self) -> Frame {
        let torque = if self.torque_time > 0.0 {
            self.torque_integral / self.torque_time
        } else {
            self.last_torque
        };
        self.torque_integral = 0.0;
        self.torque_time = 0.0;
        let (bytes, _) = encode_reply(
            &self.config.limits,
            &Reply {
                motor_id: self.config.motor_id,
                position: self.position as f32,
                velocity: self.velocity as f32,
                torque: torque as f32,
            },
        );
        Frame::new(u32::from(self.config.master_id), &bytes).expect("6 bytes, 11-bit id")
    }

    /// The output-encoder frame (joint angle q as f32, rad), if the motor has one.
    pub fn joint_encoder_frame(&mut self) -> Result<Option<Frame>, BackendError> {
        let Some(id) = self.config.joint_encoder_id else {
            return Ok(None);
        };
        let q = self.plant.read()?.outputs[1] as f32;
        Ok(Some(
            Frame::new(u32::from(id), &q.to_le_bytes()).expect("4 bytes, 11-bit id"),
        ))
    }

    /// Runs the impedance loop for `duration` (s) of simulated time.
    pub fn advance(&mut self, duration: f64) -> Result<(), BackendError> {
        self.advance_to(self.time() + duration)
    }

    /// Runs the impedance loop until time `t` (s): one loop tick per 1/[`loop_rate_hz`]
    /// (the torque held over the tick), the watchdog checked every tick.
    ///
    /// [`loop_rate_hz`]: MitMotorConfig::loop_rate_hz
    pub fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        let h = 1.0 / self.config.loop_rate_hz;
        let alpha = h / (h + self.config.velocity_filter_s);
        while self.time() + 0.5 * h < t {
            let now = self.time();
            if self.mode == MotorMode::Tracking
                && now - self.last_command_at >= self.config.watchdog_s - 1e-12
            {
                self.mode = MotorMode::Safe;
                self.counters.watchdog_trips += 1;
            }
            let (p, v) = (self.position as f32, self.velocity as f32);
            let wanted = match self.mode {
                MotorMode::Rest => 0.0,
                MotorMode::Tracking => self.command.torque_at(p, v),
                MotorMode::Safe => match self.config.safe {
                    SafeCommand::Damping { kd } => -kd * v,
                    SafeCommand::ZeroTorque => 0.0,
                },
            };
            let (range, _) = self.config.limits.torque.saturate(wanted);
            let output_per_amp = self.config.reduction * self.config.torque_constant;
            let current = (range as f64 / output_per_amp)
                .clamp(-self.config.current_limit, self.config.current_limit);
            if range != wanted || (current * output_per_amp - range as f64).abs() > 1e-9 {
                self.counters.saturated_ticks += 1;
            }
            self.last_torque = current * output_per_amp;
            self.torque_integral += self.last_torque * h;
            self.torque_time += h;
            self.plant.write_command(&SVector::from([current]))?;
            self.plant.advance_to(now + h)?;
            let position = self.encoder_position()?;
            let difference = (position - self.position) / h;
            self.velocity += alpha * (difference - self.velocity);
            self.position = position;
        }
        Ok(())
    }
}
