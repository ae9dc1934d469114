//! The transports' error type, shared by the transports and the traffic log.

/// Why a transport failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// An operating-system call failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done (with the address or interface).
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The other end of an in-process link is gone.
    #[error("the other end of the in-process link is closed")]
    Closed,
    /// A transport specification (e.g. `udp:ADDR`) could not be parsed.
    #[error("bad transport `{spec}`: {reason}")]
    BadSpec {
        /// The specification.
        spec: String,
        /// Why.
        reason: String,
    },
}
