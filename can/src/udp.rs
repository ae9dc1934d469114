//! CAN FD frames over UDP: one frame per datagram in the layout of Linux's `struct
//! canfd_frame` (little-endian): `can_id` u32, `len` u8, `flags` u8 (0x01 bit-rate switch,
//! 0x04 FD frame), two reserved bytes, then `len` payload bytes. Datagrams that are not such a
//! frame are dropped and counted ([`UdpTransport::malformed`]).

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use crate::protocol::{Frame, MAX_PAYLOAD};
use crate::transport::{Transport, TransportError};

/// The `flags` byte: bit-rate switch | FD frame.
const FLAGS: u8 = 0x01 | 0x04;

/// A UDP link: the board listens on an address and answers whoever spoke last; the host
/// connects to the board's address.
///
/// ```
/// use std::time::Duration;
/// use sinew_can::{protocol::Frame, Transport, UdpTransport};
///
/// let mut board = UdpTransport::listen("127.0.0.1:0").unwrap();
/// let mut host = UdpTransport::connect(&board.local_addr().unwrap().to_string()).unwrap();
/// host.send(&Frame::new(0x101, &[1; 8]).unwrap()).unwrap();
/// let got = board.receive(Duration::from_secs(1)).unwrap().unwrap();
/// assert_eq!(got.id(), 0x101);
/// board.send(&Frame::new(0x181, &[2; 24]).unwrap()).unwrap(); // back to the host
/// assert_eq!(host.receive(Duration::from_secs(1)).unwrap().unwrap().data(), &[2; 24]);
/// ```
pub struct UdpTransport {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    /// The peer is fixed (host side) rather than learnt from the last datagram (board side).
    fixed_peer: bool,
    malformed: u64,
    blocking: Option<bool>,
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> TransportError {
    move |source| TransportError::Io { what, source }
}

impl UdpTransport {
    /// The board side: listens on `addr` and sends to the address of the last datagram.
    pub fn listen(addr: &str) -> Result<Self, TransportError> {
        let socket = UdpSocket::bind(addr).map_err(io(format!("binding UDP {addr}")))?;
        Ok(Self {
            socket,
            peer: None,
            fixed_peer: false,
            malformed: 0,
            blocking: None,
        })
    }

    /// The host side: an ephemeral local port, sending to the board at `addr`.
    pub fn connect(addr: &str) -> Result<Self, TransportError> {
        let peer = addr
            .to_socket_addrs()
            .map_err(io(format!("resolving {addr}")))?
            .next()
            .ok_or_else(|| TransportError::BadSpec {
                spec: addr.to_string(),
                reason: "resolves to no address".into(),
            })?;
        let local = if peer.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        };
        let socket = UdpSocket::bind(local).map_err(io(format!("binding UDP {local}")))?;
        Ok(Self {
            socket,
            peer: Some(peer),
            fixed_peer: true,
            malformed: 0,
            blocking: None,
        })
    }

    /// The local address (e.g. the port [`UdpTransport::listen`] got for `:0`).
    pub fn local_addr(&self) -> Result<SocketAddr, TransportError> {
        self.socket
            .local_addr()
            .map_err(io("reading the local address".into()))
    }

    /// Datagrams dropped because they were not a CAN FD frame (–).
    pub fn malformed(&self) -> u64 {
        self.malformed
    }

    fn set_blocking(&mut self, timeout: Duration) -> Result<(), TransportError> {
        let want = !timeout.is_zero();
        if self.blocking != Some(want) {
            self.socket
                .set_nonblocking(!want)
                .map_err(io("setting the UDP socket mode".into()))?;
            self.blocking = Some(want);
        }
        if want {
            self.socket
                .set_read_timeout(Some(timeout))
                .map_err(io("setting the UDP read timeout".into()))?;
        }
        Ok(())
    }
}

/// The datagram of `frame`.
pub fn to_datagram(frame: &Frame) -> Vec<u8> {
    let mut datagram = Vec::with_capacity(8 + frame.data().len());
    datagram.extend_from_slice(&(frame.id() as u32).to_le_bytes());
    datagram.extend_from_slice(&[frame.data().len() as u8, FLAGS, 0, 0]);
    datagram.extend_from_slice(frame.data());
    datagram
}

/// The frame of a datagram, if it is one: an 11-bit id without flags, a CAN FD length that
/// matches the datagram.
pub fn from_datagram(datagram: &[u8]) -> Option<Frame> {
    let header = datagram.get(..8)?;
    let id = u32::from_le_bytes([header[0], header[1], header[2], header[3]]);
    let len = header[4] as usize;
    let payload = &datagram[8..];
    if len > MAX_PAYLOAD || payload.len() != len {
        return None;
    }
    Frame::new(id, payload).ok()
}

impl Transport for UdpTransport {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        let Some(peer) = self.peer else {
            // The board has not heard from a host yet: nobody to talk to.
            return Ok(());
        };
        match self.socket.send_to(&to_datagram(frame), peer) {
            Ok(_) => Ok(()),
            // A host that went away: the datagram is lost, as on a bus without a listener.
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => Ok(()),
            Err(source) => Err(TransportError::Io {
                what: format!("sending to {peer}"),
                source,
            }),
        }
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let mut buffer = [0u8; 8 + MAX_PAYLOAD + 1];
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            self.set_blocking(left)?;
            match self.socket.recv_from(&mut buffer) {
                Ok((n, from)) => {
                    if !self.fixed_peer {
                        self.peer = Some(from);
                    }
                    match from_datagram(&buffer[..n]) {
                        Some(frame) => return Ok(Some(frame)),
                        None => self.malformed += 1,
                    }
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Ok(None)
                }
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
                Err(source) => {
                    return Err(TransportError::Io {
                        what: "receiving UDP".into(),
                        source,
                    })
                }
            }
            if left.is_zero() {
                return Ok(None);
            }
        }
    }
}
