//! Transports carry [`Frame`]s between the host and a board: one trait (send; receive with a
//! timeout) over an in-process channel ([`InProcess`], for simulation and tests), UDP
//! ([`crate::UdpTransport`], between processes) and SocketCAN ([`crate::SocketCan`], Linux,
//! feature `socketcan`); [`Faulty`] injects loss, delay and reordering into any of them
//! ([`crate::Logged`], in its own file, writes the traffic as a candump log).

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::Duration;

pub use crate::error::TransportError;
use crate::protocol::{Frame, Function};

/// A link to the bus: send a frame, receive one with a timeout.
pub trait Transport: Send {
    /// Sends `frame` (does not wait for delivery).
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError>;
    /// The next frame, waiting at most `timeout` (zero: only what has already arrived);
    /// `Ok(None)` if none came.
    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError>;
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        (**self).send(frame)
    }
    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        (**self).receive(timeout)
    }
}

/// One end of an in-process link (a pair of channels).
///
/// ```
/// use std::time::Duration;
/// use sinew_can::{protocol::Frame, InProcess, Transport};
///
/// let (mut host, mut board) = InProcess::pair();
/// host.send(&Frame::new(0x201, &[1, 2, 3]).unwrap()).unwrap();
/// let frame = board.receive(Duration::ZERO).unwrap().unwrap();
/// assert_eq!(frame.data(), &[1, 2, 3]);
/// assert!(board.receive(Duration::ZERO).unwrap().is_none());
/// ```
pub struct InProcess {
    tx: Sender<Frame>,
    rx: Receiver<Frame>,
}

impl InProcess {
    /// Two connected ends.
    pub fn pair() -> (Self, Self) {
        let (a_tx, b_rx) = mpsc::channel();
        let (b_tx, a_rx) = mpsc::channel();
        (Self { tx: a_tx, rx: a_rx }, Self { tx: b_tx, rx: b_rx })
    }
}

impl Transport for InProcess {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        self.tx.send(*frame).map_err(|_| TransportError::Closed)
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let got = if timeout.is_zero() {
            self.rx.try_recv().map_err(|e| match e {
                mpsc::TryRecvError::Empty => RecvTimeoutError::Timeout,
                mpsc::TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
            })
        } else {
            self.rx.recv_timeout(timeout)
        };
        match got {
            Ok(frame) => Ok(Some(frame)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(TransportError::Closed),
        }
    }
}

/// Faults injected on the sending side of a [`Faulty`] transport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig {
    /// Fraction of frames dropped (–, 0–1).
    pub drop_fraction: f64,
    /// Fraction of frames held back and sent after the next one (–, 0–1): reordering.
    pub reorder_fraction: f64,
    /// Every frame is held back until this many later frames were sent (–): a delay of that
    /// many sender frames (in lock-step, about that many feedback periods).
    pub delay_frames: usize,
    /// Seed of the fault stream.
    pub seed: u64,
    /// Only frames of this function suffer (the others pass straight through, overtaking held
    /// ones); `None`: all frames. Lock-step runs fault only the knots: a held sync frame
    /// would stop the simulated clock.
    pub only: Option<Function>,
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self {
            drop_fraction: 0.0,
            reorder_fraction: 0.0,
            delay_frames: 0,
            seed: 1,
            only: None,
        }
    }
}

/// What a [`Faulty`] transport did (–).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Frames given to `send`.
    pub offered: u64,
    /// Frames dropped.
    pub dropped: u64,
    /// Frames sent after a later one.
    pub reordered: u64,
}

/// A transport that drops, delays and reorders the frames it sends (seeded, reproducible).
pub struct Faulty<T> {
    inner: T,
    config: FaultConfig,
    rng: u64,
    held: Option<Frame>,
    queue: std::collections::VecDeque<Frame>,
    counts: FaultCounts,
}

impl<T: Transport> Faulty<T> {
    /// Wraps `inner` with the faults of `config`.
    pub fn new(inner: T, config: FaultConfig) -> Self {
        Self {
            inner,
            config,
            rng: config.seed.max(1),
            held: None,
            queue: std::collections::VecDeque::new(),
            counts: FaultCounts::default(),
        }
    }

    /// What was done so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }

    fn uniform(&mut self) -> f64 {
        // xorshift64*
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        (self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn enqueue(&mut self, frame: Frame) -> Result<(), TransportError> {
        self.queue.push_back(frame);
        while self.queue.len() > self.config.delay_frames {
            let next = self.queue.pop_front().expect("longer than the delay");
            self.inner.send(&next)?;
        }
        Ok(())
    }
}

impl<T: Transport> Transport for Faulty<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        if self
            .config
            .only
            .is_some_and(|f| (frame.id() >> 7) as u8 != f as u8)
        {
            return self.inner.send(frame);
        }
        self.counts.offered += 1;
        if self.uniform() < self.config.drop_fraction {
            self.counts.dropped += 1;
            return Ok(());
        }
        if let Some(held) = self.held.take() {
            self.enqueue(*frame)?;
            return self.enqueue(held);
        }
        if self.uniform() < self.config.reorder_fraction {
            self.counts.reordered += 1;
            self.held = Some(*frame);
            return Ok(());
        }
        self.enqueue(*frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        self.inner.receive(timeout)
    }
}

/// The CAN frame format a protocol needs on a real bus.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FrameFormat {
    /// CAN FD with the bit-rate switch (the Sinew protocol: frames up to 64 bytes).
    #[default]
    Fd,
    /// Classic CAN 2.0 data frames, 0–8 bytes (the MIT protocol: motors that only speak
    /// classic CAN ignore or reject FD frames).
    Classic,
}
