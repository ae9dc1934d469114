//! The effects a real geared servo shows beyond Coulomb + viscous friction, one type per
//! effect implementing [`ServoEffect`]: the balance it enters, its parameters with bounds,
//! its plausibility rule and its terms, written for any scalar.

mod directional_load_friction;
mod effect;
mod load_friction;
mod load_stiction;
mod quadratic_load_friction;
mod stribeck;
mod torque_saturation;
mod voltage_sag;

pub use directional_load_friction::DirectionalLoadFriction;
pub use effect::{Balance, ServoEffect, StepContext};
pub use load_friction::LoadFriction;
pub use load_stiction::LoadStiction;
pub use quadratic_load_friction::QuadraticLoadFriction;
pub use stribeck::Stribeck;
pub use torque_saturation::TorqueSaturation;
pub use voltage_sag::VoltageSag;

use sinew_dynamics::Scalar;

use crate::model::ParameterInfo;

/// The effect library of the servo model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EffectKind {
    /// [`Stribeck`].
    Stribeck,
    /// [`LoadFriction`].
    LoadFriction,
    /// [`DirectionalLoadFriction`].
    DirectionalLoadFriction,
    /// [`LoadStiction`].
    LoadStiction,
    /// [`QuadraticLoadFriction`].
    QuadraticLoadFriction,
    /// [`TorqueSaturation`].
    TorqueSaturation,
    /// [`VoltageSag`].
    VoltageSag,
}

macro_rules! dispatch {
    ($kind:expr, $t:ident => $body:expr) => {
        match $kind {
            EffectKind::Stribeck => {
                type $t = Stribeck;
                $body
            }
            EffectKind::LoadFriction => {
                type $t = LoadFriction;
                $body
            }
            EffectKind::DirectionalLoadFriction => {
                type $t = DirectionalLoadFriction;
                $body
            }
            EffectKind::LoadStiction => {
                type $t = LoadStiction;
                $body
            }
            EffectKind::QuadraticLoadFriction => {
                type $t = QuadraticLoadFriction;
                $body
            }
            EffectKind::TorqueSaturation => {
                type $t = TorqueSaturation;
                $body
            }
            EffectKind::VoltageSag => {
                type $t = VoltageSag;
                $body
            }
        }
    };
}

impl EffectKind {
    /// Every effect, in the order candidates are tried.
    pub const ALL: [EffectKind; 7] = [
        EffectKind::Stribeck,
        EffectKind::LoadFriction,
        EffectKind::DirectionalLoadFriction,
        EffectKind::LoadStiction,
        EffectKind::QuadraticLoadFriction,
        EffectKind::TorqueSaturation,
        EffectKind::VoltageSag,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        dispatch!(self, E => E::NAME)
    }

    /// The effect of a name, if the library has it.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The balance it enters.
    pub fn enters(self) -> Balance {
        dispatch!(self, E => E::ENTERS)
    }

    /// Its parameters.
    pub fn parameters(self) -> &'static [ParameterInfo] {
        dispatch!(self, E => E::PARAMETERS)
    }

    /// Its plausibility rule.
    pub fn plausible(self, theta: &[f64]) -> Result<(), String> {
        dispatch!(self, E => E::plausible(theta))
    }

    /// Effects that describe the same thing and are not combined: the directional form
    /// replaces the plain load-dependent friction.
    pub fn excludes(self, other: EffectKind) -> bool {
        matches!(
            (self, other),
            (
                EffectKind::LoadFriction,
                EffectKind::DirectionalLoadFriction
            ) | (
                EffectKind::DirectionalLoadFriction,
                EffectKind::LoadFriction
            )
        )
    }

    pub(crate) fn friction_budget<S: Scalar>(self, theta: &[S], c: &StepContext<S>) -> S {
        dispatch!(self, E => E::friction_budget(theta, c))
    }

    pub(crate) fn motor_torque<S: Scalar>(self, theta: &[S], tau: S) -> S {
        dispatch!(self, E => E::motor_torque(theta, tau))
    }

    pub(crate) fn supply_resistance<S: Scalar>(self, theta: &[S]) -> S {
        dispatch!(self, E => E::supply_resistance(theta))
    }
}
