//! The two-rate run of [`sinew_executor::two_rate`] on a chosen backend: the simulator in
//! process, a board behind Sinew's CAN FD protocol (e.g. `sinew node`), or an MIT-protocol
//! motor ([`run_two_rate_mit`]). This is how the examples' `--backend` option reaches the
//! hardware path.
//!
//! ```
//! use sinew_can::two_rate::BackendChoice;
//!
//! assert!(matches!("sim".parse::<BackendChoice>(), Ok(BackendChoice::Sim)));
//! assert!(matches!("can-udp:127.0.0.1:7001".parse::<BackendChoice>(), Ok(BackendChoice::Can(_))));
//! assert!(matches!("mit-udp:127.0.0.1:7002".parse::<BackendChoice>(), Ok(BackendChoice::Mit(_))));
//! let error = "serial:/dev/ttyUSB0".parse::<BackendChoice>().unwrap_err();
//! assert!(error.to_string().contains("expected sim, can-udp:HOST:PORT"));
//! ```

mod choice;
mod error;
mod mit;
mod on;

pub use choice::{BackendChoice, CanOptions};
pub use error::TwoRateOnError;
pub use mit::{run_two_rate_mit, JOINT_ENCODER_ID, MIT_MODEL, MOTOR_ID};
pub use on::{run_two_rate_on, run_two_rate_on_limited};
