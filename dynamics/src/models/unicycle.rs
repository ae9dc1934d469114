use nalgebra::SVector;

use crate::{Dynamics, Scalar};

/// crocoddyl's unicycle: x = [p_x (m), p_y (m), θ (rad)], u = [v (m/s), ω (rad/s)],
/// x⁺ = [p_x + cos θ·v·dt, p_y + sin θ·v·dt, θ + ω·dt] (`ActionModelUnicycle`, explicit Euler).
///
/// ```
/// use sinew_dynamics::{models::Unicycle, Dynamics, SVector};
/// let x1 = Unicycle::default().step(&SVector::from([0.0_f64, 0.0, 0.0]), &SVector::from([1.0, 0.0]));
/// assert!((x1[0] - 0.1).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unicycle {
    /// Time step dt (s). crocoddyl's default is 0.1.
    pub dt: f64,
}

impl Default for Unicycle {
    fn default() -> Self {
        Self { dt: 0.1 }
    }
}

impl Dynamics<3, 2> for Unicycle {
    #[inline]
    fn step<S: Scalar>(&self, x: &SVector<S, 3>, u: &SVector<S, 2>) -> SVector<S, 3> {
        let (sin, cos) = x[2].sin_cos();
        let ds = u[0] * self.dt;
        SVector::from([x[0] + cos * ds, x[1] + sin * ds, x[2] + u[1] * self.dt])
    }
}
