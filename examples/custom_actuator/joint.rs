//! The actuator: everything a user writes. A DC motor behind a harmonic drive whose
//! flexspline is the joint's spring, lifting a link against gravity.

use sinew::prelude::*;

/// x = [θm (rad), ωm (rad/s), q (rad), v (rad/s)], u = [i (A)].
#[derive(Clone, Copy, Debug)]
pub struct HarmonicDriveJoint {
    motor_inertia: f64,    // J_m, kg·m²
    torque_constant: f64,  // K_T, N·m/A
    motor_damping: f64,    // b_m, N·m·s/rad
    pub(super) ratio: f64, // N, –
    flex_stiffness: f64,   // k_j, N·m/rad (flexspline, joint side)
    link_inertia: f64,     // J_L, kg·m²
    link_damping: f64,     // b_L, N·m·s/rad
    gravity_torque: f64,   // m g l, N·m
}

impl ContinuousDynamics<4, 1> for HarmonicDriveJoint {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        self.equations(&self.identified().map(S::from), x, u[0])
    }
}

impl HarmonicDriveJoint {
    /// The equations, for one scalar in the state and in the parameters an identification
    /// fits, p = [J_m, b_m, k_j, J_L, b_L, m g l] (K_T and N are design values).
    pub fn equations<S: Scalar>(&self, p: &[S], x: &SVector<S, 4>, i: S) -> SVector<S, 4> {
        self.equations_with(p, x, i, |_| S::zero())
    }

    /// The same with `extra(δ)` (N·m) added to the flexspline's torque k_j·δ, at its
    /// deflection δ = θm/N − q (rad): where a stiffness that is not linear enters.
    pub fn equations_with<S: Scalar>(
        &self,
        p: &[S],
        x: &SVector<S, 4>,
        i: S,
        extra: impl Fn(S) -> S,
    ) -> SVector<S, 4> {
        let deflection = x[0] * (1.0 / self.ratio) - x[2];
        let flex_torque = deflection * p[2] + extra(deflection);
        let motor = i * self.torque_constant - x[1] * p[1] - flex_torque * (1.0 / self.ratio);
        let link = flex_torque - x[3] * p[4] - x[2].sin() * p[5];
        SVector::from([x[1], motor * p[0].recip(), x[3], link * p[3].recip()])
    }

    /// This joint with p replaced (its K_T and N kept).
    pub fn with_identified(&self, p: [f64; 6]) -> Self {
        let [motor_inertia, motor_damping, flex_stiffness, link_inertia, link_damping, gravity_torque] =
            p;
        Self {
            motor_inertia,
            motor_damping,
            flex_stiffness,
            link_inertia,
            link_damping,
            gravity_torque,
            ..*self
        }
    }

    /// This joint's values of p.
    pub fn identified(&self) -> [f64; 6] {
        let j = self;
        [
            j.motor_inertia,
            j.motor_damping,
            j.flex_stiffness,
            j.link_inertia,
            j.link_damping,
            j.gravity_torque,
        ]
    }
}

impl HarmonicDriveJoint {
    /// The joint of this example.
    pub fn preset() -> Self {
        Self {
            motor_inertia: 3e-5,
            torque_constant: 0.05,
            motor_damping: 1e-4,
            ratio: 100.0,
            flex_stiffness: 2000.0,
            link_inertia: 0.05,
            link_damping: 0.5,
            gravity_torque: 2.0,
        }
    }

    /// The "real" joint the deployment runs on: every identified parameter off, by up to 40 %
    /// (the ratio is a design value and stays).
    pub fn biased(&self) -> Self {
        Self {
            motor_inertia: self.motor_inertia * 1.3,
            torque_constant: self.torque_constant * 0.8,
            motor_damping: self.motor_damping * 1.4,
            ratio: self.ratio,
            flex_stiffness: self.flex_stiffness * 0.7,
            link_inertia: self.link_inertia * 1.4,
            link_damping: self.link_damping * 0.6,
            gravity_torque: self.gravity_torque * 1.3,
        }
    }
}
