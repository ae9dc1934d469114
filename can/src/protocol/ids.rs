//! Node ids and function codes: the two halves of an 11-bit identifier.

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

    pub(super) fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|f| *f as u8 == code)
    }
}
