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
mod codec;
mod decode_error;
mod frame;
mod ids;
mod messages;
mod units;

pub use codec::{decode, decode_arbitrary, encode};
pub use decode_error::DecodeError;
pub use frame::{Frame, FrameError, FD_LENGTHS, MAX_KNOTS, MAX_PAYLOAD};
pub use ids::{Function, NodeId};
pub use messages::{
    ControlCommand, ControlFrame, FaultCode, FaultFrame, HeartbeatFrame, KnotFrame, Message,
    ModeCode, StateFrame, Status, SyncFrame,
};
pub use units::{micros, milliamps, seconds};
