//! The settings of a board node, the bounds its knots must respect, and its errors.

use crate::profile::{ProfileError, SLOTS};
use crate::protocol::{KnotFrame, NodeId};
use crate::transport::TransportError;

/// Bounds a knot must respect to be applied (beyond: counted as a bad value and dropped), per
/// frame slot (the two-mass profile's units in parentheses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnotLimits {
    /// Largest |u*| (input units: A).
    pub feedforward: f64,
    /// Largest |x*| per knot slot (θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)).
    pub state: [f64; SLOTS],
    /// Largest |K| per knot slot (A/rad, A·s/rad, A/rad, A·s/rad).
    pub gain: [f64; SLOTS],
}

impl Default for KnotLimits {
    /// Generous bounds for the presets: 100 A, 10⁴ rad and 10⁵ rad/s on the motor, 100 rad and
    /// 10³ rad/s on the joint, gains up to 10⁶ (input units per state unit).
    fn default() -> Self {
        Self {
            feedforward: 100.0,
            state: [1e4, 1e5, 100.0, 1e3],
            gain: [1e6; SLOTS],
        }
    }
}

impl KnotLimits {
    pub(crate) fn admits(&self, knot: &KnotFrame) -> bool {
        let within = |v: f32, limit: f64| (v as f64).abs() <= limit;
        within(knot.feedforward, self.feedforward)
            && (0..SLOTS).all(|i| within(knot.state[i], self.state[i]))
            && (0..SLOTS).all(|i| within(knot.gain[i], self.gain[i]))
    }
}

/// Settings of a [`Node`](crate::node::Node).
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
    /// The input limit does not fit the state frame's ±32.767 input units (±32.767 A).
    #[error("input limit {limit} exceeds the state frame's ±32.767 (A for a current)")]
    InputLimit {
        /// The offending limit (input units).
        limit: f64,
    },
    /// The feedback rate is not finite and > 0.
    #[error("feedback rate {rate_hz} Hz must be finite and > 0")]
    Rate {
        /// The offending rate (Hz).
        rate_hz: f64,
    },
    /// The frame profile does not fit the board's sensor sample.
    #[error("frame profile: {0}")]
    Profile(ProfileError),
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
