//! A CAN FD frame as the transports carry it: identifier, length, payload.

use core::fmt;

/// Most knots one policy publication may carry ([`KnotFrame::count`](super::KnotFrame::count)).
pub const MAX_KNOTS: usize = 8;

/// Largest CAN FD payload (bytes).
pub const MAX_PAYLOAD: usize = 64;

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
