//! The host side of an MIT motor: [`MitBackend`], a [`Backend`] whose "board" is the motor's
//! impedance loop. Each MPC policy is held on the host; at every bus tick the backend evaluates
//! it and sends the stiff-joint projection ([`impedance_command`]) as an MIT command, then
//! reads the reply (and the optional output-encoder frame) back as a two-mass
//! [`SensorReading`], so that the host runs the executor's Kalman filter on it.

use std::time::{Duration, Instant};

use nalgebra::{SMatrix, SVector};
use sinew_executor::{
    Backend, BackendError, Command as BoardCommand, CommandMode, Policy, SensorReading,
};

use super::{
    decode_reply, encode_command, impedance_command, Command, Limits, Reply, Saturation,
    ENTER_MOTOR_MODE, EXIT_MOTOR_MODE,
};
use crate::backend::Clock;
use crate::error::TransportError;
use crate::protocol::Frame;
use crate::transport::Transport;

/// Most knots of a policy the backend holds (a longer policy is cut there, ending earlier).
pub const HELD_KNOTS: usize = 256;

/// Settings of a [`MitBackend`].
#[derive(Clone, Debug, PartialEq)]
pub struct MitBackendConfig {
    /// The actuator's name, used in errors.
    pub name: String,
    /// The motor's CAN id (1–127).
    pub motor_id: u8,
    /// The id its replies come on (0).
    pub master_id: u16,
    /// The output-encoder frame's id, if the joint has one (see [`super::MitMotorConfig`]).
    pub joint_encoder_id: Option<u16>,
    /// The motor model's ranges.
    pub limits: Limits,
    /// N: model motor angle θm per MIT position (–).
    pub reduction: f64,
    /// The model's torque constant K_T (N·m/A): the MIT torque is N·K_T·i.
    pub torque_constant: f64,
    /// Spring stiffness k (N·m/rad): without a joint encoder the joint angle is estimated as
    /// q = p − τ/k (the spring carrying the motor's torque).
    pub stiffness: f64,
    /// Lock-step (each command runs a simulated motor one period) or free-running.
    pub clock: Clock,
    /// The bus period (s): one command per period (200 µs: 5 kHz).
    pub period_s: f64,
    /// Damping sent while no policy is valid (N·m·s/rad; kp = 0, τ_ff = 0).
    pub safe_kd: f32,
    /// How long to wait for a reply before the motor counts as lost (wall time).
    pub timeout: Duration,
}

/// What the host counted on the link (–).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MitHostCounters {
    /// Commands sent.
    pub commands: u64,
    /// Commands with at least one field saturated to the motor's ranges.
    pub saturated_commands: u64,
    /// Commands sent without a valid policy (the damping command).
    pub safe_commands: u64,
    /// Replies received.
    pub replies: u64,
    /// Frames refused (not this motor's reply or encoder, or malformed).
    pub refused: u64,
}

/// An MIT-protocol motor for the [`sinew_executor::Executor`] (two-mass model: x = [θm, θ̇m,
/// q, q̇], one current). Pair it with the executor's two-mass Kalman filter
/// ([`sinew_executor::Estimator`]) with the motor-encoder variance of the MIT position step.
pub struct MitBackend<T> {
    config: MitBackendConfig,
    transport: T,
    time: f64,
    started: Instant,
    latest: Option<Reply>,
    joint_angle: Option<f64>,
    held: Held,
    last: (Command, Saturation, CommandMode),
    counters: MitHostCounters,
}

/// The held policy's knots (buffers allocated once).
struct Held {
    valid: bool,
    t0: f64,
    dt: f64,
    feedforward: Vec<f64>,
    states: Vec<SVector<f64, 4>>,
    gains: Vec<SMatrix<f64, 1, 4>>,
    terminal: SVector<f64, 4>,
}

impl Held {
    /// u*(t), x*(t), K(t) as [`Policy::evaluate`] interpolates them; `None` past the end.
    fn at(&self, t: f64) -> Option<(f64, SVector<f64, 4>, SMatrix<f64, 1, 4>)> {
        let len = self.feedforward.len();
        if !self.valid || len == 0 || t.is_nan() || t >= self.t0 + len as f64 * self.dt {
            return None;
        }
        let last = len - 1;
        let mut s = (t - self.t0) / self.dt;
        let nearest = (s + 0.5).max(0.0).floor();
        if (s - nearest).abs() < 1e-9 {
            s = nearest;
        }
        let (knot, fraction) = if s > 0.0 {
            let knot = (s as usize).min(last);
            (knot, (s - knot as f64).clamp(0.0, 1.0))
        } else {
            (0, 0.0)
        };
        let (next_u, next_x) = if knot < last {
            (self.feedforward[knot + 1], self.states[knot + 1])
        } else {
            (self.feedforward[last], self.terminal)
        };
        let u = self.feedforward[knot] + (next_u - self.feedforward[knot]) * fraction;
        let x = self.states[knot] + (next_x - self.states[knot]) * fraction;
        Some((u, x, self.gains[knot]))
    }
}

impl<T: Transport> MitBackend<T> {
    /// Checks the settings; the motor is put in motor mode (and its first reply awaited) at
    /// the first [`Backend::read`] or [`Backend::advance_to`], so that setting up the MPC in
    /// between does not leave the motor waiting.
    pub fn connect(config: MitBackendConfig, transport: T) -> Result<Self, BackendError> {
        let backend = Self {
            transport,
            time: 0.0,
            started: Instant::now(),
            latest: None,
            joint_angle: None,
            held: Held {
                valid: false,
                t0: 0.0,
                dt: 1.0,
                feedforward: Vec::with_capacity(HELD_KNOTS),
                states: Vec::with_capacity(HELD_KNOTS),
                gains: Vec::with_capacity(HELD_KNOTS),
                terminal: SVector::zeros(),
            },
            last: (
                Command {
                    position: 0.0,
                    velocity: 0.0,
                    kp: 0.0,
                    kd: config.safe_kd,
                    torque: 0.0,
                },
                Saturation::default(),
                CommandMode::NoPolicy,
            ),
            counters: MitHostCounters::default(),
            config,
        };
        let c = &backend.config;
        for (what, value) in [
            ("reduction", c.reduction),
            ("torque constant", c.torque_constant),
            ("stiffness", c.stiffness),
            ("bus period", c.period_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(backend.link(format!("{what} {value} must be finite and > 0")));
            }
        }
        Ok(backend)
    }

    /// Enters motor mode and waits for the first reply, once.
    fn ensure_connected(&mut self) -> Result<(), BackendError> {
        if self.latest.is_none() {
            self.send(&ENTER_MOTOR_MODE)?;
            self.wait_for_reply()?;
            self.started = Instant::now();
        }
        Ok(())
    }

    /// The last reply (each value the middle of its quantisation step).
    pub fn latest(&self) -> Option<&Reply> {
        self.latest.as_ref()
    }

    /// The joint angle of the last sample (rad): the output encoder's, or p − τ/k.
    pub fn joint_angle(&self) -> Option<f64> {
        self.joint_angle
    }

    /// The last command sent, which fields it saturated and why it was sent.
    pub fn last_command(&self) -> (Command, Saturation, CommandMode) {
        self.last
    }

    /// The link counters.
    pub fn counters(&self) -> MitHostCounters {
        self.counters
    }

    /// Takes the motor out of motor mode (zero torque).
    pub fn disable(&mut self) -> Result<(), BackendError> {
        self.send(&EXIT_MOTOR_MODE)
    }

    fn link(&self, reason: String) -> BackendError {
        BackendError::Link {
            name: self.config.name.clone(),
            reason,
        }
    }

    fn send(&mut self, bytes: &[u8; 8]) -> Result<(), BackendError> {
        let frame = Frame::new(u32::from(self.config.motor_id), bytes)
            .map_err(|e| self.link(e.to_string()))?;
        self.transport
            .send(&frame)
            .map_err(|e| self.link(e.to_string()))
    }

    /// Receives until this motor's reply (and the encoder frame, if configured) came.
    fn wait_for_reply(&mut self) -> Result<(), BackendError> {
        let deadline = Instant::now() + self.config.timeout;
        let (mut reply, mut encoder) = (false, self.config.joint_encoder_id.is_none());
        while !(reply && encoder) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(BackendError::Lost {
                    name: self.config.name.clone(),
                    time: self.time,
                });
            }
            let frame = match self.transport.receive(left) {
                Ok(Some(frame)) => frame,
                Ok(None) => continue,
                Err(TransportError::Closed) => {
                    return Err(BackendError::Lost {
                        name: self.config.name.clone(),
                        time: self.time,
                    })
                }
                Err(e) => return Err(self.link(e.to_string())),
            };
            if frame.id() == self.config.master_id {
                match decode_reply(&self.config.limits, frame.data()) {
                    Ok(r) if r.motor_id == self.config.motor_id => {
                        self.counters.replies += 1;
                        // The motor truncated: the value lies in [x, x + step), read the middle.
                        let l = &self.config.limits;
                        self.latest = Some(Reply {
                            position: r.position + 0.5 * l.position.step(),
                            velocity: r.velocity + 0.5 * l.velocity.step(),
                            torque: r.torque + 0.5 * l.reply_torque().step(),
                            ..r
                        });
                        reply = true;
                    }
                    _ => self.counters.refused += 1,
                }
            } else if Some(frame.id()) == self.config.joint_encoder_id && frame.data().len() == 4 {
                let d = frame.data();
                let q = f32::from_le_bytes([d[0], d[1], d[2], d[3]]);
                if q.is_finite() {
                    self.joint_angle = Some(q as f64);
                    encoder = true;
                } else {
                    self.counters.refused += 1;
                }
            } else {
                self.counters.refused += 1;
            }
        }
        Ok(())
    }

    /// The command for time `t` (s) from the held policy, or the damping command.
    fn command_at(&self, t: f64) -> (Command, CommandMode) {
        match self.held.at(t) {
            Some((u, x, k)) => (
                impedance_command(
                    u,
                    &x,
                    &k,
                    self.config.reduction,
                    self.config.torque_constant,
                ),
                CommandMode::Tracking,
            ),
            None => (
                Command {
                    position: 0.0,
                    velocity: 0.0,
                    kp: 0.0,
                    kd: self.config.safe_kd,
                    torque: 0.0,
                },
                if self.held.valid {
                    CommandMode::Stale
                } else {
                    CommandMode::NoPolicy
                },
            ),
        }
    }

    /// One bus tick at time `t`: command, reply.
    fn tick(&mut self, t: f64) -> Result<(), BackendError> {
        let (command, mode) = self.command_at(t);
        let l = &self.config.limits;
        // The packing truncates: half a step up makes it round to the nearest value (with
        // kp = 25 kN·m/rad, half a position step of 0.19 mrad would be 4.8 N·m).
        let half = |r: super::Range, x: f32| {
            if x.is_finite() && x >= r.min && x <= r.max {
                (x + 0.5 * r.step()).min(r.max)
            } else {
                x
            }
        };
        let nearest = Command {
            position: half(l.position, command.position),
            velocity: half(l.velocity, command.velocity),
            kp: half(l.kp, command.kp),
            kd: half(l.kd, command.kd),
            torque: half(l.torque, command.torque),
        };
        let (bytes, saturation) = encode_command(l, &nearest);
        self.counters.commands += 1;
        self.counters.saturated_commands += u64::from(saturation.any());
        self.counters.safe_commands += u64::from(mode != CommandMode::Tracking);
        self.last = (command, saturation, mode);
        self.send(&bytes)?;
        self.wait_for_reply()
    }
}

impl<T: Transport> Backend<4, 1> for MitBackend<T> {
    type Measurement = SensorReading<2, 1>;

    /// The last reply as a two-mass sample: θm = N·p, q from the output encoder (or
    /// p − τ/k), and the current i = τ/(N·K_T) the motor applied.
    fn read(&mut self) -> Result<SensorReading<2, 1>, BackendError> {
        self.ensure_connected()?;
        let r = self
            .latest
            .ok_or_else(|| self.link("no reply from the motor yet".into()))?;
        let c = &self.config;
        let (p, tau) = (r.position as f64, r.torque as f64);
        let joint = match (c.joint_encoder_id, self.joint_angle) {
            (Some(_), Some(q)) => q,
            _ => p - tau / c.stiffness,
        };
        self.joint_angle = Some(joint);
        Ok(SensorReading {
            time: self.time,
            outputs: SVector::from([c.reduction * p, joint]),
            applied: SVector::from([tau / (c.reduction * c.torque_constant)]),
        })
    }

    fn write_command(&mut self, _command: &SVector<f64, 1>) -> Result<(), BackendError> {
        Err(self.link("an MIT motor takes impedance commands from policies, not currents".into()))
    }

    /// Sends one command per bus period up to `t` (s). Lock-step: each runs the simulated
    /// motor one period; `t` must be a whole number of periods ahead. Free-running: the
    /// command goes out now and the host then waits for the wall clock to reach `t`.
    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        self.ensure_connected()?;
        if t <= self.time + 1e-12 {
            return Ok(());
        }
        match self.config.clock {
            Clock::Lockstep => {
                let periods = (t - self.time) / self.config.period_s;
                let whole = periods.round();
                if whole < 1.0 || (periods - whole).abs() > 1e-6 {
                    return Err(self.link(format!(
                        "lock-step motor runs {} s per command; cannot advance {} s",
                        self.config.period_s,
                        t - self.time
                    )));
                }
                for _ in 0..whole as usize {
                    self.tick(self.time)?;
                    self.time += self.config.period_s;
                }
                self.time = t;
            }
            Clock::FreeRunning => {
                self.tick(self.time)?;
                let wait = t - self.started.elapsed().as_secs_f64();
                if wait > 0.0 {
                    std::thread::sleep(Duration::from_secs_f64(wait));
                }
                self.time = t;
            }
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn runs_feedback(&self) -> bool {
        true
    }

    /// Holds the policy (its first [`HELD_KNOTS`] knots) for the next commands.
    fn send_policy<const CAP: usize>(
        &mut self,
        policy: &Policy<4, 1, CAP>,
    ) -> Result<(), BackendError> {
        let n = policy.len().min(HELD_KNOTS);
        let h = &mut self.held;
        h.feedforward.clear();
        h.feedforward
            .extend(policy.feedforward()[..n].iter().map(|u| u[0]));
        h.states.clear();
        h.states.extend_from_slice(&policy.states()[..n]);
        h.gains.clear();
        h.gains.extend_from_slice(&policy.gains()[..n]);
        h.terminal = if n < policy.len() {
            policy.states()[n]
        } else {
            *policy.terminal_state()
        };
        h.t0 = policy.start_time();
        h.dt = policy.knot_period();
        h.valid = n > 0;
        Ok(())
    }

    /// The current the motor applied over the last period, i = τ/(N·K_T), and whether the
    /// command was the policy's (tracking) or the damping one.
    fn board_command(&self) -> Option<BoardCommand<1>> {
        let r = self.latest?;
        let (_, saturation, mode) = self.last;
        Some(BoardCommand {
            input: SVector::from([
                r.torque as f64 / (self.config.reduction * self.config.torque_constant)
            ]),
            mode,
            clamped: saturation.any(),
        })
    }
}
