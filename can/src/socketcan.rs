//! The SocketCAN transport (Linux, feature `socketcan`): CAN FD frames with the bit-rate
//! switch on a raw CAN socket bound to an interface (`can0`, `vcan0`).

use std::time::Duration;

use socketcan::{
    CanAnyFrame, CanFdFrame, CanFdSocket, EmbeddedFrame, Frame as _, Socket, StandardId,
};

use crate::protocol::Frame;
use crate::transport::{Transport, TransportError};

/// A raw CAN FD socket on one interface.
pub struct SocketCan {
    socket: CanFdSocket,
    iface: String,
}

impl SocketCan {
    /// Opens `iface` (e.g. `can0`) for CAN FD frames.
    pub fn open(iface: &str) -> Result<Self, TransportError> {
        let socket = CanFdSocket::open(iface).map_err(|source| TransportError::Io {
            what: format!("opening CAN interface {iface}"),
            source,
        })?;
        Ok(Self {
            socket,
            iface: iface.to_string(),
        })
    }
}

/// The SocketCAN frame of `frame`: an FD frame, 11-bit id, bit-rate switch set.
pub fn to_socketcan(frame: &Frame) -> CanFdFrame {
    let id = StandardId::new(frame.id()).expect("Frame ids fit 11 bits");
    let mut fd = CanFdFrame::new(id, frame.data()).expect("Frame lengths are FD lengths");
    fd.set_brs(true);
    fd
}

/// Our frame of a received SocketCAN frame: only 11-bit data frames (classic or FD) are
/// protocol frames; extended ids, remote and error frames give `None`.
pub fn from_socketcan(frame: &CanAnyFrame) -> Option<Frame> {
    let (extended, id, data) = match frame {
        CanAnyFrame::Fd(f) => (f.is_extended(), f.raw_id(), f.data()),
        CanAnyFrame::Normal(f) => (f.is_extended(), f.raw_id(), f.data()),
        CanAnyFrame::Remote(_) | CanAnyFrame::Error(_) => return None,
    };
    if extended {
        return None;
    }
    Frame::new(id, data).ok()
}

impl Transport for SocketCan {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        self.socket
            .write_frame(&to_socketcan(frame))
            .map_err(|source| TransportError::Io {
                what: format!("writing to {}", self.iface),
                source,
            })
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        // A zero read timeout would mean "block forever" to the kernel.
        let timeout = timeout.max(Duration::from_micros(1));
        match self.socket.read_frame_timeout(timeout) {
            Ok(frame) => Ok(from_socketcan(&frame)),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                Ok(None)
            }
            Err(source) => Err(TransportError::Io {
                what: format!("reading from {}", self.iface),
                source,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{encode, ControlCommand, ControlFrame, Message, NodeId};

    #[test]
    fn protocol_frames_survive_the_socketcan_frame_type() {
        let node = NodeId::new(5).unwrap();
        let frame = encode(
            node,
            &Message::Control(ControlFrame {
                command: ControlCommand::Enable,
                watchdog_us: 2000,
            }),
        );
        let fd = to_socketcan(&frame);
        assert!(fd.is_brs());
        assert_eq!(fd.raw_id(), 0x105);
        assert_eq!(from_socketcan(&CanAnyFrame::Fd(fd)), Some(frame));
    }

    #[test]
    fn extended_ids_are_not_protocol_frames() {
        let id = socketcan::ExtendedId::new(0x105).unwrap();
        let fd = CanFdFrame::new(id, &[0; 8]).unwrap();
        assert_eq!(from_socketcan(&CanAnyFrame::Fd(fd)), None);
    }

    #[test]
    fn opening_a_missing_interface_names_it() {
        let err = SocketCan::open("sinew-no-such-can").err().unwrap();
        assert!(err.to_string().contains("sinew-no-such-can"), "{err}");
    }
}
