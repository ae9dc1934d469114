//! The host side: [`CanBackend`], a [`Backend`] whose board runs the feedback law. The
//! executor's MPC publishes policies; the backend sends their first knots as knot frames and
//! reads the board's state frames back, both through the board's [`FrameProfile`].

use std::time::{Duration, Instant};

use nalgebra::SVector;
use sinew_executor::{Backend, BackendError, Command, CommandMode, Policy, StateEstimator};

use crate::profile::{state_frame_slots, FrameProfile, SLOTS};
use crate::protocol::{
    self, decode, encode, ControlCommand, ControlFrame, FaultFrame, Frame, HeartbeatFrame,
    KnotFrame, Message, ModeCode, NodeId, StateFrame, Status, SyncFrame, MAX_KNOTS,
};
use crate::transport::{Transport, TransportError};

/// Who drives the board's clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// The host: every [`Backend::advance_to`] sends a [`SyncFrame`] and waits for the board's
    /// state at that time. Simulated time, reproducible whatever the speed of either side
    /// (simulated boards only).
    Lockstep,
    /// The board runs on its own clock (real time); the host waits for state frames.
    FreeRunning,
}

/// Settings of a [`CanBackend`].
#[derive(Clone, Debug, PartialEq)]
pub struct CanBackendConfig {
    /// The actuator's name, used in errors.
    pub name: String,
    /// Its board's node id.
    pub node: NodeId,
    /// Who drives the clock.
    pub clock: Clock,
    /// Knot frames per publication (2–[`MAX_KNOTS`]): the board gets a policy of knots − 1
    /// knots plus a terminal state; 3 knots of 1 ms cover 2 ms, one lost publication.
    pub knots: usize,
    /// The board's watchdog timeout (s), sent when enabling: 2 ms, two periods of a 1 kHz MPC.
    pub watchdog_s: f64,
    /// How long to wait for a state frame before reporting the actuator lost (wall time).
    pub timeout: Duration,
}

impl CanBackendConfig {
    /// The defaults: lock-step, 3 knots, 2 ms watchdog, 200 ms timeout.
    pub fn new(name: &str, node: NodeId) -> Self {
        Self {
            name: name.to_string(),
            node,
            clock: Clock::Lockstep,
            knots: 3,
            watchdog_s: 2e-3,
            timeout: Duration::from_millis(200),
        }
    }
}

/// One state frame as the host reads it, through the board's [`FrameProfile`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardSample<const NX: usize> {
    /// Board time of the sample (s).
    pub time: f64,
    /// The board's state x̂ as its slots report it (state units; for the two-mass profile the
    /// θm and q encoders and the θ̇m and q̇ estimates).
    pub state: SVector<f64, NX>,
    /// The frame's four value slots as sent (profile units; unused slots 0).
    pub slots: [f64; SLOTS],
    /// The input the board commanded (input units: A for a current; ±1 mU resolution).
    pub input: f64,
    /// Its status bits.
    pub status: Status,
}

impl<const NX: usize> BoardSample<NX> {
    fn from_frame(s: &StateFrame, profile: &FrameProfile<NX>) -> Self {
        let slots = state_frame_slots(s);
        Self {
            time: protocol::seconds(s.time_us),
            state: profile.estimate_from_slots(slots),
            slots,
            input: s.current_ma as f64 * 1e-3,
            status: s.status,
        }
    }
}

/// The host's state estimate from the board's frames: x̂ = the [`BoardSample::state`] its
/// profile reads from the slots. The estimator runs on the board; the host only reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoardEstimate;

impl<const NX: usize> StateEstimator<NX, 1> for BoardEstimate {
    type Measurement = BoardSample<NX>;
    type Disturbance = ();

    fn update(&mut self, m: &BoardSample<NX>, _last_command: &SVector<f64, 1>) -> SVector<f64, NX> {
        m.state
    }
}

/// What the host counted on the link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HostCounters {
    /// Publications sent (–).
    pub publications: u64,
    /// Frames received from the board (–).
    pub received: u64,
    /// Frames refused as malformed or not from this board (–).
    pub refused: u64,
    /// State frames older than the newest one (reordered or late), ignored (–).
    pub stale_states: u64,
    /// Fault frames received (–).
    pub faults: u64,
}

/// A CAN actuator for the [`sinew_executor::Executor`]: the board runs the feedback law and
/// the estimator ([`Backend::runs_feedback`]), so the executor's MPC publishes to it and pairs
/// it with the [`BoardEstimate`].
///
/// ```
/// use std::time::Duration;
/// use nalgebra::SVector;
/// use sinew_actuators::ScrewCableSea;
/// use sinew_can::node::{Node, NodeConfig};
/// use sinew_can::profile::FrameProfile;
/// use sinew_can::{protocol::NodeId, CanBackend, CanBackendConfig, InProcess};
/// use sinew_executor::{sim_estimator, Backend, FeedbackLaw, SafeMode, SimBackend, SimConfig};
///
/// let plant = ScrewCableSea::paper();
/// let p = plant.parameters;
/// let estimator = sim_estimator(plant, p.reduction, p.stiffness, &SimConfig::default(), 5000.0).unwrap();
/// let law = FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroInput).unwrap();
/// let id = NodeId::new(1).unwrap();
/// let (host_end, mut board_end) = InProcess::pair();
/// let board = std::thread::spawn(move || {
///     let sim = SimBackend::new(plant, SimConfig::default());
///     let mut node = Node::new(NodeConfig::new(id), FrameProfile::two_mass(), law, estimator, sim).unwrap();
///     node.run_lockstep(&mut board_end, Duration::from_millis(200)).unwrap();
///     node.time()
/// });
/// let mut can = CanBackend::connect(CanBackendConfig::new("knee", id), FrameProfile::two_mass(), host_end).unwrap();
/// can.advance_to(1e-3).unwrap(); // five board ticks
/// let sample = can.read().unwrap();
/// assert!((sample.time - 1e-3).abs() < 1e-9 && sample.status.enabled);
/// drop(can);
/// assert!(board.join().unwrap() > 1e-3);
/// ```
pub struct CanBackend<T, const NX: usize> {
    config: CanBackendConfig,
    profile: FrameProfile<NX>,
    transport: T,
    target: f64,
    synced_to: Option<u32>,
    latest: Option<BoardSample<NX>>,
    heartbeat: Option<HeartbeatFrame>,
    last_fault: Option<FaultFrame>,
    counters: HostCounters,
}

impl<T: Transport, const NX: usize> CanBackend<T, NX> {
    /// Enables the board (setting its watchdog) and waits for its first state frame; the
    /// frames are laid out by `profile`, the board's.
    pub fn connect(
        config: CanBackendConfig,
        profile: FrameProfile<NX>,
        transport: T,
    ) -> Result<Self, BackendError> {
        let knots = config.knots;
        let mut backend = Self {
            config,
            profile,
            transport,
            target: 0.0,
            synced_to: None,
            latest: None,
            heartbeat: None,
            last_fault: None,
            counters: HostCounters::default(),
        };
        if !(2..=MAX_KNOTS).contains(&knots) {
            return Err(backend.link(format!(
                "{knots} knots per publication, expected 2–{MAX_KNOTS}"
            )));
        }
        let watchdog_us = protocol::micros(backend.config.watchdog_s)
            .filter(|&us| us > 0)
            .ok_or_else(|| {
                backend.link(format!(
                    "watchdog {} s out of range",
                    backend.config.watchdog_s
                ))
            })?;
        backend.send(&Message::Control(ControlFrame {
            command: ControlCommand::Enable,
            watchdog_us,
        }))?;
        // The first state: at t = 0 in lock-step, the board's current time otherwise.
        backend.sync()?;
        let first = backend.wait_for_state(0.0)?;
        backend.target = first.time;
        Ok(backend)
    }

    /// The newest state the board reported.
    pub fn latest(&self) -> Option<&BoardSample<NX>> {
        self.latest.as_ref()
    }

    /// The board's counters from its last heartbeat.
    pub fn board_counters(&self) -> Option<HeartbeatFrame> {
        self.heartbeat
    }

    /// The last fault the board reported.
    pub fn last_fault(&self) -> Option<FaultFrame> {
        self.last_fault
    }

    /// The host's link counters.
    pub fn counters(&self) -> HostCounters {
        self.counters
    }

    /// The settings.
    pub fn config(&self) -> &CanBackendConfig {
        &self.config
    }

    /// The frame layout.
    pub fn profile(&self) -> &FrameProfile<NX> {
        &self.profile
    }

    /// Disables the board (zero current).
    pub fn disable(&mut self) -> Result<(), BackendError> {
        self.send(&Message::Control(ControlFrame {
            command: ControlCommand::Disable,
            watchdog_us: 0,
        }))
    }

    /// The transport (e.g. a [`crate::Faulty`] one's counts).
    pub fn transport(&self) -> &T {
        &self.transport
    }

    fn link(&self, reason: String) -> BackendError {
        BackendError::Link {
            name: self.config.name.clone(),
            reason,
        }
    }

    fn send(&mut self, message: &Message) -> Result<(), BackendError> {
        let frame = encode(self.config.node, message);
        self.transport
            .send(&frame)
            .map_err(|e| self.link(e.to_string()))
    }

    /// Takes one frame from the board.
    fn take(&mut self, frame: &Frame) {
        self.counters.received += 1;
        let message = match decode(frame) {
            Ok((node, message)) if node == self.config.node => message,
            _ => {
                self.counters.refused += 1;
                return;
            }
        };
        match message {
            Message::State(state) => {
                let sample = BoardSample::from_frame(&state, &self.profile);
                if self.latest.is_some_and(|l| l.time >= sample.time) {
                    self.counters.stale_states += 1;
                } else {
                    self.latest = Some(sample);
                }
            }
            Message::Heartbeat(h) => self.heartbeat = Some(h),
            Message::Fault(f) => {
                self.counters.faults += 1;
                self.last_fault = Some(f);
            }
            Message::Knot(_) | Message::Control(_) | Message::Sync(_) => {
                self.counters.refused += 1;
            }
        }
    }

    /// Receives until the newest state is at least `time` (s) old, or the timeout: then the
    /// actuator is lost.
    fn wait_for_state(&mut self, time: f64) -> Result<BoardSample<NX>, BackendError> {
        let deadline = Instant::now() + self.config.timeout;
        // Take whatever already arrived first: the newest state wins.
        loop {
            match self.transport.receive(Duration::ZERO) {
                Ok(Some(frame)) => self.take(&frame),
                Ok(None) => break,
                Err(e) => return Err(self.link(e.to_string())),
            }
        }
        let half_tick = 1e-7;
        while !self.latest.is_some_and(|l| l.time >= time - half_tick) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(BackendError::Lost {
                    name: self.config.name.clone(),
                    time,
                });
            }
            match self.transport.receive(left) {
                Ok(Some(frame)) => self.take(&frame),
                Ok(None) => {}
                // The board's end of the link is gone: as silent as a board that stopped.
                Err(TransportError::Closed) => {
                    return Err(BackendError::Lost {
                        name: self.config.name.clone(),
                        time,
                    })
                }
                Err(e) => return Err(self.link(e.to_string())),
            }
        }
        Ok(self.latest.expect("checked by the loop"))
    }

    fn sync(&mut self) -> Result<(), BackendError> {
        if self.config.clock != Clock::Lockstep {
            return Ok(());
        }
        let until_us = protocol::micros(self.target).ok_or_else(|| {
            self.link(format!("time {} s past the protocol's clock", self.target))
        })?;
        if self.synced_to.is_some_and(|s| s >= until_us) {
            return Ok(());
        }
        self.synced_to = Some(until_us);
        self.send(&Message::Sync(SyncFrame { until_us }))
    }
}

impl<T: Transport, const NX: usize> Backend<NX, 1> for CanBackend<T, NX> {
    type Measurement = BoardSample<NX>;

    fn read(&mut self) -> Result<BoardSample<NX>, BackendError> {
        self.sync()?;
        let sample = self.wait_for_state(self.target)?;
        if sample.status.fault {
            if let Some(FaultFrame {
                code: protocol::FaultCode::Plant,
                time_us,
            }) = self.last_fault
            {
                return Err(BackendError::PlantDiverged {
                    time: protocol::seconds(time_us),
                });
            }
        }
        Ok(sample)
    }

    fn write_command(&mut self, _command: &SVector<f64, 1>) -> Result<(), BackendError> {
        Err(self.link("the board runs the feedback law: it takes policies, not currents".into()))
    }

    fn advance_to(&mut self, t: f64) -> Result<(), BackendError> {
        self.target = self.target.max(t);
        self.sync()
    }

    fn time(&self) -> f64 {
        self.target
    }

    fn runs_feedback(&self) -> bool {
        true
    }

    /// Sends the policy's first [`CanBackendConfig::knots`] knots (the last one past the
    /// horizon is the terminal state, with the last feedforward and gain).
    fn send_policy<const CAP: usize>(
        &mut self,
        policy: &Policy<NX, 1, CAP>,
    ) -> Result<(), BackendError> {
        let start_time_us = protocol::micros(policy.start_time()).ok_or_else(|| {
            self.link(format!(
                "policy start {} s past the protocol's clock",
                policy.start_time()
            ))
        })?;
        let period_us = (policy.knot_period() * 1e6).round();
        if !(1.0..=u16::MAX as f64).contains(&period_us) {
            return Err(self.link(format!(
                "knot period {} s outside 1 µs … 65.5 ms",
                policy.knot_period()
            )));
        }
        let count = self.config.knots.min(policy.len() + 1);
        let last = policy.len() - 1;
        for index in 0..count {
            let k = index.min(last);
            let state = if index <= last {
                policy.states()[index]
            } else {
                *policy.terminal_state()
            };
            let gain = policy.gains()[k].transpose();
            let knot = KnotFrame {
                sequence: policy.sequence(),
                start_time_us,
                knot_period_us: period_us as u16,
                index: index as u8,
                count: count as u8,
                feedforward: policy.feedforward()[k][0] as f32,
                state: self.profile.to_knot_slots(&state),
                gain: self.profile.to_knot_slots(&gain),
            };
            self.send(&Message::Knot(knot))?;
        }
        self.counters.publications += 1;
        Ok(())
    }

    fn board_command(&self) -> Option<Command<1>> {
        let l = self.latest?;
        Some(Command {
            input: SVector::from([l.input]),
            mode: if !l.status.enabled || l.status.fault {
                CommandMode::NoPolicy
            } else {
                match l.status.mode {
                    ModeCode::Tracking => CommandMode::Tracking,
                    ModeCode::Stale => CommandMode::Stale,
                    ModeCode::NoPolicy => CommandMode::NoPolicy,
                    ModeCode::BadInput => CommandMode::BadInput,
                }
            },
            clamped: l.status.clamped,
        })
    }
}
