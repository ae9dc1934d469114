//! The Sinew CAN FD actuator protocol: frame identifiers, payload layouts, encoding and
//! decoding. `no_std`, allocation-free, shared by the host and the board.
//!
//! # Identifiers
//!
//! 11-bit standard identifiers laid out like CANopen's predefined connection set:
//! `id = function << 7 | node`, a 4-bit [`Function`] code and a 7-bit node id (1–127; 0 is
//! reserved). The function code sits in the high bits, so it decides arbitration: faults beat
//! control, control beats state, state beats knots.
//!
//! | function | id | direction | length | content |
//! |---|---|---|---|---|
//! | [`Function::Fault`] | 0x080 + n | board → host | 8 B | [`FaultFrame`] |
//! | [`Function::Control`] | 0x100 + n | host → board | 8 B | [`ControlFrame`]: enable / disable, watchdog |
//! | [`Function::State`] | 0x180 + n | board → host | 24 B | [`StateFrame`] at the feedback rate |
//! | [`Function::Knot`] | 0x200 + n | host → board | 48 B | [`KnotFrame`]: one knot of a policy |
//! | [`Function::Sync`] | 0x280 + n | host → board | 4 B | [`SyncFrame`]: lock-step clock (simulation) |
//! | [`Function::Heartbeat`] | 0x700 + n | board → host | 32 B | [`HeartbeatFrame`]: counters |
//!
//! # Encoding and quantisation
//!
//! All multi-byte fields are little-endian. Times are `u32` microseconds of the board's clock
//! (rounded to the nearest µs, so |error| ≤ 0.5 µs; the clock wraps after 4294.97 s ≈ 71.6 min,
//! and times past that are refused by the encoder). Physical values are IEEE-754 `f32` (relative
//! error ≤ 2⁻²⁴ ≈ 6·10⁻⁸ after the round trip f64 → f32 → f64), except the state frame's
//! current, an `i16` in mA (|error| ≤ 0.5 mA, range ±32.767 A). Reserved bytes and bits must be
//! zero, lengths must be exact and values finite: anything else is a [`DecodeError`], and the
//! receiver counts and drops the frame.
//!
//! ```
//! use sinew_can::protocol::{decode, encode, KnotFrame, Message, NodeId};
//!
//! let node = NodeId::new(3).unwrap();
//! let knot = KnotFrame {
//!     sequence: 42,
//!     start_time_us: 1_000,
//!     knot_period_us: 1_000,
//!     index: 0,
//!     count: 3,
//!     feedforward: 0.5,
//!     state: [1.0, 2.0, 0.01, 0.02],
//!     gain: [-5.0, -0.05, -100.0, -1.0],
//! };
//! let frame = encode(node, &Message::Knot(knot));
//! assert_eq!(frame.id(), 0x203);
//! assert_eq!(frame.data().len(), 48);
//! assert_eq!(decode(&frame), Ok((node, Message::Knot(knot))));
//! ```

use core::fmt;

mod codec;

pub use codec::{decode, decode_arbitrary, encode};

/// Largest CAN FD payload (bytes).
pub const MAX_PAYLOAD: usize = 64;

/// Most knots one policy publication may carry ([`KnotFrame::count`]).
pub const MAX_KNOTS: usize = 8;

/// The payload lengths a CAN FD frame can have (bytes): 0–8, 12, 16, 20, 24, 32, 48, 64.
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// A CAN FD frame with an 11-bit identifier and the bit-rate switch set: what the transports
/// carry. Always a valid FD length and identifier (checked by [`Frame::new`]).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    id: u16,
    len: u8,
    data: [u8; MAX_PAYLOAD],
}

/// Why raw bytes are not a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The identifier does not fit 11 bits.
    IdTooLarge {
        /// The offending identifier.
        id: u32,
    },
    /// The payload length is not one of [`FD_LENGTHS`].
    BadLength {
        /// The offending length (bytes).
        len: usize,
    },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::IdTooLarge { id } => write!(f, "identifier {id:#x} does not fit 11 bits"),
            Self::BadLength { len } => {
                write!(f, "payload of {len} bytes is not a CAN FD length")
            }
        }
    }
}

impl core::error::Error for FrameError {}

impl Frame {
    /// A frame with identifier `id` (≤ 0x7FF) and `payload` (a length of [`FD_LENGTHS`]).
    pub fn new(id: u32, payload: &[u8]) -> Result<Self, FrameError> {
        if id > 0x7FF {
            return Err(FrameError::IdTooLarge { id });
        }
        if !FD_LENGTHS.contains(&payload.len()) {
            return Err(FrameError::BadLength { len: payload.len() });
        }
        let mut data = [0; MAX_PAYLOAD];
        data[..payload.len()].copy_from_slice(payload);
        Ok(Self {
            id: id as u16,
            len: payload.len() as u8,
            data,
        })
    }

    /// The 11-bit identifier.
    pub fn id(&self) -> u16 {
        self.id
    }

    /// The payload.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Frame({:03X}##1", self.id)?;
        for byte in self.data() {
            write!(f, "{byte:02X}")?;
        }
        write!(f, ")")
    }
}

/// A node (actuator board) id, 1–127.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NodeId(u8);

impl NodeId {
    /// The id `id` if it lies in 1–127.
    pub fn new(id: u8) -> Option<Self> {
        (1..=127).contains(&id).then_some(Self(id))
    }

    /// The id as a number.
    pub fn get(self) -> u8 {
        self.0
    }
}

/// The 4-bit function code, the high bits of the identifier (lower wins arbitration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Function {
    /// Board → host: a fault (like CANopen EMCY).
    Fault = 0x1,
    /// Host → board: enable, disable, watchdog timeout.
    Control = 0x2,
    /// Board → host: encoders, velocity estimates, current, status, time.
    State = 0x3,
    /// Host → board: one knot of a policy publication.
    Knot = 0x4,
    /// Host → board: run the board's clock up to a time (lock-step simulation only).
    Sync = 0x5,
    /// Board → host: counters, at 10 Hz (like CANopen's heartbeat).
    Heartbeat = 0xE,
}

impl Function {
    /// Every function code.
    pub const ALL: [Function; 6] = [
        Self::Fault,
        Self::Control,
        Self::State,
        Self::Knot,
        Self::Sync,
        Self::Heartbeat,
    ];

    /// The payload length of this function's frames (bytes).
    pub const fn payload_len(self) -> usize {
        match self {
            Self::Fault | Self::Control => 8,
            Self::State => 24,
            Self::Knot => 48,
            Self::Sync => 4,
            Self::Heartbeat => 32,
        }
    }

    /// The identifier of this function for `node`.
    pub const fn id(self, node: NodeId) -> u16 {
        (self as u16) << 7 | node.0 as u16
    }

    fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|f| *f as u8 == code)
    }
}

/// One knot of a policy publication (host → board): knot `index` of `count`, at time
/// `start_time_us + index · knot_period_us`, with u*, x*, K of the two-mass actuator
/// (x = \[θm, θ̇m, q, q̇\], u = \[i\]).
///
/// Layout (48 B): sequence u32 @0, start time u32 @4, knot period u16 @8, index u8 @10,
/// count u8 @11, u* f32 @12, x* 4 × f32 @16, K 4 × f32 @32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnotFrame {
    /// Publication sequence number (–), the [`sinew_executor::Policy::sequence`].
    pub sequence: u32,
    /// Time of knot 0 of the publication on the board's clock (µs).
    pub start_time_us: u32,
    /// Knot period (µs), > 0.
    pub knot_period_us: u16,
    /// This knot's index, < `count`.
    pub index: u8,
    /// Knots in the publication, 2–[`MAX_KNOTS`]: the board's policy is the first count − 1
    /// knots, with the last knot's state as its terminal state.
    pub count: u8,
    /// Feedforward current u* (A).
    pub feedforward: f32,
    /// Planned state x* = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)].
    pub state: [f32; 4],
    /// Gain K = [A/rad, A·s/rad, A/rad, A·s/rad].
    pub gain: [f32; 4],
}

/// What the board's feedback law did in a state frame (2 bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeCode {
    /// Tracking the policy.
    Tracking = 0,
    /// The policy is older than its horizon: safe mode.
    Stale = 1,
    /// No policy (none yet, disabled, or dropped by the watchdog): safe mode.
    NoPolicy = 2,
    /// Non-finite estimate: safe mode.
    BadInput = 3,
}

/// The status bits of a [`StateFrame`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status {
    /// How the command was computed.
    pub mode: ModeCode,
    /// The host enabled the board.
    pub enabled: bool,
    /// The watchdog fired: no policy arrived within its timeout, the board is in safe mode.
    pub watchdog: bool,
    /// The board is faulted (see its [`FaultFrame`]); it commands zero current.
    pub fault: bool,
    /// The command was clamped to the current limit.
    pub clamped: bool,
}

impl Status {
    /// True unless the board tracks a policy: the command came from the safe mode.
    pub fn safe_mode(&self) -> bool {
        self.mode != ModeCode::Tracking || self.fault || !self.enabled
    }

    fn to_byte(self) -> u8 {
        self.mode as u8
            | (self.enabled as u8) << 2
            | (self.watchdog as u8) << 3
            | (self.fault as u8) << 4
            | (self.clamped as u8) << 5
    }

    fn from_byte(byte: u8) -> Result<Self, DecodeError> {
        if byte & 0xC0 != 0 {
            return Err(DecodeError::Reserved {
                function: Function::State,
                byte: 22,
            });
        }
        let mode = match byte & 3 {
            0 => ModeCode::Tracking,
            1 => ModeCode::Stale,
            2 => ModeCode::NoPolicy,
            _ => ModeCode::BadInput,
        };
        Ok(Self {
            mode,
            enabled: byte & 4 != 0,
            watchdog: byte & 8 != 0,
            fault: byte & 16 != 0,
            clamped: byte & 32 != 0,
        })
    }
}

/// The board's state (board → host), once per feedback tick.
///
/// Layout (24 B): time u32 @0, θm encoder f32 @4, q encoder f32 @8, θ̇m estimate f32 @12,
/// q̇ estimate f32 @16, current i16 (mA) @20, status u8 @22, held sequence (low 8 bits) u8 @23.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateFrame {
    /// Time of the sample on the board's clock (µs).
    pub time_us: u32,
    /// Motor encoder θm (rad).
    pub motor_angle: f32,
    /// Joint encoder q (rad).
    pub joint_angle: f32,
    /// Motor velocity estimate θ̇m (rad/s).
    pub motor_velocity: f32,
    /// Joint velocity estimate q̇ (rad/s).
    pub joint_velocity: f32,
    /// The current commanded this tick (mA).
    pub current_ma: i16,
    /// Status bits.
    pub status: Status,
    /// The low 8 bits of the held policy's sequence number (0 without one).
    pub sequence: u8,
}

/// What a [`ControlFrame`] asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlCommand {
    /// Zero current, drop the policy.
    Disable = 0,
    /// Accept policies; clears a fault.
    Enable = 1,
}

/// Enable or disable the board, and set its watchdog (host → board).
///
/// Layout (8 B): command u8 @0, reserved 3 B, watchdog timeout u32 (µs, 0 = keep) @4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControlFrame {
    /// Enable or disable.
    pub command: ControlCommand,
    /// The watchdog timeout (µs): safe mode when no policy arrives for this long; 0 keeps the
    /// board's current setting.
    pub watchdog_us: u32,
}

/// Lock-step clock (host → board, simulation only): run the board's clock up to `until_us`.
///
/// Layout (4 B): time u32 @0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SyncFrame {
    /// Run the feedback loop up to this time (µs).
    pub until_us: u32,
}

/// Why a board faulted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultCode {
    /// The watchdog fired (no policy within the timeout).
    Watchdog = 1,
    /// The (simulated) plant diverged or a sensor failed.
    Plant = 2,
}

/// A fault (board → host), sent once when it happens.
///
/// Layout (8 B): code u8 @0, reserved 3 B, time u32 (µs) @4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultFrame {
    /// What happened.
    pub code: FaultCode,
    /// When, on the board's clock (µs).
    pub time_us: u32,
}

/// The board's counters (board → host), at 10 Hz.
///
/// Layout (32 B): eight u32: time, frames received, malformed frames (length, id, reserved
/// bits), rejected values (NaN, out of range), stale knots (sequence), policies applied,
/// incomplete publications, watchdog trips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeartbeatFrame {
    /// Board clock (µs).
    pub time_us: u32,
    /// Frames received for this node (–).
    pub received: u32,
    /// Frames dropped as malformed: wrong length, unknown function, reserved bits set (–).
    pub malformed: u32,
    /// Knot frames dropped for a bad value: NaN or ∞, or beyond the board's limits (–).
    pub bad_values: u32,
    /// Knot frames dropped as stale: their sequence is not newer than the held policy's (–).
    pub stale: u32,
    /// Policies the feedback law took (–).
    pub applied: u32,
    /// Publications dropped incomplete because a newer one started first (–).
    pub incomplete: u32,
    /// Watchdog trips (–).
    pub watchdog_trips: u32,
}

/// A decoded frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    /// [`Function::Knot`].
    Knot(KnotFrame),
    /// [`Function::State`].
    State(StateFrame),
    /// [`Function::Control`].
    Control(ControlFrame),
    /// [`Function::Sync`].
    Sync(SyncFrame),
    /// [`Function::Fault`].
    Fault(FaultFrame),
    /// [`Function::Heartbeat`].
    Heartbeat(HeartbeatFrame),
}

impl Message {
    /// Its function code.
    pub fn function(&self) -> Function {
        match self {
            Self::Knot(_) => Function::Knot,
            Self::State(_) => Function::State,
            Self::Control(_) => Function::Control,
            Self::Sync(_) => Function::Sync,
            Self::Fault(_) => Function::Fault,
            Self::Heartbeat(_) => Function::Heartbeat,
        }
    }
}

/// Why a frame was refused. Each variant names the frame and the offending value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecodeError {
    /// Node id 0 (reserved).
    ReservedNode {
        /// The identifier.
        id: u16,
    },
    /// The function code is not one of [`Function`].
    UnknownFunction {
        /// The identifier.
        id: u16,
    },
    /// The payload length is not the function's.
    WrongLength {
        /// The function.
        function: Function,
        /// The length received (bytes).
        len: usize,
    },
    /// A reserved byte or bit is not zero, or an enumerated byte has no meaning.
    Reserved {
        /// The function.
        function: Function,
        /// Offset of the offending byte.
        byte: usize,
    },
    /// A physical value is NaN or infinite.
    NonFinite {
        /// Offset of the offending field.
        byte: usize,
        /// Its value.
        value: f32,
    },
    /// A knot frame's counts or period make no policy: count ∉ 2–[`MAX_KNOTS`], index ≥
    /// count, or a zero knot period.
    BadKnotLayout {
        /// The index.
        index: u8,
        /// The count.
        count: u8,
        /// The knot period (µs).
        knot_period_us: u16,
    },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ReservedNode { id } => write!(f, "frame {id:#05x}: node id 0 is reserved"),
            Self::UnknownFunction { id } => {
                write!(f, "frame {id:#05x}: unknown function code {:#x}", id >> 7)
            }
            Self::WrongLength { function, len } => write!(
                f,
                "{function:?} frame of {len} bytes, expected {}",
                function.payload_len()
            ),
            Self::Reserved { function, byte } => {
                write!(f, "{function:?} frame: byte {byte} holds a reserved value")
            }
            Self::NonFinite { byte, value } => {
                write!(f, "knot frame: value {value} at byte {byte} is not finite")
            }
            Self::BadKnotLayout {
                index,
                count,
                knot_period_us,
            } => write!(
                f,
                "knot frame: knot {index} of {count} with period {knot_period_us} µs \
                 (needs 2 ≤ count ≤ {MAX_KNOTS}, index < count, period > 0)"
            ),
        }
    }
}

impl core::error::Error for DecodeError {}

/// Seconds → µs of the board's clock, rounded; `None` if negative, not finite or past the
/// u32 range (71.6 min).
pub fn micros(seconds: f64) -> Option<u32> {
    // No f64::round without std: round half up by hand on the checked, non-negative range.
    let us = seconds * 1e6 + 0.5;
    (us.is_finite() && (0.0..u32::MAX as f64 + 1.0).contains(&us)).then_some(us as u32)
}

/// µs of the board's clock → seconds.
pub fn seconds(micros: u32) -> f64 {
    micros as f64 * 1e-6
}

/// A current (A) as the state frame's mA, rounded; `None` if not finite or beyond ±32.767 A.
pub fn milliamps(current: f64) -> Option<i16> {
    let ma = current * 1e3;
    if !(ma.is_finite() && ma.abs() < i16::MAX as f64 + 0.5) {
        return None;
    }
    // Round half away from zero by hand (no f64::round without std).
    let magnitude = (ma.abs() + 0.5) as i16;
    Some(if ma < 0.0 { -magnitude } else { magnitude })
}
