//! The `servo-pendulum` model: a position-controlled geared servo (Dynamixel XL330 class)
//! driving a pendulum, with stick–slip dry friction, and its effect library.
//!
//! Equations (SI units; q = 0 hanging down), for one step of length Δt with the goal and the
//! drive-enable flag held (a logged interval, or, with a longest sub-step set, each of the
//! equal sub-steps it is cut into):
//!
//! - duty d = clip(g·kp·(goal − q), −1, 1), g = (4096/2π)/(256·885) per rad (encoder counts
//!   per rad over the firmware's gain scaling and its PWM limit);
//! - winding current i = (d·v_in − k_t·q̇)/(R + d²·R_s) (R_s = 0 without voltage sag), motor
//!   torque τ_m = k_t·i at the output (0 while `torque_enable` = 0), clipped by the torque
//!   saturation effect if present;
//! - gravity τ_g = −m·9.80665·l·sin(q + offset), inertia J = m·l² + armature;
//! - **stick–slip friction**: the torque that would stop the joint within the step,
//!   τ_stop = J·q̇/Δt + τ_m + τ_g, clipped to the friction budget
//!   F = f_c + (effects' budgets): τ_f = −clip(τ_stop, −F, F);
//! - semi-implicit update: q̇⁺ = (q̇ + Δt·(τ_m + τ_g + τ_f)/J) / (1 + Δt·f_v/J),
//!   q⁺ = q + Δt·q̇⁺ (viscous friction f_v implicit).
//!
//! The law is differentiated piecewise (in the stick branch the friction follows τ_stop, in
//! the slip branch the budget), which is exact away from the switching instants.

pub mod diagnose;
mod params_file;
mod pendulum;

pub use params_file::{ServoParams, ServoParamsError};
pub use pendulum::{
    FrictionLaw, ServoPendulum, DUTY_PER_RAD, FRICTION_LAW, GRAVITY, NOMINAL_PARAMETERS,
    SERVO_PENDULUM,
};
