//! The payloads of the protocol, one type per function code.

use super::decode_error::DecodeError;
use super::ids::Function;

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
    /// Knots in the publication, 2–[`MAX_KNOTS`](super::MAX_KNOTS): the board's policy is the first count − 1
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

    pub(super) fn to_byte(self) -> u8 {
        self.mode as u8
            | (self.enabled as u8) << 2
            | (self.watchdog as u8) << 3
            | (self.fault as u8) << 4
            | (self.clamped as u8) << 5
    }

    pub(super) fn from_byte(byte: u8) -> Result<Self, DecodeError> {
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
