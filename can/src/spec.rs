//! Transport specifications as the command lines write them: `udp:ADDR`, `can:IFACE`.

use crate::transport::{FrameFormat, Transport, TransportError};
use crate::udp::UdpTransport;

/// A parsed transport specification.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TransportSpec {
    /// `udp:HOST:PORT`.
    Udp(String),
    /// `can:IFACE` (SocketCAN, feature `socketcan`).
    SocketCan(String),
}

impl std::str::FromStr for TransportSpec {
    type Err = TransportError;

    /// Parses `udp:ADDR` or `can:IFACE`.
    fn from_str(spec: &str) -> Result<Self, TransportError> {
        let bad = |reason: &str| TransportError::BadSpec {
            spec: spec.to_string(),
            reason: reason.to_string(),
        };
        match spec.split_once(':') {
            Some(("udp", addr)) if !addr.is_empty() => Ok(Self::Udp(addr.to_string())),
            Some(("can", iface)) if !iface.is_empty() => Ok(Self::SocketCan(iface.to_string())),
            _ => Err(bad("expected udp:HOST:PORT or can:IFACE")),
        }
    }
}

/// Opens the transport of `spec` for CAN FD frames (the Sinew protocol): the board listens
/// (`listen` true) on a UDP address, the host connects to it; SocketCAN is the same for both.
pub fn open_transport(
    spec: &TransportSpec,
    listen: bool,
) -> Result<Box<dyn Transport>, TransportError> {
    open_transport_with(spec, listen, FrameFormat::Fd)
}

/// [`open_transport`] with the frame format on a SocketCAN bus ([`FrameFormat::Classic`] for
/// the MIT protocol); UDP carries either format unchanged.
pub fn open_transport_with(
    spec: &TransportSpec,
    listen: bool,
    format: FrameFormat,
) -> Result<Box<dyn Transport>, TransportError> {
    let _ = format; // only SocketCAN distinguishes the formats
    match spec {
        TransportSpec::Udp(addr) if listen => Ok(Box::new(UdpTransport::listen(addr)?)),
        TransportSpec::Udp(addr) => Ok(Box::new(UdpTransport::connect(addr)?)),
        #[cfg(feature = "socketcan")]
        TransportSpec::SocketCan(iface) => {
            Ok(Box::new(crate::SocketCan::open_with(iface, format)?))
        }
        #[cfg(not(feature = "socketcan"))]
        TransportSpec::SocketCan(iface) => Err(TransportError::BadSpec {
            spec: format!("can:{iface}"),
            reason: "built without the `socketcan` feature (cargo build --features socketcan)"
                .into(),
        }),
    }
}
