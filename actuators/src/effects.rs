//! The switchable physical effects of the screw-nut-cable model (docs/reference.md §4). Each is off
//! unless its table appears in the parameter file, and each changes the dynamics exactly as
//! its doc comment says. The field names are the vocabulary of the discrepancy workflow.

use serde::{Deserialize, Serialize};

use crate::params::{Check, ParameterError};

/// Friction that varies along the screw: the motor-side Coulomb level becomes
/// C_f + a·sin(nφ) + b·cos(nφ) with φ = θm / screw_ratio (rad, the screw angle), i.e. eq. (1a)
/// gains −(a·sin(nφ) + b·cos(nφ))·sgn(θ̇m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionDependentFriction {
    /// Harmonic number n (per screw revolution), ≥ 1.
    pub harmonic: u32,
    /// Sine amplitude a (N·m).
    pub sin_amplitude: f64,
    /// Cosine amplitude b (N·m).
    pub cos_amplitude: f64,
    /// Motor revolutions per screw revolution (belt ratio), > 0; 1 for a direct drive.
    pub screw_ratio: f64,
}

/// Stribeck friction: the motor-side dry-friction level gains (F_s − F_c)·exp(−(θ̇m / v_s)²),
/// i.e. eq. (1a) gains −(F_s − F_c)·exp(−(θ̇m / v_s)²)·sgn(θ̇m) (it opposes the motion).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StribeckFriction {
    /// Static minus Coulomb friction F_s − F_c (N·m), ≥ 0.
    pub stiction_excess: f64,
    /// Stribeck velocity v_s (rad/s, motor side), > 0.
    pub stribeck_velocity: f64,
}

/// Dry friction at the joint: eq. (1b) gains − F_L·sgn(q̇), with sgn(q̇) ≈ tanh(c·|R|·q̇)
/// (c the sign sharpness: the same transition width as on the motor side, θ̇m = R·q̇).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCoulombFriction {
    /// F_L (N·m), ≥ 0.
    pub coulomb: f64,
}

/// Friction that grows with the transmitted load (a constrained ball screw): the motor-side
/// dry-friction level gains c₁·|τ_s| / |R|, i.e. eq. (1a) gains −c₁·|τ_s| / |R| · sgn(θ̇m),
/// τ_s the spring torque (|τ_s| smoothed over ~1 mN·m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadDependentFriction {
    /// c₁ (–), 1 − efficiency of the screw, in [0, 1).
    pub coefficient: f64,
}

/// Cogging: eq. (1a) gains + A·sin(N_c θm + ψ), independent of the direction of motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoggingTorque {
    /// Amplitude A (N·m), ≥ 0.
    pub amplitude: f64,
    /// Cycles per motor revolution N_c (lcm of slots and poles), ≥ 1.
    pub cycles_per_revolution: u32,
    /// Phase ψ (rad).
    pub phase: f64,
}

/// Direction-dependent stiffness (two cables of different lengths): k₊ = k + Δ/2 for δ > 0,
/// k₋ = k − Δ/2 for δ < 0, i.e. τ_s = k·δ + (Δ/2)·|δ| (|δ| smoothed over ~1e-5 rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AsymmetricStiffness {
    /// Δ = k₊ − k₋ (N·m/rad); |Δ| < 2k.
    pub stiffness_difference: f64,
}

/// A hardening spring: τ_s = k·δ + k₃·δ³.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardeningSpring {
    /// k₃ (N·m/rad³), ≥ 0.
    pub cubic_stiffness: f64,
}

/// Backlash: the spring sees the dead zone of δ, τ_s = k·dz(δ; β), 0 for |δ| ≤ β, smoothed
/// over `smoothing`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Backlash {
    /// Half-width β (rad, joint side), ≥ 0.
    pub half_width: f64,
    /// Smoothing width (rad), > 0.
    pub smoothing: f64,
}

/// A first-order current loop: the motor current i follows the command u with
/// di/dt = (u − i)/τ_c. Adds the state i (A): use the 5-state form of the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentLag {
    /// τ_c (s), > 0.
    pub time_constant: f64,
}

/// The set of switched-on effects (all off by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    /// See [`PositionDependentFriction`].
    pub position_dependent_friction: Option<PositionDependentFriction>,
    /// See [`StribeckFriction`].
    pub stribeck_friction: Option<StribeckFriction>,
    /// See [`LoadCoulombFriction`].
    pub load_coulomb_friction: Option<LoadCoulombFriction>,
    /// See [`LoadDependentFriction`].
    pub load_dependent_friction: Option<LoadDependentFriction>,
    /// See [`CoggingTorque`].
    pub cogging_torque: Option<CoggingTorque>,
    /// See [`AsymmetricStiffness`].
    pub asymmetric_stiffness: Option<AsymmetricStiffness>,
    /// See [`HardeningSpring`].
    pub hardening_spring: Option<HardeningSpring>,
    /// See [`Backlash`].
    pub backlash: Option<Backlash>,
    /// See [`CurrentLag`].
    pub current_lag: Option<CurrentLag>,
}

impl Effects {
    /// The effect names, exactly as in parameter files and discrepancy reports.
    pub const NAMES: [&'static str; 9] = [
        "position_dependent_friction",
        "stribeck_friction",
        "load_coulomb_friction",
        "load_dependent_friction",
        "cogging_torque",
        "asymmetric_stiffness",
        "hardening_spring",
        "backlash",
        "current_lag",
    ];

    /// The names of the switched-on effects, in [`Effects::NAMES`] order.
    pub fn enabled(&self) -> Vec<&'static str> {
        let on = [
            self.position_dependent_friction.is_some(),
            self.stribeck_friction.is_some(),
            self.load_coulomb_friction.is_some(),
            self.load_dependent_friction.is_some(),
            self.cogging_torque.is_some(),
            self.asymmetric_stiffness.is_some(),
            self.hardening_spring.is_some(),
            self.backlash.is_some(),
            self.current_lag.is_some(),
        ];
        Self::NAMES
            .iter()
            .zip(on)
            .filter(|(_, on)| *on)
            .map(|(n, _)| *n)
            .collect()
    }

    /// Range checks; `stiffness` is the nominal k (N·m/rad).
    pub fn validate(&self, stiffness: f64) -> Result<(), ParameterError> {
        if let Some(e) = &self.position_dependent_friction {
            let c = Check::new("effects.position_dependent_friction");
            c.within("harmonic", e.harmonic as f64, 1.0, f64::MAX, "must be ≥ 1")?;
            c.finite("sin_amplitude", e.sin_amplitude)?;
            c.finite("cos_amplitude", e.cos_amplitude)?;
            c.positive("screw_ratio", e.screw_ratio)?;
        }
        if let Some(e) = &self.stribeck_friction {
            let c = Check::new("effects.stribeck_friction");
            c.non_negative("stiction_excess", e.stiction_excess)?;
            c.positive("stribeck_velocity", e.stribeck_velocity)?;
        }
        if let Some(e) = &self.load_coulomb_friction {
            Check::new("effects.load_coulomb_friction").non_negative("coulomb", e.coulomb)?;
        }
        if let Some(e) = &self.load_dependent_friction {
            Check::new("effects.load_dependent_friction").within(
                "coefficient",
                e.coefficient,
                0.0,
                0.999,
                "must be in [0, 1)",
            )?;
        }
        if let Some(e) = &self.cogging_torque {
            let c = Check::new("effects.cogging_torque");
            c.non_negative("amplitude", e.amplitude)?;
            c.within(
                "cycles_per_revolution",
                e.cycles_per_revolution as f64,
                1.0,
                f64::MAX,
                "must be ≥ 1",
            )?;
            c.finite("phase", e.phase)?;
        }
        if let Some(e) = &self.asymmetric_stiffness {
            Check::new("effects.asymmetric_stiffness").within(
                "stiffness_difference",
                e.stiffness_difference,
                -2.0 * stiffness,
                2.0 * stiffness,
                "|k₊ − k₋| must be below 2k (both stiffnesses positive)",
            )?;
        }
        if let Some(e) = &self.hardening_spring {
            Check::new("effects.hardening_spring")
                .non_negative("cubic_stiffness", e.cubic_stiffness)?;
        }
        if let Some(e) = &self.backlash {
            let c = Check::new("effects.backlash");
            c.non_negative("half_width", e.half_width)?;
            c.positive("smoothing", e.smoothing)?;
        }
        if let Some(e) = &self.current_lag {
            Check::new("effects.current_lag").positive("time_constant", e.time_constant)?;
        }
        Ok(())
    }
}
