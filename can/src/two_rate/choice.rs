//! Where a two-rate run's plant lives, and how the host talks to a CAN board.

use std::path::Path;

use super::error::TwoRateOnError;
use crate::protocol::Function;
use crate::{Clock, FaultConfig, TransportSpec};

/// Where a two-rate run's plant lives: `sim` (simulated in process), `can-udp:HOST:PORT` or
/// `can:IFACE` (a board behind the CAN FD protocol, e.g. `sinew node`; the board's own plant),
/// `mit-udp:HOST:PORT` or `mit:IFACE` (an MIT-protocol motor, e.g.
/// `sinew node --protocol mit`; see [`run_two_rate_mit`](super::run_two_rate_mit)).
#[derive(Clone, Debug)]
pub enum BackendChoice {
    /// The simulator, in process.
    Sim,
    /// A board behind Sinew's CAN FD protocol at this transport.
    Can(TransportSpec),
    /// An MIT-protocol motor at this transport.
    Mit(TransportSpec),
}

impl std::str::FromStr for BackendChoice {
    type Err = TwoRateOnError;

    fn from_str(s: &str) -> Result<Self, TwoRateOnError> {
        if s == "sim" {
            return Ok(Self::Sim);
        }
        let (spec, mit) = match s.split_once(':') {
            Some(("can-udp", addr)) => (format!("udp:{addr}"), false),
            Some(("can", _)) => (s.to_string(), false),
            Some(("mit-udp", addr)) => (format!("udp:{addr}"), true),
            Some(("mit", iface)) => (format!("can:{iface}"), true),
            _ => {
                return Err(TwoRateOnError::UnknownBackend {
                    given: s.to_string(),
                })
            }
        };
        let spec: TransportSpec = spec.parse()?;
        Ok(if mit {
            Self::Mit(spec)
        } else {
            Self::Can(spec)
        })
    }
}

/// How the host talks to a CAN board.
#[derive(Clone, Copy, Debug)]
pub struct CanOptions<'a> {
    /// Who drives the board's clock.
    pub clock: Clock,
    /// Where the host writes the candump log of the link, if anywhere.
    pub log: Option<&'a Path>,
    /// Faults injected into the host's knot frames (loss, reordering, delay).
    pub faults: FaultConfig,
}

impl Default for CanOptions<'_> {
    /// Lock-step clock, no log, no faults (on knot frames only, when some are set).
    fn default() -> Self {
        Self {
            clock: Clock::Lockstep,
            log: None,
            faults: FaultConfig {
                only: Some(Function::Knot),
                ..FaultConfig::default()
            },
        }
    }
}
