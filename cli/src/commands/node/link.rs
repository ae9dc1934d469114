//! The board's end of `--transport`.

use sinew::can::candump::CandumpWriter;
use sinew::can::{open_transport, Logged, Transport, TransportSpec, UdpTransport};

use super::args::NodeArgs;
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
            let link = open_transport(other, true)?;
            println!("listening on {}", args.transport);
            link
        }
    };
    Ok(match &args.log {
        Some(path) => Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?)),
        None => link,
    })
}
