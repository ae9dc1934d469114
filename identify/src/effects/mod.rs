//! The effect library of the models the generic discrepancy workflow
//! ([`generic_diagnose`](crate::generic_diagnose)) diagnoses: one type per effect implementing
//! [`ModelEffect`] — the balance it enters, its parameters with bounds, its plausibility rule
//! and its terms, written for any scalar — and [`EffectSet`], the effects a model carries and
//! the terms its equations call. The friction and actuation effects are those a real geared
//! servo shows beyond Coulomb + viscous friction; the spring effects are sized relative to the
//! model's own stiffness.

mod asymmetric_stiffness;
mod directional_load_friction;
mod effect;
mod effect_set;
mod hardening_spring;
mod kind;
mod load_friction;
mod load_stiction;
mod quadratic_load_friction;
mod stribeck;
mod torque_saturation;
mod voltage_sag;

pub use asymmetric_stiffness::AsymmetricStiffness;
pub use directional_load_friction::DirectionalLoadFriction;
pub use effect::{Balance, ModelEffect, SpringContext, StepContext};
pub use effect_set::EffectSet;
pub use hardening_spring::HardeningSpring;
pub use kind::EffectKind;
pub use load_friction::LoadFriction;
pub use load_stiction::LoadStiction;
pub use quadratic_load_friction::QuadraticLoadFriction;
pub use stribeck::Stribeck;
pub use torque_saturation::TorqueSaturation;
pub use voltage_sag::VoltageSag;
