//! The board side: a virtual actuator board that speaks the protocol. It runs the
//! [`FeedbackLaw`] and a state estimator at the feedback rate on a simulated plant, for any
//! model whose frame layout a [`FrameProfile`] declares: the plant is any [`Backend`] that
//! reads a [`SensorReading`] (e.g. a [`sinew_executor::SimBackend`]) and the estimator any
//! [`StateEstimator`] on that sample (the two-mass [`sinew_executor::Estimator`], or a
//! [`sinew_executor::KalmanFilter`] on any model). It assembles policies from knot frames,
//! sends state frames, and guards the host with a watchdog.

mod assembly;
mod config;
mod run;

use nalgebra::SVector;
use sinew_executor::{
    Backend, BackendError, CommandMode, FeedbackLaw, Policy, SensorReading, StateEstimator,
};

use crate::profile::FrameProfile;
use crate::protocol::{
    self, decode, encode, ControlCommand, DecodeError, FaultCode, FaultFrame, Frame,
    HeartbeatFrame, KnotFrame, Message, ModeCode, StateFrame, Status, MAX_KNOTS,
};
use assembly::{newer, Assembler, Progress};
pub use config::{KnotLimits, NodeConfig, NodeError};

/// A virtual actuator board: the board's loop on a simulated plant `P` (NX states, one input,
/// NY sensor channels) with the estimator `E`, its frames laid out by a [`FrameProfile`].
///
/// ```
/// use nalgebra::SVector;
/// use sinew_actuators::ScrewCableSea;
/// use sinew_can::node::{Node, NodeConfig};
/// use sinew_can::profile::FrameProfile;
/// use sinew_can::protocol::{decode, encode, ControlCommand, ControlFrame, Message, NodeId};
/// use sinew_executor::{sim_estimator, FeedbackLaw, SafeMode, SimBackend, SimConfig};
///
/// let plant = ScrewCableSea::paper();
/// let p = plant.parameters;
/// let estimator = sim_estimator(plant, p.reduction, p.stiffness, &SimConfig::default(), 5000.0).unwrap();
/// let law = FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroInput).unwrap();
/// let id = NodeId::new(1).unwrap();
/// let sim = SimBackend::new(plant, SimConfig::default());
/// let mut node = Node::new(NodeConfig::new(id), FrameProfile::two_mass(), law, estimator, sim).unwrap();
/// let enable = ControlFrame { command: ControlCommand::Enable, watchdog_us: 0 };
/// node.handle(&encode(id, &Message::Control(enable)));
/// let mut sent = Vec::new();
/// node.step(|frame| sent.push(frame)).unwrap();
/// let Ok((_, Message::State(state))) = decode(&sent[0]) else { panic!() };
/// assert!(state.status.enabled && state.status.safe_mode()); // no policy yet
/// ```
pub struct Node<E, P, const NX: usize, const NY: usize> {
    config: NodeConfig,
    profile: FrameProfile<NX>,
    law: FeedbackLaw<NX, 1, MAX_KNOTS>,
    estimator: E,
    plant: P,
    assembler: Assembler,
    counters: HeartbeatFrame,
    enabled: bool,
    watchdog_tripped: bool,
    fault: Option<FaultCode>,
    last_policy_at: f64,
    last_input: f64,
    tick: u64,
    next_heartbeat: f64,
}

impl<E, P, const NX: usize, const NY: usize> Node<E, P, NX, NY>
where
    E: StateEstimator<NX, 1, Measurement = SensorReading<NY, 1>>,
    P: Backend<NX, 1, Measurement = SensorReading<NY, 1>>,
{
    /// A disabled board with frames laid out by `profile` (its sensor channels must exist in
    /// the plant's NY), `law` (its limits must fit the state frame's ±32.767 input units),
    /// `estimator` and `plant`.
    pub fn new(
        config: NodeConfig,
        profile: FrameProfile<NX>,
        law: FeedbackLaw<NX, 1, MAX_KNOTS>,
        estimator: E,
        plant: P,
    ) -> Result<Self, NodeError> {
        profile.check_sensors(NY).map_err(NodeError::Profile)?;
        let (lower, upper) = law.limits();
        let limit = lower[0].abs().max(upper[0].abs());
        if protocol::milliamps(limit).is_none() {
            return Err(NodeError::InputLimit { limit });
        }
        if !(config.feedback_rate_hz.is_finite() && config.feedback_rate_hz > 0.0) {
            return Err(NodeError::Rate {
                rate_hz: config.feedback_rate_hz,
            });
        }
        let start = plant.time();
        Ok(Self {
            config,
            profile,
            law,
            estimator,
            plant,
            assembler: Assembler::default(),
            counters: HeartbeatFrame::default(),
            enabled: false,
            watchdog_tripped: false,
            fault: None,
            last_policy_at: start,
            last_input: 0.0,
            tick: 0,
            next_heartbeat: start,
        })
    }

    /// The board's clock: the time of the next tick (s).
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The counters (also sent in the heartbeat).
    pub fn counters(&self) -> HeartbeatFrame {
        self.counters
    }

    /// The simulated plant (e.g. its true state).
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The frame layout.
    pub fn profile(&self) -> &FrameProfile<NX> {
        &self.profile
    }

    /// The feedback law (e.g. the held policy).
    pub fn law(&self) -> &FeedbackLaw<NX, 1, MAX_KNOTS> {
        &self.law
    }

    /// Takes one received frame. Frames for other nodes are ignored; refused frames are
    /// counted (malformed, bad values, stale) and never applied. Returns the time (s) of a
    /// lock-step [`protocol::SyncFrame`], if this was one.
    pub fn handle(&mut self, frame: &Frame) -> Option<f64> {
        if frame.id() & 0x7F != self.config.node.get() as u16 {
            return None;
        }
        self.counters.received = self.counters.received.wrapping_add(1);
        let message = match decode(frame) {
            Ok((_, message)) => message,
            Err(DecodeError::NonFinite { .. }) => {
                self.counters.bad_values += 1;
                return None;
            }
            Err(_) => {
                self.counters.malformed += 1;
                return None;
            }
        };
        match message {
            Message::Knot(knot) => self.take_knot(knot),
            Message::Control(control) => {
                if control.watchdog_us != 0 {
                    self.config.watchdog_s = protocol::seconds(control.watchdog_us);
                }
                match control.command {
                    ControlCommand::Enable => {
                        if !self.enabled || self.fault.is_some() {
                            self.enabled = true;
                            self.fault = None;
                            self.watchdog_tripped = false;
                            self.last_policy_at = self.time();
                        }
                    }
                    ControlCommand::Disable => {
                        self.enabled = false;
                        self.law.clear_policy();
                        self.assembler.clear();
                    }
                }
            }
            Message::Sync(sync) => return Some(protocol::seconds(sync.until_us)),
            // Board → host frames have no business arriving here.
            Message::State(_) | Message::Fault(_) | Message::Heartbeat(_) => {
                self.counters.malformed += 1;
            }
        }
        None
    }

    fn take_knot(&mut self, knot: KnotFrame) {
        if !self.enabled {
            return;
        }
        if !self.config.limits.admits(&knot) {
            self.counters.bad_values += 1;
            return;
        }
        let held = self.law.policy().map(Policy::sequence);
        if held.is_some_and(|held| !newer(knot.sequence, held)) {
            self.counters.stale += 1;
            return;
        }
        let (progress, abandoned) = self.assembler.take(knot);
        if abandoned {
            self.counters.incomplete += 1;
        }
        match progress {
            Progress::Pending => return,
            Progress::Stale => {
                self.counters.stale += 1;
                return;
            }
            Progress::Malformed => {
                self.counters.malformed += 1;
                return;
            }
            Progress::Complete => {}
        }
        match self
            .assembler
            .policy(&self.profile)
            .map(|p| p.map(|p| self.law.set_policy(p)))
        {
            Some(Ok(Ok(()))) => {
                self.counters.applied += 1;
                self.last_policy_at = self.time();
                self.watchdog_tripped = false;
            }
            Some(Ok(Err(_))) => self.counters.stale += 1,
            Some(Err(_)) | None => self.counters.bad_values += 1,
        }
    }

    /// One feedback tick at [`Node::time`]: read the plant, update the estimate, check the
    /// watchdog, command, advance the plant by one period; `send` gets the state frame (and a
    /// fault or heartbeat frame when due).
    pub fn step(&mut self, mut send: impl FnMut(Frame)) -> Result<(), NodeError> {
        let period = 1.0 / self.config.feedback_rate_hz;
        let now = self.time();
        let time_us = protocol::micros(now).ok_or(NodeError::Clock { time: now })?;
        let id = self.config.node;
        let last = SVector::from([self.last_input]);
        let m = self.plant.read().unwrap_or(SensorReading {
            time: now,
            outputs: SVector::from_element(f64::NAN),
            applied: last,
        });
        let x_hat = self.estimator.update(&m, &last);
        // The watchdog: no policy for `watchdog_s` → drop it (safe mode) and say so.
        if self.enabled
            && !self.watchdog_tripped
            && now - self.last_policy_at >= self.config.watchdog_s - 1e-9
        {
            self.watchdog_tripped = true;
            self.counters.watchdog_trips += 1;
            self.law.clear_policy();
            self.assembler.clear();
            send(encode(
                id,
                &Message::Fault(FaultFrame {
                    code: FaultCode::Watchdog,
                    time_us,
                }),
            ));
        }
        let (input, mode, clamped) = if self.enabled && self.fault.is_none() {
            let command = self.law.command(now, &x_hat);
            (command.input[0], command.mode, command.clamped)
        } else {
            (0.0, CommandMode::NoPolicy, false)
        };
        self.last_input = input;
        let applied = self
            .plant
            .write_command(&SVector::from([input]))
            .and_then(|()| self.plant.advance_to(now + period));
        if let Err(BackendError::PlantDiverged { .. } | BackendError::BadCommand { .. }) = applied {
            if self.fault.is_none() {
                self.fault = Some(FaultCode::Plant);
                send(encode(
                    id,
                    &Message::Fault(FaultFrame {
                        code: FaultCode::Plant,
                        time_us,
                    }),
                ));
            }
        }
        self.tick += 1;
        let status = Status {
            mode: match mode {
                CommandMode::Tracking => ModeCode::Tracking,
                CommandMode::Stale => ModeCode::Stale,
                CommandMode::NoPolicy => ModeCode::NoPolicy,
                CommandMode::BadInput => ModeCode::BadInput,
            },
            enabled: self.enabled,
            watchdog: self.watchdog_tripped,
            fault: self.fault.is_some(),
            clamped,
        };
        let [slot0, slot1, slot2, slot3] = self.profile.report(&m.outputs, &x_hat);
        send(encode(
            id,
            &Message::State(StateFrame {
                time_us,
                motor_angle: slot0,
                joint_angle: slot1,
                motor_velocity: slot2,
                joint_velocity: slot3,
                current_ma: protocol::milliamps(input).unwrap_or(0),
                status,
                sequence: self.law.policy().map_or(0, |p| p.sequence() as u8),
            }),
        ));
        if now >= self.next_heartbeat - 1e-9 {
            self.next_heartbeat = now + 1.0 / self.config.heartbeat_hz;
            self.counters.time_us = time_us;
            send(encode(id, &Message::Heartbeat(self.counters)));
        }
        Ok(())
    }
}
