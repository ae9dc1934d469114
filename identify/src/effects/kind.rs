//! [`EffectKind`]: the library as one enum, dispatching to the effect types.

use sinew_dynamics::Scalar;

use super::asymmetric_stiffness::AsymmetricStiffness;
use super::directional_load_friction::DirectionalLoadFriction;
use super::effect::{Balance, ModelEffect, SpringContext, StepContext};
use super::hardening_spring::HardeningSpring;
use super::load_friction::LoadFriction;
use super::load_stiction::LoadStiction;
use super::quadratic_load_friction::QuadraticLoadFriction;
use super::stribeck::Stribeck;
use super::torque_saturation::TorqueSaturation;
use super::voltage_sag::VoltageSag;
use crate::model::ParameterInfo;

/// The effect library.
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
    /// [`HardeningSpring`].
    HardeningSpring,
    /// [`AsymmetricStiffness`].
    AsymmetricStiffness,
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
            EffectKind::HardeningSpring => {
                type $t = HardeningSpring;
                $body
            }
            EffectKind::AsymmetricStiffness => {
                type $t = AsymmetricStiffness;
                $body
            }
        }
    };
}

impl EffectKind {
    /// Every effect, in the order candidates are tried (a model is offered those that enter
    /// one of its balances).
    pub const ALL: [EffectKind; 9] = [
        EffectKind::Stribeck,
        EffectKind::LoadFriction,
        EffectKind::DirectionalLoadFriction,
        EffectKind::LoadStiction,
        EffectKind::QuadraticLoadFriction,
        EffectKind::TorqueSaturation,
        EffectKind::VoltageSag,
        EffectKind::HardeningSpring,
        EffectKind::AsymmetricStiffness,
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

    pub(crate) fn actuation_torque<S: Scalar>(self, theta: &[S], tau: S) -> S {
        dispatch!(self, E => E::actuation_torque(theta, tau))
    }

    pub(crate) fn supply_resistance<S: Scalar>(self, theta: &[S]) -> S {
        dispatch!(self, E => E::supply_resistance(theta))
    }

    pub(crate) fn spring_torque<S: Scalar>(self, theta: &[S], c: &SpringContext<S>) -> S {
        dispatch!(self, E => E::spring_torque(theta, c))
    }
}
