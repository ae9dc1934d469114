//! From a policy of the two-mass actuator to an MIT impedance command: the stiff-joint
//! projection of the Riccati gain.
//!
//! The board of a two-mass actuator would apply i = u* + K·(x − x*) with
//! x = [θm, θ̇m, q, q̇] and K = [K₀, K₁, K₂, K₃]. An MIT motor only feeds back its own position
//! p = θm/N and velocity v = θ̇m/N. Writing the joint through the spring deflection,
//! q = θm/N − δ (and q̇ = θ̇m/N − δ̇):
//!
//! ```text
//! i = u* + (K₀ + K₂/N)(θm − θm*) + (K₁ + K₃/N)(θ̇m − θ̇m*) − K₂(δ − δ*) − K₃(δ̇ − δ̇*)
//! ```
//!
//! The projection keeps the first three terms, which the motor can close at its own rate:
//! with the output torque τ = N·K_T·i,
//!
//! ```text
//! kp = −N²K_T(K₀ + K₂/N),  kd = −N²K_T(K₁ + K₃/N),
//! p_des = θm*/N,  v_des = θ̇m*/N,  τ_ff = N·K_T·u*,
//! ```
//!
//! and drops the feedback on the deflection error −K₂(δ − δ*) − K₃(δ̇ − δ̇*): on a series-elastic
//! actuator, the active damping of the spring mode (the gain's answer to the load moving
//! against the motor). On the joint of the model it is exact when the spring is rigid
//! (δ = δ* always). The MPC still sees the deflection through the host's estimate and re-plans
//! from it at every tick, so that loop is closed at the MPC rate instead of the bus rate. The
//! MIT gains cannot be negative: a projected gain that would be (positive feedback) saturates
//! to 0 and is flagged by the encoder.

use nalgebra::{SMatrix, SVector};

use super::Command;

/// The impedance command for feedforward `u_star` (A), planned state `x_star`
/// ([θm, θ̇m, q, q̇]: rad, rad/s) and gain `gain` (A per state unit) of a two-mass actuator
/// whose motor angle is N = `reduction` times the MIT position and whose torque constant is
/// K_T = `torque_constant` (N·m/A). See the module documentation for what it drops.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_can::mit::impedance_command;
///
/// // A stiff joint: a gain on θm alone maps to kp = −N²·K_T·K₀.
/// let gain = SMatrix::<f64, 1, 4>::new(-0.5, 0.0, 0.0, 0.0);
/// let c = impedance_command(0.2, &SVector::from([10.0, 0.0, 0.1, 0.0]), &gain, 100.0, 0.1);
/// assert!((c.kp - 500.0).abs() < 1e-3 && (c.position - 0.1).abs() < 1e-6);
/// assert!((c.torque - 2.0).abs() < 1e-6); // N·K_T·u* = 10 N·m/A · 0.2 A
/// ```
pub fn impedance_command(
    u_star: f64,
    x_star: &SVector<f64, 4>,
    gain: &SMatrix<f64, 1, 4>,
    reduction: f64,
    torque_constant: f64,
) -> Command {
    let n = reduction;
    let output_per_amp = n * torque_constant;
    Command {
        position: (x_star[0] / n) as f32,
        velocity: (x_star[1] / n) as f32,
        kp: (-n * output_per_amp * (gain[0] + gain[2] / n)) as f32,
        kd: (-n * output_per_amp * (gain[1] + gain[3] / n)) as f32,
        torque: (output_per_amp * u_star) as f32,
    }
}
