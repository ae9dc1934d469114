//! Why a frame was refused.

use core::fmt;

use super::frame::MAX_KNOTS;
use super::ids::Function;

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
