//! The continuous parameters of the screw-cable model by name: the vector that identification
//! fits and the discrepancy workflow extends with effect parameters.

use crate::params::ParameterError;
use crate::ScrewCableSea;

/// One continuous parameter of [`ScrewCableSea`]: an eq. (1) coefficient or a parameter of a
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

impl ScrewCableSea {
    /// The value of `parameter` (its unit: [`ScrewCableParameter::unit`]), `None` when it
    /// belongs to an effect that is off.
    pub fn parameter(&self, parameter: ScrewCableParameter) -> Option<f64> {
        use ScrewCableParameter as P;
        let p = &self.parameters;
        let e = &self.effects;
        match parameter {
            P::MotorInertia => Some(p.motor_inertia),
            P::LoadInertia => Some(p.load_inertia),
            P::Stiffness => Some(p.stiffness),
            P::Reduction => Some(p.reduction),
            P::MotorDamping => Some(p.motor_damping),
            P::LoadDamping => Some(p.load_damping),
            P::CoulombFriction => Some(p.coulomb_friction),
            P::TorqueConstant => Some(p.torque_constant),
            P::Efficiency => Some(p.efficiency),
            P::PositionFrictionSin => e.position_dependent_friction.map(|f| f.sin_amplitude),
            P::PositionFrictionCos => e.position_dependent_friction.map(|f| f.cos_amplitude),
            P::StictionExcess => e.stribeck_friction.map(|f| f.stiction_excess),
            P::StribeckVelocity => e.stribeck_friction.map(|f| f.stribeck_velocity),
            P::LoadCoulomb => e.load_coulomb_friction.map(|f| f.coulomb),
            P::LoadFrictionCoefficient => e.load_dependent_friction.map(|f| f.coefficient),
            P::CoggingAmplitude => e.cogging_torque.map(|c| c.amplitude),
            P::CoggingPhase => e.cogging_torque.map(|c| c.phase),
            P::StiffnessDifference => e.asymmetric_stiffness.map(|a| a.stiffness_difference),
            P::CubicStiffness => e.hardening_spring.map(|h| h.cubic_stiffness),
            P::BacklashHalfWidth => e.backlash.map(|b| b.half_width),
            P::CurrentTimeConstant => e.current_lag.map(|l| l.time_constant),
        }
    }

    /// The parameters this model has: eq. (1) and those of the switched-on effects, in
    /// [`ScrewCableParameter::ALL`] order.
    pub fn available_parameters(&self) -> Vec<ScrewCableParameter> {
        ScrewCableParameter::ALL
            .into_iter()
            .filter(|&p| self.parameter(p).is_some())
            .collect()
    }

    /// Sets `parameter` to `value` and re-validates the model; an effect that is off, or a
    /// value out of range, is an error naming the field (the model is then unchanged).
    pub fn set_parameter(
        &mut self,
        parameter: ScrewCableParameter,
        value: f64,
    ) -> Result<(), ParameterError> {
        use ScrewCableParameter as P;
        let mut next = *self;
        let p = &mut next.parameters;
        let e = &mut next.effects;
        let slot: Option<&mut f64> = match parameter {
            P::MotorInertia => Some(&mut p.motor_inertia),
            P::LoadInertia => Some(&mut p.load_inertia),
            P::Stiffness => Some(&mut p.stiffness),
            P::Reduction => Some(&mut p.reduction),
            P::MotorDamping => Some(&mut p.motor_damping),
            P::LoadDamping => Some(&mut p.load_damping),
            P::CoulombFriction => Some(&mut p.coulomb_friction),
            P::TorqueConstant => Some(&mut p.torque_constant),
            P::Efficiency => Some(&mut p.efficiency),
            P::PositionFrictionSin => e
                .position_dependent_friction
                .as_mut()
                .map(|f| &mut f.sin_amplitude),
            P::PositionFrictionCos => e
                .position_dependent_friction
                .as_mut()
                .map(|f| &mut f.cos_amplitude),
            P::StictionExcess => e.stribeck_friction.as_mut().map(|f| &mut f.stiction_excess),
            P::StribeckVelocity => e
                .stribeck_friction
                .as_mut()
                .map(|f| &mut f.stribeck_velocity),
            P::LoadCoulomb => e.load_coulomb_friction.as_mut().map(|f| &mut f.coulomb),
            P::LoadFrictionCoefficient => e
                .load_dependent_friction
                .as_mut()
                .map(|f| &mut f.coefficient),
            P::CoggingAmplitude => e.cogging_torque.as_mut().map(|c| &mut c.amplitude),
            P::CoggingPhase => e.cogging_torque.as_mut().map(|c| &mut c.phase),
            P::StiffnessDifference => e
                .asymmetric_stiffness
                .as_mut()
                .map(|a| &mut a.stiffness_difference),
            P::CubicStiffness => e.hardening_spring.as_mut().map(|h| &mut h.cubic_stiffness),
            P::BacklashHalfWidth => e.backlash.as_mut().map(|b| &mut b.half_width),
            P::CurrentTimeConstant => e.current_lag.as_mut().map(|l| &mut l.time_constant),
        };
        match slot {
            Some(slot) => *slot = value,
            None => {
                return Err(ParameterError::EffectOff {
                    field: parameter.name(),
                })
            }
        }
        next.parameters.validate()?;
        next.effects.validate(next.parameters.stiffness)?;
        *self = next;
        Ok(())
    }
}
