//! One simulation step of the screw-cable model with its parameters in any scalar, under the
//! model's dry-friction law ([`FrictionLaw`]): RK4 on the equations (smooth sign), or
//! stick–slip — RK4 with the dry friction of each sliding body as a torque of its budget
//! against its motion, and a body at rest or stopping within the step held by stiction if the
//! budget allows (docs/friction.md). Fits, the noise floor and the synthetic bench all step
//! through here, so a model is simulated the same way wherever it is judged.

use nalgebra::SVector;
use sinew_actuators::friction::stick_slip_over_step;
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

/// One RK4 step of `h` s on the equations (smooth sign).
#[inline]
fn rk4<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    x: &SVector<S, NX>,
    u: S,
    h: f64,
) -> SVector<S, NX> {
    let half = S::from(0.5 * h);
    let f = |x: &SVector<S, NX>| derivative(model, values, x, u, true);
    let k1 = f(x);
    let k2 = f(&(x + k1 * half));
    let k3 = f(&(x + k2 * half));
    let k4 = f(&(x + k3 * S::from(h)));
    x + (k1 + (k2 + k3) * S::from(2.0) + k4) * S::from(h / 6.0)
}

/// One RK4 step of `h` s without the smooth sign, each body whose `directions` entry is ±1
/// (the sign of its velocity at the start) decelerated at every stage by its dry-friction
/// budget B/J against that direction: a body that slides through the whole step gets the
/// friction inside the step, where the viscous and spring terms see the velocity it lowers.
/// Returns the state and each body's (motor, joint) RK4 mean of h·B/J (rad/s), the most the
/// friction can change its velocity over the step.
#[inline]
fn rk4_sliding<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    x: &SVector<S, NX>,
    u: S,
    h: f64,
    directions: [f64; 2],
) -> (SVector<S, NX>, [S; 2]) {
    let motor_inverse = values[ScrewCableParameter::MotorInertia as usize].recip();
    let joint_inverse = values[ScrewCableParameter::LoadInertia as usize].recip();
    let f = |x: &SVector<S, NX>| {
        let mut d = derivative(model, values, x, u, false);
        let (motor, joint) = model.dry_friction_with_parameters(values, &[x[0], x[1], x[2], x[3]]);
        let rates = [motor * motor_inverse, joint * joint_inverse];
        d[1] -= rates[0] * S::from(directions[0]);
        d[3] -= rates[1] * S::from(directions[1]);
        (d, rates)
    };
    let half = S::from(0.5 * h);
    let (k1, r1) = f(x);
    let (k2, r2) = f(&(x + k1 * half));
    let (k3, r3) = f(&(x + k2 * half));
    let (k4, r4) = f(&(x + k3 * S::from(h)));
    let two = S::from(2.0);
    let sixth = S::from(h / 6.0);
    let decrements = std::array::from_fn(|i| (r1[i] + (r2[i] + r3[i]) * two + r4[i]) * sixth);
    (x + (k1 + (k2 + k3) * two + k4) * sixth, decrements)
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
        FrictionLaw::Smooth => rk4(model, values, x, u, h),
        FrictionLaw::StickSlip => {
            let direction = |v: S| {
                let v = v.re();
                if v == 0.0 {
                    0.0
                } else {
                    v.signum()
                }
            };
            let directions = [direction(x[1]), direction(x[3])];
            let (mut next, decrements) = rk4_sliding(model, values, x, u, h, directions);
            let hs = S::from(h);
            for (body, (velocity, angle)) in [(1, 0), (3, 2)].into_iter().enumerate() {
                let (decrement, moving) = (decrements[body], directions[body]);
                if decrement.re() <= 0.0 || next[velocity].re() * moving > 0.0 {
                    // No dry friction, or slid through the step: the RK4 state stands.
                    continue;
                }
                // At rest, or stopped within the step: the velocity the drive alone would
                // have given, then stiction or a slide off the other way.
                let driven = next[velocity] + decrement * S::from(moving);
                let (end, mean) = stick_slip_over_step(x[velocity], driven, decrement);
                next[velocity] = end;
                // It moves by its mean velocity over the step: a stuck body (0 before and
                // after) does not creep.
                next[angle] = x[angle] + mean * hs;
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
        // Moving together (no deflection) at 50 rad/s, the spring relaxed over one step:
        // J_M ω̇ = −C_f − d_M ω, so ω(h) = (ω₀ + C_f/d_M)·exp(−d_M h/J_M) − C_f/d_M.
        let w = 50.0;
        let x = SVector::from([0.0, w, 0.0, w / p.reduction]);
        let next = step(&model, &values, &x, 0.0, h);
        let terminal = p.coulomb_friction / p.motor_damping;
        let expected = (w + terminal) * (-p.motor_damping * h / p.motor_inertia).exp() - terminal;
        assert!(
            (next[1] - expected).abs() < 1e-3 * (w - expected),
            "{} vs {expected}",
            next[1]
        );
    }
}
