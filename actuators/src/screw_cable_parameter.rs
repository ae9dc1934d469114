//! The continuous parameters of the screw-cable model by name: the vector that identification
//! fits and the discrepancy workflow extends with effect parameters.

/// One continuous parameter of [`ScrewCableSea`](crate::ScrewCableSea): an eq. (1) coefficient or a parameter of a
/// switched-on effect. Its [`name`](Self::name) is its path in a parameter file (without the
/// `parameters.` prefix for eq. (1), `effect.field` for effects).
///
/// Structural numbers (harmonic and cycle counts, the screw ratio, smoothing widths, the sign
/// sharpness, the current limit) are not in this list: they are design choices, not fitted.
///
/// ```
/// use sinew_actuators::{ScrewCableParameter, ScrewCableSea};
///
/// let mut sea = ScrewCableSea::paper();
/// let k = ScrewCableParameter::from_name("stiffness").unwrap();
/// assert_eq!(sea.parameter(k), Some(588.0));
/// sea.set_parameter(k, 600.0).unwrap();
/// assert_eq!(sea.parameters.stiffness, 600.0);
/// // An effect's parameter exists only while the effect is on.
/// assert_eq!(sea.parameter(ScrewCableParameter::CubicStiffness), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ScrewCableParameter {
    /// J_M (kg·m²).
    MotorInertia,
    /// J_L (kg·m²).
    LoadInertia,
    /// k (N·m/rad).
    Stiffness,
    /// R (–).
    Reduction,
    /// d_M (N·m·s/rad).
    MotorDamping,
    /// d_L (N·m·s/rad).
    LoadDamping,
    /// C_f (N·m).
    CoulombFriction,
    /// K_T (N·m/A).
    TorqueConstant,
    /// μ (–).
    Efficiency,
    /// Position-dependent friction, sine amplitude a (N·m).
    PositionFrictionSin,
    /// Position-dependent friction, cosine amplitude b (N·m).
    PositionFrictionCos,
    /// Stribeck friction F_s − F_c (N·m).
    StictionExcess,
    /// Stribeck velocity v_s (rad/s).
    StribeckVelocity,
    /// Joint-side dry friction F_L (N·m).
    LoadCoulomb,
    /// Load-dependent friction coefficient c₁ (–).
    LoadFrictionCoefficient,
    /// Cogging amplitude A (N·m).
    CoggingAmplitude,
    /// Cogging phase ψ (rad).
    CoggingPhase,
    /// Asymmetric stiffness Δ = k₊ − k₋ (N·m/rad).
    StiffnessDifference,
    /// Hardening spring k₃ (N·m/rad³).
    CubicStiffness,
    /// Backlash half-width β (rad).
    BacklashHalfWidth,
    /// Current-loop time constant τ_c (s).
    CurrentTimeConstant,
}

/// The number of [`ScrewCableParameter`]s.
pub const PARAMETER_COUNT: usize = 21;

impl ScrewCableParameter {
    /// Every parameter, in declaration order (`p as usize` is its index here).
    pub const ALL: [Self; PARAMETER_COUNT] = [
        Self::MotorInertia,
        Self::LoadInertia,
        Self::Stiffness,
        Self::Reduction,
        Self::MotorDamping,
        Self::LoadDamping,
        Self::CoulombFriction,
        Self::TorqueConstant,
        Self::Efficiency,
        Self::PositionFrictionSin,
        Self::PositionFrictionCos,
        Self::StictionExcess,
        Self::StribeckVelocity,
        Self::LoadCoulomb,
        Self::LoadFrictionCoefficient,
        Self::CoggingAmplitude,
        Self::CoggingPhase,
        Self::StiffnessDifference,
        Self::CubicStiffness,
        Self::BacklashHalfWidth,
        Self::CurrentTimeConstant,
    ];

    /// The parameter-file path: `stiffness`, `stribeck_friction.stribeck_velocity`, …
    pub fn name(self) -> &'static str {
        match self {
            Self::MotorInertia => "motor_inertia",
            Self::LoadInertia => "load_inertia",
            Self::Stiffness => "stiffness",
            Self::Reduction => "reduction",
            Self::MotorDamping => "motor_damping",
            Self::LoadDamping => "load_damping",
            Self::CoulombFriction => "coulomb_friction",
            Self::TorqueConstant => "torque_constant",
            Self::Efficiency => "efficiency",
            Self::PositionFrictionSin => "position_dependent_friction.sin_amplitude",
            Self::PositionFrictionCos => "position_dependent_friction.cos_amplitude",
            Self::StictionExcess => "stribeck_friction.stiction_excess",
            Self::StribeckVelocity => "stribeck_friction.stribeck_velocity",
            Self::LoadCoulomb => "load_coulomb_friction.coulomb",
            Self::LoadFrictionCoefficient => "load_dependent_friction.coefficient",
            Self::CoggingAmplitude => "cogging_torque.amplitude",
            Self::CoggingPhase => "cogging_torque.phase",
            Self::StiffnessDifference => "asymmetric_stiffness.stiffness_difference",
            Self::CubicStiffness => "hardening_spring.cubic_stiffness",
            Self::BacklashHalfWidth => "backlash.half_width",
            Self::CurrentTimeConstant => "current_lag.time_constant",
        }
    }

    /// The parameter called `name` (see [`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The SI unit of the parameter.
    pub fn unit(self) -> &'static str {
        match self {
            Self::MotorInertia | Self::LoadInertia => "kg·m²",
            Self::Stiffness | Self::StiffnessDifference => "N·m/rad",
            Self::Reduction | Self::Efficiency | Self::LoadFrictionCoefficient => "–",
            Self::MotorDamping | Self::LoadDamping => "N·m·s/rad",
            Self::CoulombFriction
            | Self::PositionFrictionSin
            | Self::PositionFrictionCos
            | Self::StictionExcess
            | Self::LoadCoulomb
            | Self::CoggingAmplitude => "N·m",
            Self::TorqueConstant => "N·m/A",
            Self::StribeckVelocity => "rad/s",
            Self::CoggingPhase | Self::BacklashHalfWidth => "rad",
            Self::CubicStiffness => "N·m/rad³",
            Self::CurrentTimeConstant => "s",
        }
    }

    /// The effect this parameter belongs to (its [`Effects::NAMES`](crate::Effects::NAMES)
    /// entry), `None` for eq. (1).
    pub fn effect(self) -> Option<&'static str> {
        self.name().split_once('.').map(|(effect, _)| effect)
    }

    /// True when the parameter may be negative or zero (amplitudes of a sin/cos pair, a phase,
    /// a stiffness difference); the others are positive (or non-negative) physical magnitudes.
    pub fn is_signed(self) -> bool {
        matches!(
            self,
            Self::PositionFrictionSin
                | Self::PositionFrictionCos
                | Self::CoggingPhase
                | Self::StiffnessDifference
        )
    }
}

impl std::fmt::Display for ScrewCableParameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
