//! The SocketCAN transport (Linux, feature `socketcan`) on a raw CAN socket bound to an
//! interface (`can0`, `vcan0`): CAN FD frames with the bit-rate switch for the Sinew protocol,
//! or classic CAN 2.0 frames (≤ 8 bytes) for the MIT protocol ([`FrameFormat`]).

use std::time::Duration;

use socketcan::{
    CanAnyFrame, CanDataFrame, CanFdFrame, CanFdSocket, EmbeddedFrame, Frame as _, Socket,
    StandardId,
};

use crate::protocol::Frame;
use crate::transport::{FrameFormat, Transport, TransportError};

/// A raw CAN socket on one interface (FD-capable, so it reads both formats), sending frames
/// in one [`FrameFormat`].
pub struct SocketCan {
    socket: CanFdSocket,
    iface: String,
    format: FrameFormat,
}

impl SocketCan {
    /// Opens `iface` (e.g. `can0`) for CAN FD frames.
    pub fn open(iface: &str) -> Result<Self, TransportError> {
        Self::open_with(iface, FrameFormat::Fd)
    }

    /// Opens `iface` sending frames in `format` (classic for the MIT protocol).
    pub fn open_with(iface: &str, format: FrameFormat) -> Result<Self, TransportError> {
        let socket = CanFdSocket::open(iface).map_err(|source| TransportError::Io {
            what: format!("opening CAN interface {iface}"),
            source,
        })?;
        Ok(Self {
            socket,
            iface: iface.to_string(),
            format,
        })
    }

    /// The format frames are sent in.
    pub fn format(&self) -> FrameFormat {
        self.format
    }
}

/// The SocketCAN frame of `frame` in `format`: FD with the bit-rate switch, or a classic data
/// frame, which refuses a payload over 8 bytes with an error naming its length.
pub fn to_socketcan_as(frame: &Frame, format: FrameFormat) -> Result<CanAnyFrame, TransportError> {
    match format {
        FrameFormat::Fd => Ok(CanAnyFrame::Fd(to_socketcan(frame))),
        FrameFormat::Classic => {
            let id = StandardId::new(frame.id()).expect("Frame ids fit 11 bits");
            CanDataFrame::new(id, frame.data())
                .map(CanAnyFrame::Normal)
                .ok_or_else(|| TransportError::Io {
                    what: format!(
                        "a classic CAN frame with id {:#05x} of {} bytes",
                        frame.id(),
                        frame.data().len()
                    ),
                    source: std::io::Error::new(
                        std::io::ErrorKind::InvalidInput,
                        "classic CAN carries at most 8 bytes",
                    ),
                })
        }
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
        let out = to_socketcan_as(frame, self.format)?;
        self.socket
            .write_frame(&out)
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
    fn mit_frames_go_out_as_classic_can_and_fd_frames_stay_fd() {
        use crate::mit::{encode_command, Command, Limits};
        let limits = Limits::symmetric(12.5, 50.0, 500.0, 5.0, 18.0);
        let command = Command {
            position: 0.5,
            velocity: -1.0,
            kp: 20.0,
            kd: 1.0,
            torque: 2.0,
        };
        let bytes = encode_command(&limits, &command).0;
        let frame = Frame::new(0x01, &bytes).unwrap();
        let CanAnyFrame::Normal(classic) = to_socketcan_as(&frame, FrameFormat::Classic).unwrap()
        else {
            panic!("not a classic frame")
        };
        // A classic data frame: DLC 8, the same bytes, standard id; it comes back as the
        // same protocol frame.
        assert_eq!(
            (classic.raw_id(), classic.dlc(), classic.data()),
            (0x01, 8, &bytes[..])
        );
        assert!(!classic.is_extended() && !classic.is_remote_frame());
        assert_eq!(from_socketcan(&CanAnyFrame::Normal(classic)), Some(frame));
        // The same frame in FD format has the bit-rate switch; a 24-byte Sinew state frame
        // cannot be classic and says why.
        let CanAnyFrame::Fd(fd) = to_socketcan_as(&frame, FrameFormat::Fd).unwrap() else {
            panic!("not an FD frame")
        };
        assert!(fd.is_brs());
        let long = Frame::new(0x185, &[0; 24]).unwrap();
        let err = to_socketcan_as(&long, FrameFormat::Classic).unwrap_err();
        assert!(err.to_string().contains("24 bytes"), "{err}");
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
