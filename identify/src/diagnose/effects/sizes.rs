//! The sizes of a model the effects scale their unit amplitudes by and bound their fitted
//! sizes with.

use sinew_actuators::ScrewCableSea;

/// A friction scale for unit amplitudes (N·m): any positive number, the regression is linear.
pub(crate) fn friction_scale(model: &ScrewCableSea) -> f64 {
    model.parameters.coulomb_friction.max(1e-3)
}

/// The motor's torque capacity (N·m): the bound of any friction or ripple on the motor side.
pub(crate) fn motor_capacity(model: &ScrewCableSea) -> f64 {
    let p = &model.parameters;
    p.current_limit * p.efficiency * p.torque_constant
}
