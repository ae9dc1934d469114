//! # sinew-can
//!
//! The CAN FD link between Sinew's host-side MPC and an actuator board (docs/design.md, "Two-rate
//! deployment", docs/reference.md §7): the host sends a few knots (u*, x*, K) of every policy at the
//! MPC rate, the board closes the 5 kHz loop with its own [`FeedbackLaw`] and Kalman filter
//! and sends its state back at the feedback rate.
//!
//! - [`protocol`] (`no_std`, allocation-free, shared by both sides): identifiers, payload
//!   layouts, quantisation, [`protocol::encode`] / [`protocol::decode`]; the same layout as
//!   the shipped DBC file `can/sinew.dbc` ([`dbc`]).
//! - [`busload`] (`no_std`): frame durations from the CAN and CAN FD formats, bus load and
//!   actuators per bus.
//! - Transports (`std`) behind [`Transport`]: [`InProcess`], [`UdpTransport`],
//!   `SocketCan` (feature `socketcan`, Linux), with [`Faulty`] (loss, delay, reordering) and
//!   [`Logged`] (a [`candump`] traffic log) around any of them.
//! - [`profile`] (`no_std`): [`profile::FrameProfile`], which state of a model travels in
//!   which frame slot (the two-mass actuators and a joint-only model ship as profiles).
//! - [`node`]: the board, a virtual actuator speaking the protocol ([`node::Node`]), for any
//!   estimator and plant whose frames a profile lays out.
//! - [`CanBackend`]: the host side, a [`sinew_executor::Backend`] whose board runs the
//!   feedback law, for the [`sinew_executor::Executor`].
//! - [`mit`]: the MIT mini-cheetah protocol of off-the-shelf quasi-direct-drive motors
//!   (CubeMars AK series): impedance commands, replies, the mode frames (`no_std`); with
//!   `std` the motor-model table, a simulated MIT motor and its node, and `MitBackend`, the
//!   host side that turns MPC policies into impedance commands.
//!
//! The frames carry one input and up to four states: the two-mass actuators (x = [θm, θ̇m, q,
//! q̇], one current) and any other one-input model of ≤ 4 states through its
//! [`profile::FrameProfile`]; the McKibben pair (two inputs) does not fit.
//!
//! ```
//! use sinew_can::busload::{actuator_load, Traffic};
//!
//! // State at 5 kHz and 3 knot frames at 1 kHz, 1 Mbit/s nominal, 5 Mbit/s data phase.
//! let traffic = Traffic { state_hz: 5000.0, policy_hz: 1000.0, knots: 3 };
//! let (best, worst) = actuator_load(&traffic, 1e6, 5e6);
//! assert!(best > 0.6 && worst < 0.9); // one actuator per bus at these rates
//! ```
//!
//! [`FeedbackLaw`]: sinew_executor::FeedbackLaw
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod busload;
pub mod mit;
pub mod profile;
pub mod protocol;

#[cfg(feature = "std")]
mod backend;
#[cfg(feature = "std")]
pub mod candump;
#[cfg(feature = "std")]
pub mod dbc;
#[cfg(feature = "std")]
mod error;
#[cfg(feature = "std")]
mod logged;
#[cfg(feature = "std")]
pub mod node;
#[cfg(feature = "socketcan")]
mod socketcan;
#[cfg(feature = "std")]
mod spec;
#[cfg(feature = "std")]
mod transport;
#[cfg(feature = "std")]
pub mod two_rate;
#[cfg(feature = "std")]
mod udp;

#[cfg(feature = "std")]
pub use backend::{BoardEstimate, BoardSample, CanBackend, CanBackendConfig, Clock, HostCounters};
#[cfg(feature = "std")]
pub use error::TransportError;
#[cfg(feature = "std")]
pub use logged::Logged;
#[cfg(feature = "socketcan")]
pub use socketcan::{from_socketcan, to_socketcan, to_socketcan_as, SocketCan};
#[cfg(feature = "std")]
pub use spec::{open_transport, open_transport_with, TransportSpec};
#[cfg(feature = "std")]
pub use transport::{FaultConfig, FaultCounts, Faulty, FrameFormat, InProcess, Transport};
#[cfg(feature = "std")]
pub use udp::{from_datagram, to_datagram, UdpTransport};
