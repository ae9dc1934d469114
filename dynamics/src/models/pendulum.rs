use nalgebra::SVector;

use crate::{ContinuousDynamics, Scalar};

/// A point-mass pendulum on a massless rod with viscous joint damping, driven by a joint torque.
///
/// x = [θ (rad, 0 = hanging down), ω (rad/s)], u = [τ (N·m)],
/// m l² ω̇ = τ − b ω − m g l sin θ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendulum {
    /// Bob mass m (kg).
    pub mass: f64,
    /// Rod length l (m).
    pub length: f64,
    /// Viscous damping b (N·m·s/rad).
    pub damping: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
}

impl Default for Pendulum {
    /// 1 kg, 1 m, 0.1 N·m·s/rad, 9.81 m/s².
    fn default() -> Self {
        Self {
            mass: 1.0,
            length: 1.0,
            damping: 0.1,
            gravity: 9.81,
        }
    }
}

impl ContinuousDynamics<2, 1> for Pendulum {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        let inertia = self.mass * self.length * self.length;
        let gravity_torque = x[0].sin() * (self.mass * self.gravity * self.length);
        let accel = (u[0] - x[1] * self.damping - gravity_torque) * (1.0 / inertia);
        SVector::from([x[1], accel])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }
}
