//! The screw-cable model's continuous parameters read and written by name.

use crate::params::ParameterError;
use crate::screw_cable_parameter::ScrewCableParameter;
use crate::ScrewCableSea;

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
