//! The board's end of `--transport`.

use sinew::can::candump::CandumpWriter;
use sinew::can::{
    open_transport_with, FrameFormat, Logged, Transport, TransportSpec, UdpTransport,
};

use super::args::{NodeArgs, NodeProtocol};
use crate::error::CliError;

/// The board's end of `--transport` (a UDP socket listening, SocketCAN), logged with
/// `--log`; prints where it listens.
pub(crate) fn board_link(args: &NodeArgs) -> Result<Box<dyn Transport>, CliError> {
    let spec: TransportSpec = args.transport.parse()?;
    let link: Box<dyn Transport> = match &spec {
        TransportSpec::Udp(addr) => {
            let udp = UdpTransport::listen(addr)?;
            // Say where: a port 0 request gets a free one.
            println!("listening on {}", udp.local_addr()?);
            Box::new(udp)
        }
        other => {
            // The MIT protocol is classic CAN; the Sinew protocol CAN FD.
            let format = match args.protocol {
                NodeProtocol::Mit => FrameFormat::Classic,
                NodeProtocol::Sinew => FrameFormat::Fd,
            };
            let link = open_transport_with(other, true, format)?;
            println!("listening on {}", args.transport);
            link
        }
    };
    Ok(match &args.log {
        Some(path) => Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?)),
        None => link,
    })
}
