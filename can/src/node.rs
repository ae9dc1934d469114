//! The board side: a virtual actuator board that speaks the protocol. It runs the
//! [`FeedbackLaw`] and the Kalman [`Estimator`] at the feedback rate on a simulated plant (any
//! [`Backend`] with the two-mass [`SensorReading`], e.g. a [`sinew_executor::SimBackend`]),
//! assembles policies from knot frames, sends state frames, and guards the host with a
//! watchdog.

use std::time::{Duration, Instant};

use nalgebra::SVector;
use sinew_executor::{
    Backend, BackendError, CommandMode, Estimator, FeedbackLaw, Policy, SensorReading,
};

use crate::protocol::{
    self, decode, encode, ControlCommand, DecodeError, FaultCode, FaultFrame, Frame,
    HeartbeatFrame, KnotFrame, Message, ModeCode, NodeId, StateFrame, Status, MAX_KNOTS,
};
use crate::transport::{Transport, TransportError};

/// Bounds a knot must respect to be applied (beyond: counted as a bad value and dropped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnotLimits {
    /// Largest |u*| (A).
    pub feedforward: f64,
    /// Largest |x*| per state: θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s).
    pub state: [f64; 4],
    /// Largest |K| per state column (A/rad, A·s/rad, A/rad, A·s/rad).
    pub gain: [f64; 4],
}

impl Default for KnotLimits {
    /// Generous bounds for the presets: 100 A, 10⁴ rad and 10⁵ rad/s on the motor, 100 rad and
    /// 10³ rad/s on the joint, gains up to 10⁶ (input units per state unit).
    fn default() -> Self {
        Self {
            feedforward: 100.0,
            state: [1e4, 1e5, 100.0, 1e3],
            gain: [1e6; 4],
        }
    }
}

impl KnotLimits {
    fn admits(&self, knot: &KnotFrame) -> bool {
        let within = |v: f32, limit: f64| (v as f64).abs() <= limit;
        within(knot.feedforward, self.feedforward)
            && (0..4).all(|i| within(knot.state[i], self.state[i]))
            && (0..4).all(|i| within(knot.gain[i], self.gain[i]))
    }
}

/// Settings of a [`Node`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeConfig {
    /// The board's node id.
    pub node: NodeId,
    /// Feedback rate (Hz), 5 kHz: one state frame per tick.
    pub feedback_rate_hz: f64,
    /// Watchdog timeout (s): with no policy for this long the board drops its policy (safe
    /// mode) and says so; 2 ms (two periods of a 1 kHz MPC) until the host sets it.
    pub watchdog_s: f64,
    /// Heartbeat rate (Hz), 10 Hz.
    pub heartbeat_hz: f64,
    /// Knot bounds.
    pub limits: KnotLimits,
}

impl NodeConfig {
    /// The defaults for node `node`.
    pub fn new(node: NodeId) -> Self {
        Self {
            node,
            feedback_rate_hz: 5000.0,
            watchdog_s: 2e-3,
            heartbeat_hz: 10.0,
            limits: KnotLimits::default(),
        }
    }
}

/// Why a node could not be built or run.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The current limit does not fit the state frame's ±32.767 A.
    #[error("current limit {limit} A exceeds the state frame's ±32.767 A")]
    CurrentLimit {
        /// The offending limit (A).
        limit: f64,
    },
    /// The feedback rate is not finite and > 0.
    #[error("feedback rate {rate_hz} Hz must be finite and > 0")]
    Rate {
        /// The offending rate (Hz).
        rate_hz: f64,
    },
    /// The board's clock ran past the u32 µs range (71.6 min).
    #[error("board clock at {time} s is past the protocol's 4294.97 s")]
    Clock {
        /// Time (s).
        time: f64,
    },
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// The knots of one publication being received.
#[derive(Clone, Copy)]
struct Assembly {
    first: KnotFrame,
    received: u8,
    knots: [KnotFrame; MAX_KNOTS],
}

/// A virtual actuator board: the board's loop on a simulated plant `P`.
///
/// ```
/// use nalgebra::SVector;
/// use sinew_actuators::ScrewCableSea;
/// use sinew_can::node::{Node, NodeConfig};
/// use sinew_can::protocol::{decode, encode, ControlCommand, ControlFrame, Message, NodeId};
/// use sinew_executor::{sim_estimator, FeedbackLaw, SafeMode, SimBackend, SimConfig};
///
/// let plant = ScrewCableSea::paper();
/// let p = plant.parameters;
/// let estimator = sim_estimator(plant, p.reduction, p.stiffness, &SimConfig::default(), 5000.0).unwrap();
/// let law = FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroCurrent).unwrap();
/// let id = NodeId::new(1).unwrap();
/// let mut node = Node::new(NodeConfig::new(id), law, estimator, SimBackend::new(plant, SimConfig::default())).unwrap();
/// let enable = ControlFrame { command: ControlCommand::Enable, watchdog_us: 0 };
/// node.handle(&encode(id, &Message::Control(enable)));
/// let mut sent = Vec::new();
/// node.step(|frame| sent.push(frame)).unwrap();
/// let Ok((_, Message::State(state))) = decode(&sent[0]) else { panic!() };
/// assert!(state.status.enabled && state.status.safe_mode()); // no policy yet
/// ```
pub struct Node<P> {
    config: NodeConfig,
    law: FeedbackLaw<4, 1, MAX_KNOTS>,
    estimator: Estimator,
    plant: P,
    assembly: Option<Assembly>,
    counters: HeartbeatFrame,
    enabled: bool,
    watchdog_tripped: bool,
    fault: Option<FaultCode>,
    last_policy_at: f64,
    last_command: f64,
    tick: u64,
    next_heartbeat: f64,
}

/// Serial-number order of sequence numbers: `a` is newer than `b`.
fn newer(a: u32, b: u32) -> bool {
    let ahead = a.wrapping_sub(b);
    ahead != 0 && ahead < 1 << 31
}

impl<P: Backend<4, 1, Measurement = SensorReading<2, 1>>> Node<P> {
    /// A disabled board with `law` (its limits must fit ±32.767 A), `estimator` and `plant`.
    pub fn new(
        config: NodeConfig,
        law: FeedbackLaw<4, 1, MAX_KNOTS>,
        estimator: Estimator,
        plant: P,
    ) -> Result<Self, NodeError> {
        let (lower, upper) = law.limits();
        let limit = lower[0].abs().max(upper[0].abs());
        if protocol::milliamps(limit).is_none() {
            return Err(NodeError::CurrentLimit { limit });
        }
        if !(config.feedback_rate_hz.is_finite() && config.feedback_rate_hz > 0.0) {
            return Err(NodeError::Rate {
                rate_hz: config.feedback_rate_hz,
            });
        }
        let start = plant.time();
        Ok(Self {
            config,
            law,
            estimator,
            plant,
            assembly: None,
            counters: HeartbeatFrame::default(),
            enabled: false,
            watchdog_tripped: false,
            fault: None,
            last_policy_at: start,
            last_command: 0.0,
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

    /// The feedback law (e.g. the held policy).
    pub fn law(&self) -> &FeedbackLaw<4, 1, MAX_KNOTS> {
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
                        self.assembly = None;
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
        let mut assembly = match self.assembly {
            Some(a) if a.first.sequence == knot.sequence => {
                let f = a.first;
                if (f.start_time_us, f.knot_period_us, f.count)
                    != (knot.start_time_us, knot.knot_period_us, knot.count)
                {
                    // Knots of one publication that disagree on its layout.
                    self.counters.malformed += 1;
                    return;
                }
                a
            }
            Some(a) if newer(a.first.sequence, knot.sequence) => {
                self.counters.stale += 1;
                return;
            }
            other => {
                if other.is_some() {
                    self.counters.incomplete += 1;
                }
                Assembly {
                    first: knot,
                    received: 0,
                    knots: [knot; MAX_KNOTS],
                }
            }
        };
        assembly.knots[knot.index as usize] = knot;
        assembly.received |= 1 << knot.index;
        let count = knot.count as usize;
        if assembly.received.count_ones() as usize != count {
            self.assembly = Some(assembly);
            return;
        }
        self.assembly = None;
        let knots = &assembly.knots[..count];
        let u: [SVector<f64, 1>; MAX_KNOTS] =
            core::array::from_fn(|k| SVector::from([knots[k.min(count - 1)].feedforward as f64]));
        let x: [SVector<f64, 4>; MAX_KNOTS] = core::array::from_fn(|k| {
            SVector::from(knots[k.min(count - 1)].state.map(|v| v as f64))
        });
        let gains: [nalgebra::SMatrix<f64, 1, 4>; MAX_KNOTS] = core::array::from_fn(|k| {
            nalgebra::SMatrix::from_row_slice(&knots[k.min(count - 1)].gain.map(|v| v as f64))
        });
        // count − 1 knots; the last knot's state is the terminal state.
        let policy = Policy::from_slices(
            protocol::seconds(knot.start_time_us),
            knot.knot_period_us as f64 * 1e-6,
            knot.sequence,
            &u[..count - 1],
            &x[..count],
            &gains[..count - 1],
        );
        match policy.map(|p| self.law.set_policy(p)) {
            Ok(Ok(())) => {
                self.counters.applied += 1;
                self.last_policy_at = self.time();
                self.watchdog_tripped = false;
            }
            Ok(Err(_)) => self.counters.stale += 1,
            Err(_) => self.counters.bad_values += 1,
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
        let m = self.plant.read().unwrap_or(SensorReading {
            time: now,
            outputs: SVector::from([f64::NAN, f64::NAN]),
            applied: SVector::from([self.last_command]),
        });
        let (motor_angle, joint_angle) = (m.outputs[0], m.outputs[1]);
        let x_hat = *self
            .estimator
            .update([motor_angle, joint_angle], self.last_command);
        // The watchdog: no policy for `watchdog_s` → drop it (safe mode) and say so.
        if self.enabled
            && !self.watchdog_tripped
            && now - self.last_policy_at >= self.config.watchdog_s - 1e-9
        {
            self.watchdog_tripped = true;
            self.counters.watchdog_trips += 1;
            self.law.clear_policy();
            self.assembly = None;
            send(encode(
                id,
                &Message::Fault(FaultFrame {
                    code: FaultCode::Watchdog,
                    time_us,
                }),
            ));
        }
        let (current, mode, clamped) = if self.enabled && self.fault.is_none() {
            let command = self.law.command(now, &x_hat);
            (command.current[0], command.mode, command.clamped)
        } else {
            (0.0, CommandMode::NoPolicy, false)
        };
        self.last_command = current;
        let applied = self
            .plant
            .write_command(&SVector::from([current]))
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
        let finite = |v: f64| if v.is_finite() { v as f32 } else { 0.0 };
        send(encode(
            id,
            &Message::State(StateFrame {
                time_us,
                motor_angle: finite(motor_angle),
                joint_angle: finite(joint_angle),
                motor_velocity: finite(x_hat[1]),
                joint_velocity: finite(x_hat[3]),
                current_ma: protocol::milliamps(current).unwrap_or(0),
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

    /// Runs in lock-step with the host: each [`protocol::SyncFrame`] runs the ticks up to its
    /// time, so the board's clock is simulated and the run is reproducible whatever the host's
    /// speed. Returns when nothing arrived for `idle`, or the link closed (the host is gone).
    pub fn run_lockstep<T: Transport>(
        &mut self,
        transport: &mut T,
        idle: Duration,
    ) -> Result<(), NodeError> {
        let half_period = 0.5 / self.config.feedback_rate_hz;
        let mut outbox = Vec::with_capacity(4);
        loop {
            let frame = match transport.receive(idle) {
                Ok(Some(frame)) => frame,
                Ok(None) | Err(TransportError::Closed) => return Ok(()),
                Err(e) => return Err(e.into()),
            };
            let Some(until) = self.handle(&frame) else {
                continue;
            };
            while self.time() <= until + half_period {
                self.step(|f| outbox.push(f))?;
                for f in outbox.drain(..) {
                    match transport.send(&f) {
                        Ok(()) => {}
                        Err(TransportError::Closed) => return Ok(()),
                        Err(e) => return Err(e.into()),
                    }
                }
            }
        }
    }

    /// Runs against the wall clock at the feedback rate: each tick takes what arrived, steps
    /// and sends. Returns after `duration` (if any), when nothing arrived for `idle` once a
    /// host had spoken, or when the link closed.
    pub fn run_realtime<T: Transport>(
        &mut self,
        transport: &mut T,
        duration: Option<Duration>,
        idle: Duration,
    ) -> Result<(), NodeError> {
        let rate = self.config.feedback_rate_hz;
        let period = Duration::from_secs_f64(1.0 / rate);
        let start = Instant::now();
        let mut last_heard: Option<Instant> = None;
        let mut outbox = Vec::with_capacity(4);
        for tick in 0u64.. {
            let deadline = start + Duration::from_secs_f64(tick as f64 / rate);
            if duration.is_some_and(|d| deadline - start >= d) {
                break;
            }
            loop {
                match transport.receive(Duration::ZERO) {
                    Ok(Some(frame)) => {
                        last_heard = Some(Instant::now());
                        self.handle(&frame);
                    }
                    Ok(None) => break,
                    Err(TransportError::Closed) => return Ok(()),
                    Err(e) => return Err(e.into()),
                }
            }
            if last_heard.is_some_and(|t| t.elapsed() >= idle) {
                break;
            }
            self.step(|f| outbox.push(f))?;
            for f in outbox.drain(..) {
                match transport.send(&f) {
                    Ok(()) => {}
                    Err(TransportError::Closed) => return Ok(()),
                    Err(e) => return Err(e.into()),
                }
            }
            let now = Instant::now();
            if deadline + period > now {
                std::thread::sleep(deadline + period - now);
            }
        }
        Ok(())
    }
}
