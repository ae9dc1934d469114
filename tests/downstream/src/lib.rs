//! A geared DC servo driven by a voltage, written as a user of Sinew writes a model: one
//! `ContinuousDynamics` impl, generic over the scalar, plus a cost of their own.

use sinew::prelude::*;

/// A DC motor (armature R, L; torque and back-EMF constant K) behind an N:1 gearbox, lifting a
/// link against gravity. x = [q (rad, output shaft), v (rad/s), i (A)], u = [V (V)].
///
/// L·di/dt = V − R·i − K·N·v,  J·dv/dt = N·K·i − b·v − m·g·l·sin q, with J the inertia at the
/// output (load + N²·rotor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearedServo {
    /// Armature resistance R (Ω).
    pub resistance: f64,
    /// Armature inductance L (H).
    pub inductance: f64,
    /// Torque constant K (N·m/A), equal to the back-EMF constant (V·s/rad).
    pub motor_constant: f64,
    /// Gear ratio N (–).
    pub ratio: f64,
    /// Inertia at the output shaft J (kg·m²).
    pub inertia: f64,
    /// Viscous friction at the output b (N·m·s/rad).
    pub damping: f64,
    /// Gravity torque amplitude m·g·l (N·m).
    pub gravity_torque: f64,
}

impl GearedServo {
    /// A small servo: 2 Ω, 4 mH (2 ms electrical time constant), 0.02 N·m/A, 50:1,
    /// 7·10⁻³ kg·m², 0.01 N·m·s/rad, 0.3 N·m of gravity.
    pub fn nominal() -> Self {
        Self {
            resistance: 2.0,
            inductance: 4e-3,
            motor_constant: 0.02,
            ratio: 50.0,
            inertia: 7e-3,
            damping: 0.01,
            gravity_torque: 0.3,
        }
    }

    /// The voltage that holds the link at rest at angle q (V): the current whose torque
    /// balances gravity, i = m·g·l·sin q / (N·K), through the resistance.
    pub fn holding_voltage(&self, q: f64) -> f64 {
        self.resistance * self.gravity_torque * q.sin() / (self.ratio * self.motor_constant)
    }
}

impl ContinuousDynamics<3, 1> for GearedServo {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 3>, u: &SVector<S, 1>) -> SVector<S, 3> {
        let (q, v, i) = (x[0], x[1], x[2]);
        let back_emf = v * (self.motor_constant * self.ratio);
        let motor_torque = i * (self.motor_constant * self.ratio);
        SVector::from([
            v,
            (motor_torque - v * self.damping - q.sin() * self.gravity_torque)
                * (1.0 / self.inertia),
            (u[0] - i * self.resistance - back_emf) * (1.0 / self.inductance),
        ])
    }
}

/// The user's own cost: the output angle follows a ramp q_ref(k) = min(rate·k·dt, target),
/// with weights on the angle error, the velocity at the end and the voltage. It reads the
/// absolute knot k it is evaluated at, so a receding horizon moves along the ramp by itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampTracking {
    /// Ramp slope (rad per knot).
    pub rate_per_knot: f64,
    /// Final angle (rad).
    pub target: f64,
    /// Weight on (q − q_ref)² (per rad²).
    pub angle_weight: f64,
    /// Weight on V² (per V²).
    pub voltage_weight: f64,
}

impl RampTracking {
    /// The reference angle at absolute knot k (rad).
    pub fn reference(&self, k: usize) -> f64 {
        (self.rate_per_knot * k as f64).min(self.target)
    }
}

impl Cost<3, 1> for RampTracking {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, 3>, u: &SVector<S, 1>) -> S {
        let e = x[0] - self.reference(k);
        e * e * self.angle_weight + u[0] * u[0] * self.voltage_weight
    }

    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, 3>) -> S {
        let e = x[0] - self.reference(k);
        (e * e * self.angle_weight + x[1] * x[1]) * 10.0
    }
}
