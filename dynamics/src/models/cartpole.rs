use nalgebra::SVector;

use crate::{ContinuousDynamics, Scalar};

/// The cart-pole: a point mass on a massless pole, hinged on a cart pushed along a rail.
///
/// x = [p (m), θ (rad, 0 = pole hanging down), ṗ (m/s), θ̇ (rad/s)], u = [F (N)]
/// (Tedrake, *Underactuated Robotics*, §3.2):
///
/// p̈ = [F + m_p sin θ (l θ̇² + g cos θ)] / (m_c + m_p sin²θ)
/// θ̈ = [−F cos θ − m_p l θ̇² cos θ sin θ − (m_c + m_p) g sin θ] / [l (m_c + m_p sin²θ)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPole {
    /// Cart mass m_c (kg).
    pub cart_mass: f64,
    /// Pole tip mass m_p (kg).
    pub pole_mass: f64,
    /// Pole length l (m).
    pub pole_length: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
}

impl Default for CartPole {
    /// 1 kg cart, 0.1 kg pole mass, 0.5 m pole, 9.81 m/s².
    fn default() -> Self {
        Self {
            cart_mass: 1.0,
            pole_mass: 0.1,
            pole_length: 0.5,
            gravity: 9.81,
        }
    }
}

impl ContinuousDynamics<4, 1> for CartPole {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let (mc, mp, l, g) = (
            self.cart_mass,
            self.pole_mass,
            self.pole_length,
            self.gravity,
        );
        let (sin, cos) = x[1].sin_cos();
        let theta_dot = x[3];
        let force = u[0];
        let denom = sin * sin * mp + mc;
        let p_acc = (force + sin * (theta_dot * theta_dot * l + cos * g) * mp) / denom;
        let theta_acc =
            (-force * cos - theta_dot * theta_dot * cos * sin * (mp * l) - sin * ((mc + mp) * g))
                / (denom * l);
        SVector::from([x[2], theta_dot, p_acc, theta_acc])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index >= 2
    }
}
