//! Models identification can fit (the built-in ones and any other implementing
//! [`Parametric`]) and the parametric-model trait: what identification needs to know about a
//! model — its named free parameters (unit, bounds, sign, the effect each belongs to), the
//! log signals it reads (inputs, known disturbances, measured outputs) and the per-log
//! constants, and one step of its equations written for any scalar, so that dual numbers
//! give the Jacobian of a whole simulated log with respect to the parameters.
//!
//! Models are discrete in time because logs are: [`Parametric::step`] advances the state over
//! one (possibly irregular) sampling interval. A continuous-time model integrates its
//! derivative inside `step`, e.g. with [`rk4`].

mod builtin;
mod mckibben;
mod parametric;
mod runge_kutta;
mod screw_cable;
mod stiff_sea;

pub use builtin::{BuiltinModel, UnknownModelError};
pub use mckibben::McKibbenModel;
pub use parametric::{
    ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec, TWO_MASS_SIGNALS,
};
pub use runge_kutta::rk4;
pub use screw_cable::ScrewCableModel;
pub use stiff_sea::StiffSeaModel;
