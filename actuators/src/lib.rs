//! # sinew-actuators
//!
//! Flexible actuator models for Sinew, each implemented once as a
//! [`ContinuousDynamics`](sinew_dynamics::ContinuousDynamics) that serves simulation, control
//! and identification:
//!
//! - [`ScrewCableSea`]: the screw-nut-cable series-elastic actuator of the humanoid Romeo
//!   (paper eq. 1, Table 1), with switchable physical [`Effects`];
//!
//! and the costs of the paper's two tasks ([`tasks::position`], [`tasks::torque`]) with
//! references given as functions or loaded from CSV ([`load_reference_csv`]).
//!
//! Parameters load from TOML files (`presets/` holds one per preset); a bad file gets a
//! [`ParameterError`] naming the file, the field and the value.
#![deny(missing_docs)]

pub mod effects;
mod params;
mod reference_csv;
mod screw_cable;
pub mod smooth;
pub mod tasks;

pub use effects::Effects;
pub use params::ParameterError;
pub use reference_csv::{load_reference_csv, ReferenceError};
pub use screw_cable::{ScrewCableParameters, ScrewCableSea};
