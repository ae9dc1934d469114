//! [`Logged`]: any transport, with its traffic written to a candump log.

use std::time::Duration;

use crate::candump::CandumpWriter;
use crate::error::TransportError;
use crate::protocol::Frame;
use crate::transport::Transport;

/// A transport that writes every frame it sends and receives to a candump log.
pub struct Logged<T> {
    inner: T,
    log: CandumpWriter,
}

impl<T: Transport> Logged<T> {
    /// Wraps `inner`, logging to `log`.
    pub fn new(inner: T, log: CandumpWriter) -> Self {
        Self { inner, log }
    }

    /// The log (e.g. to flush it).
    pub fn log_mut(&mut self) -> &mut CandumpWriter {
        &mut self.log
    }
}

impl<T: Transport> Transport for Logged<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        self.inner.send(frame)?;
        self.log.write_now(frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let frame = self.inner.receive(timeout)?;
        if let Some(frame) = &frame {
            self.log.write_now(frame)?;
        }
        Ok(frame)
    }
}
