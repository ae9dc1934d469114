//! One simulation step of the screw-cable model with its parameters in any scalar, under the
//! model's dry-friction law ([`FrictionLaw`]): RK4 on the equations (smooth sign), or
//! stick–slip — RK4 on the equations without dry friction, then the friction impulse that
//! stops each body within the step if its budget allows (docs/friction.md). Fits, the noise
//! floor and the synthetic bench all step through here, so a model is simulated the same way
//! wherever it is judged.

use nalgebra::SVector;
use sinew_actuators::friction::stick_slip_velocity;
use sinew_actuators::{FrictionLaw, ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT};
use sinew_dynamics::Scalar;

/// The model's own parameter values, indexed by `ScrewCableParameter as usize` (0 for the
/// parameters of effects that are off).
pub(crate) fn parameter_values(model: &ScrewCableSea) -> [f64; PARAMETER_COUNT] {
    std::array::from_fn(|i| model.parameter(ScrewCableParameter::ALL[i]).unwrap_or(0.0))
}

/// ẋ of the NX-state form (4, or 5 with `current_lag`) with parameters `values`, with the
/// dry friction (smooth sign) or without it.
#[inline]
fn derivative<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    x: &SVector<S, NX>,
    u: S,
    with_dry_friction: bool,
) -> SVector<S, NX> {
    let u = SVector::from([u]);
    if NX == 5 {
        let x5 = SVector::<S, 5>::from_fn(|i, _| x[i]);
        let d = if with_dry_friction {
            model.derivative_with_parameters5(values, &x5, &u)
        } else {
            model.sliding_derivative_with_parameters5(values, &x5, &u)
        };
        SVector::from_fn(|i, _| d[i])
    } else {
        let x4 = SVector::<S, 4>::from_fn(|i, _| x[i]);
        let d = if with_dry_friction {
            model.derivative_with_parameters(values, &x4, &u)
        } else {
            model.sliding_derivative_with_parameters(values, &x4, &u)
        };
        SVector::from_fn(|i, _| d[i])
    }
}

/// One RK4 step of `h` s.
#[inline]
fn rk4<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    x: &SVector<S, NX>,
    u: S,
    h: f64,
    with_dry_friction: bool,
) -> SVector<S, NX> {
    let half = S::from(0.5 * h);
    let f = |x: &SVector<S, NX>| derivative(model, values, x, u, with_dry_friction);
    let k1 = f(x);
    let k2 = f(&(x + k1 * half));
    let k3 = f(&(x + k2 * half));
    let k4 = f(&(x + k3 * S::from(h)));
    x + (k1 + (k2 + k3) * S::from(2.0) + k4) * S::from(h / 6.0)
}

/// One step of `h` s from `x` under command `u` (A) held over the step, with the model's
/// friction law.
#[inline]
pub(crate) fn step<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    x: &SVector<S, NX>,
    u: S,
    h: f64,
) -> SVector<S, NX> {
    match model.friction {
        FrictionLaw::Smooth => rk4(model, values, x, u, h, true),
        FrictionLaw::StickSlip => {
            let mut next = rk4(model, values, x, u, h, false);
            let (motor, joint) =
                model.dry_friction_with_parameters(values, &[next[0], next[1], next[2], next[3]]);
            let inertia = |p: ScrewCableParameter| values[p as usize];
            let hs = S::from(h);
            for (velocity, angle, budget, parameter) in [
                (1, 0, motor, ScrewCableParameter::MotorInertia),
                (3, 2, joint, ScrewCableParameter::LoadInertia),
            ] {
                if budget.re() <= 0.0 {
                    continue;
                }
                let sliding = next[velocity];
                let stopped = stick_slip_velocity(sliding, hs * budget / inertia(parameter));
                next[velocity] = stopped;
                // A body under dry friction moves by the trapezoid of its velocities: a stuck
                // one (0 before and after) does not creep.
                next[angle] = x[angle] + (x[velocity] + stopped) * S::from(0.5 * h);
            }
            next
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_actuators::{FrictionLaw, ScrewCableSea};

    #[test]
    fn stick_slip_holds_a_motor_whose_drive_is_below_the_friction_budget() {
        let mut model = ScrewCableSea::paper();
        model.friction = FrictionLaw::StickSlip;
        let values = parameter_values(&model);
        let p = model.parameters;
        // 90 % of C_f as motor torque: stiction holds the motor; the smooth sign creeps.
        let current = 0.9 * p.coulomb_friction / (p.efficiency * p.torque_constant);
        let mut x = SVector::<f64, 4>::zeros();
        for _ in 0..2000 {
            x = step(&model, &values, &x, current, 5e-4);
        }
        assert_eq!((x[0], x[1]), (0.0, 0.0));
        model.friction = FrictionLaw::Smooth;
        let mut y = SVector::<f64, 4>::zeros();
        for _ in 0..2000 {
            y = step(&model, &values, &y, current, 5e-4);
        }
        assert!(y[0].abs() > 0.1, "the smooth sign creeps: {}", y[0]);
    }

    #[test]
    fn stick_slip_decelerates_a_sliding_motor_by_the_coulomb_level() {
        let mut model = ScrewCableSea::paper();
        model.friction = FrictionLaw::StickSlip;
        let values = parameter_values(&model);
        let p = model.parameters;
        let h = 1e-5;
        // Moving together (no deflection) at 50 rad/s: one step loses (C_f + d_M ω)·h/J_M
        // (to first order in h; the spring stays relaxed).
        let w = 50.0;
        let x = SVector::from([0.0, w, 0.0, w / p.reduction]);
        let next = step(&model, &values, &x, 0.0, h);
        let expected = w - h * (p.coulomb_friction + p.motor_damping * w) / p.motor_inertia;
        assert!(
            (next[1] - expected).abs() < 1e-3 * (w - expected),
            "{} vs {expected}",
            next[1]
        );
    }
}
