//! The effects the independent bench hides in its plant, one at a time.

use super::parameters::PlantParameters;

/// One effect hidden in the plant (N·m, rad, s; motor side unless said).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HiddenEffect {
    /// Nothing beyond the nominal two-mass model.
    None,
    /// The motor friction budget is C_f + a·sin(nθm) + b·cos(nθm).
    PositionDependentFriction {
        /// n per motor revolution.
        harmonic: u32,
        /// a (N·m).
        sin_amplitude: f64,
        /// b (N·m).
        cos_amplitude: f64,
    },
    /// The motor friction budget is C_f + (F_s − C_f)·exp(−(ωm/v_s)²).
    Stribeck {
        /// F_s (N·m).
        static_friction: f64,
        /// v_s (rad/s, motor side).
        velocity: f64,
    },
    /// Dry friction at the joint, budget F_L (N·m).
    LoadCoulombFriction {
        /// F_L (N·m).
        friction: f64,
    },
    /// The motor friction budget is C_f + c₁·|τ_s|/R.
    LoadDependentFriction {
        /// c₁ (–).
        coefficient: f64,
    },
    /// τ_cog = A·sin(N θm + ψ) on the motor.
    Cogging {
        /// A (N·m).
        amplitude: f64,
        /// N per motor revolution.
        cycles: u32,
        /// ψ (rad).
        phase: f64,
    },
    /// k + Δ/2 for δ ≥ 0, k − Δ/2 for δ < 0.
    AsymmetricStiffness {
        /// Δ (N·m/rad).
        difference: f64,
    },
    /// τ_s = kδ + k₃δ³.
    HardeningSpring {
        /// k₃ (N·m/rad³).
        cubic: f64,
    },
    /// An exact dead zone of half-width β in δ.
    Backlash {
        /// β (rad, joint side).
        half_width: f64,
    },
    /// The winding current follows the command through a first-order lag.
    CurrentLag {
        /// τ_c (s).
        time_constant: f64,
    },
}

impl HiddenEffect {
    /// The name of the effect in Sinew's effect vocabulary (`none` for the null case).
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::PositionDependentFriction { .. } => "position_dependent_friction",
            Self::Stribeck { .. } => "stribeck_friction",
            Self::LoadCoulombFriction { .. } => "load_coulomb_friction",
            Self::LoadDependentFriction { .. } => "load_dependent_friction",
            Self::Cogging { .. } => "cogging_torque",
            Self::AsymmetricStiffness { .. } => "asymmetric_stiffness",
            Self::HardeningSpring { .. } => "hardening_spring",
            Self::Backlash { .. } => "backlash",
            Self::CurrentLag { .. } => "current_lag",
        }
    }

    /// The ten cases of the sweep (the null case and each effect), sized against the Coulomb
    /// level C_f and the stiffness k of [`BenchCase::truth`](super::BenchCase::truth): position-dependent friction
    /// ±60 % of C_f, Stribeck F_s = 2.5 C_f, cogging 25 % of C_f, load Coulomb 0.5 N·m at the
    /// joint, load-dependent c₁ = 0.3, ±15 % stiffness, k₃ = 4e6 N·m/rad³, β = 0.3 mrad,
    /// τ_c = 2 ms.
    pub fn sweep() -> [Self; 10] {
        let truth = PlantParameters::sweep_truth();
        let c = truth.coulomb_friction;
        [
            Self::None,
            Self::PositionDependentFriction {
                harmonic: 2,
                sin_amplitude: 0.5 * c,
                cos_amplitude: -0.33 * c,
            },
            Self::Stribeck {
                static_friction: 2.5 * c,
                velocity: 5.0,
            },
            Self::LoadCoulombFriction { friction: 0.5 },
            Self::LoadDependentFriction { coefficient: 0.3 },
            Self::Cogging {
                amplitude: 0.25 * c,
                cycles: 12,
                phase: 0.7,
            },
            Self::AsymmetricStiffness {
                difference: 0.3 * truth.stiffness,
            },
            Self::HardeningSpring { cubic: 4e6 },
            Self::Backlash { half_width: 3e-4 },
            Self::CurrentLag {
                time_constant: 2e-3,
            },
        ]
    }
}
