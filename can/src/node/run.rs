//! The node's two loops: lock-step with a host that drives the clock, or against the wall
//! clock at the feedback rate.

use std::time::{Duration, Instant};

use sinew_executor::{Backend, SensorReading, StateEstimator};

use super::{Node, NodeError};
use crate::protocol::Frame;
use crate::transport::{Transport, TransportError};

/// Sends what a tick produced; `Ok(false)` if the link closed (the host is gone).
fn flush<T: Transport>(transport: &mut T, outbox: &mut Vec<Frame>) -> Result<bool, NodeError> {
    for f in outbox.drain(..) {
        match transport.send(&f) {
            Ok(()) => {}
            Err(TransportError::Closed) => return Ok(false),
            Err(e) => return Err(e.into()),
        }
    }
    Ok(true)
}

impl<E, P, const NX: usize, const NY: usize> Node<E, P, NX, NY>
where
    E: StateEstimator<NX, 1, Measurement = SensorReading<NY, 1>>,
    P: Backend<NX, 1, Measurement = SensorReading<NY, 1>>,
{
    /// Runs in lock-step with the host: each [`crate::protocol::SyncFrame`] runs the ticks up
    /// to its time, so the board's clock is simulated and the run is reproducible whatever the
    /// host's speed. Returns when nothing arrived for `idle`, or the link closed (the host is
    /// gone).
    pub fn run_lockstep<T: Transport>(
        &mut self,
        transport: &mut T,
        idle: Duration,
    ) -> Result<(), NodeError> {
        let half_period = 0.5 / self.config.feedback_rate_hz;
        let mut outbox = Vec::with_capacity(4);
        loop {
            let frame = match transport.receive(idle) {
                Ok(Some(frame)) => frame,
                Ok(None) | Err(TransportError::Closed) => return Ok(()),
                Err(e) => return Err(e.into()),
            };
            let Some(until) = self.handle(&frame) else {
                continue;
            };
            while self.time() <= until + half_period {
                self.step(|f| outbox.push(f))?;
                if !flush(transport, &mut outbox)? {
                    return Ok(());
                }
            }
        }
    }

    /// Runs against the wall clock at the feedback rate: each tick takes what arrived, steps
    /// and sends. Returns after `duration` (if any), when nothing arrived for `idle` once a
    /// host had spoken, or when the link closed.
    pub fn run_realtime<T: Transport>(
        &mut self,
        transport: &mut T,
        duration: Option<Duration>,
        idle: Duration,
    ) -> Result<(), NodeError> {
        let rate = self.config.feedback_rate_hz;
        let period = Duration::from_secs_f64(1.0 / rate);
        let start = Instant::now();
        let mut last_heard: Option<Instant> = None;
        let mut outbox = Vec::with_capacity(4);
        for tick in 0u64.. {
            let deadline = start + Duration::from_secs_f64(tick as f64 / rate);
            if duration.is_some_and(|d| deadline - start >= d) {
                break;
            }
            loop {
                match transport.receive(Duration::ZERO) {
                    Ok(Some(frame)) => {
                        last_heard = Some(Instant::now());
                        self.handle(&frame);
                    }
                    Ok(None) => break,
                    Err(TransportError::Closed) => return Ok(()),
                    Err(e) => return Err(e.into()),
                }
            }
            if last_heard.is_some_and(|t| t.elapsed() >= idle) {
                break;
            }
            self.step(|f| outbox.push(f))?;
            if !flush(transport, &mut outbox)? {
                return Ok(());
            }
            let now = Instant::now();
            if deadline + period > now {
                std::thread::sleep(deadline + period - now);
            }
        }
        Ok(())
    }
}
