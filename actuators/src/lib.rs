//! # sinew-actuators
//!
//! Flexible actuator models for Sinew, each implemented once as a
//! [`ContinuousDynamics`](sinew_dynamics::ContinuousDynamics) that serves simulation, control
//! and identification:
//!
//! - [`ScrewCableSea`]: the screw-nut-cable series-elastic actuator of the humanoid Romeo
//!   (paper eq. 1, Table 1), with switchable physical [`Effects`];
//! - [`StiffSea`]: a stiff series-elastic actuator (motor, gearbox, stiff damped spring, torque
//!   measured from deflection; docs/reference.md §2), with a typical-values preset;
//! - [`McKibbenPair`]: an antagonistic pair of McKibben pneumatic muscles driving a link
//!   through a pulley, with first-order pressure lags (docs/reference.md §3, Das et al. 2016).
//!
//! and the costs of the paper's two tasks ([`tasks::position`], [`tasks::torque`]) with
//! references given as functions or loaded from CSV ([`load_reference_csv`]).
//!
//! Parameters load from TOML files (`presets/` holds one per preset); a bad file gets a
//! [`ParameterError`] naming the file, the field and the value.
#![deny(missing_docs)]

mod any;
pub mod effects;
pub mod friction;
mod mckibben;
mod params;
mod reference_csv;
mod screw_cable;
mod screw_cable_access;
mod screw_cable_dynamics;
mod screw_cable_linear;
mod screw_cable_parameter;
pub mod smooth;
mod stiff_sea;
pub mod tasks;

pub use any::AnyActuator;
pub use effects::Effects;
pub use friction::FrictionLaw;
pub use mckibben::{braid_coefficients, McKibbenCoefficients, McKibbenPair, McKibbenParameters};
pub use params::ParameterError;
pub use reference_csv::{load_reference_csv, ReferenceError};
pub use screw_cable::{ScrewCableParameters, ScrewCableSea};
pub use screw_cable_linear::LinearModelError;
pub use screw_cable_parameter::{ScrewCableParameter, PARAMETER_COUNT};
pub use stiff_sea::{StiffSea, StiffSeaCoefficients, StiffSeaParameters};
