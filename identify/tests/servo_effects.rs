//! The servo-pendulum's friction effects against the statics of one step: from rest (or a
//! known speed) the stick–slip law either holds the joint (|τ_m + τ_g| within the friction
//! budget) or lets it accelerate by (τ_m + τ_g ∓ F)·Δt/J, with F written out here by hand;
//! and the sub-stepped integration against the same steps taken one by one.

use nalgebra::SVector;
use sinew_identify::effects::EffectKind;
use sinew_identify::model::Parametric;
use sinew_identify::servo::{ServoPendulum, DUTY_PER_RAD, GRAVITY};

const KP: f64 = 800.0;
const VIN: f64 = 7.4;
const MASS: f64 = 0.49;
const LENGTH: f64 = 0.1;
const DT: f64 = 0.005;
const KT: f64 = 0.4;
const R: f64 = 4.0;
const ARMATURE: f64 = 0.002;
const COULOMB: f64 = 0.01;
const J: f64 = ARMATURE + MASS * LENGTH * LENGTH;

/// kt, R, armature, offset, Coulomb, viscous (0: the step below is then explicit).
const NOMINAL: [f64; 6] = [KT, R, ARMATURE, 0.0, COULOMB, 0.0];

/// One step from (q, dq) with the duty `duty` (|duty| ≤ 1), returning the new velocity.
fn step(effects: Vec<EffectKind>, extra: &[f64], q: f64, dq: f64, duty: f64) -> f64 {
    let model = ServoPendulum::new(effects);
    let mut theta = NOMINAL.to_vec();
    theta.extend_from_slice(extra);
    let goal = q + duty / (DUTY_PER_RAD * KP);
    let x = model.step(
        &theta,
        &[KP, VIN, MASS, LENGTH],
        &SVector::from([q, dq]),
        &[goal, 1.0],
        DT,
    );
    x[1]
}

fn motor_torque(duty: f64, dq: f64) -> f64 {
    KT * (duty * VIN - KT * dq) / R
}

fn gravity(q: f64) -> f64 {
    -MASS * GRAVITY * LENGTH * q.sin()
}

/// The velocity after one step of the stick–slip law with budget `budget`.
fn expected(q: f64, dq: f64, duty: f64, budget: f64) -> f64 {
    let drive = motor_torque(duty, dq) + gravity(q);
    let stop = J * dq / DT + drive;
    if stop.abs() <= budget {
        0.0
    } else {
        dq + DT * (drive - budget * stop.signum()) / J
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

#[test]
fn quadratic_load_friction_grows_with_the_square_of_the_motor_torque() {
    let mu2 = 0.6;
    for (q, duty) in [(0.5, 1.0), (1.2, 1.0), (0.3, 0.4), (0.9, 0.7)] {
        let tau = motor_torque(duty, 0.0);
        let budget = COULOMB + mu2 * tau * tau;
        let v = step(
            vec![EffectKind::QuadraticLoadFriction],
            &[mu2],
            q,
            0.0,
            duty,
        );
        assert!(
            close(v, expected(q, 0.0, duty, budget)),
            "q {q} duty {duty}: {v}"
        );
    }
    // Full PWM at 0.5 rad slips (0.74 − 0.23 > 0.01 + 0.6·0.74²), at 1.2 rad it holds.
    assert!(
        step(
            vec![EffectKind::QuadraticLoadFriction],
            &[mu2],
            0.5,
            0.0,
            1.0
        ) > 0.0
    );
    assert!(
        step(
            vec![EffectKind::QuadraticLoadFriction],
            &[mu2],
            1.2,
            0.0,
            1.0
        )
        .abs()
            < 1e-12
    );
}

#[test]
fn directional_friction_takes_its_share_of_the_torque_that_drives() {
    let (mu_m, mu_l) = (0.5, 0.2);
    let effects = || vec![EffectKind::DirectionalLoadFriction];
    // The motor lifts the arm: the budget is a share of the motor torque.
    let (q, duty) = (0.5, 1.0);
    let budget = COULOMB + mu_m * motor_torque(duty, 0.0);
    let v = step(effects(), &[mu_m, mu_l], q, 0.0, duty);
    assert!(v > 0.0 && close(v, expected(q, 0.0, duty, budget)), "{v}");
    // Gravity pulls the arm back against a weak motor: a share of the load's torque.
    let (q, duty) = (1.0, 0.1);
    let budget = COULOMB + mu_l * gravity(q).abs();
    let v = step(effects(), &[mu_m, mu_l], q, 0.0, duty);
    assert!(v < 0.0 && close(v, expected(q, 0.0, duty, budget)), "{v}");
    // The same, falling at 1 rad/s (back-EMF brakes, the load still drives).
    let budget = COULOMB + mu_l * gravity(q).abs();
    let v = step(effects(), &[mu_m, mu_l], q, -1.0, duty);
    assert!(close(v, expected(q, -1.0, duty, budget)), "{v}");
}

#[test]
fn load_stiction_holds_at_rest_and_fades_in_motion() {
    let (mu_s, v_s) = (0.6, 0.05);
    let effects = || vec![EffectKind::LoadStiction];
    let (q, duty) = (0.5, 1.0);
    let at_rest = COULOMB + mu_s * motor_torque(duty, 0.0);
    let v = step(effects(), &[mu_s, v_s], q, 0.0, duty);
    assert!(close(v, expected(q, 0.0, duty, at_rest)), "{v}");
    // At 2 rad/s, 40 v_s, only the Coulomb friction is left.
    let v = step(effects(), &[mu_s, v_s], q, 2.0, duty);
    assert!(close(v, expected(q, 2.0, duty, COULOMB)), "{v}");
    // Plausibility: a vanishing share, a velocity on its bound.
    assert!(EffectKind::LoadStiction.plausible(&[1e-5, 0.5]).is_err());
    assert!(EffectKind::LoadStiction.plausible(&[0.1, 5.0]).is_err());
    assert!(EffectKind::LoadStiction.plausible(&[0.1, 0.5]).is_ok());
}

#[test]
fn sub_steps_are_equal_steps_of_the_same_law_inside_the_interval() {
    use std::time::Duration;
    let plain = ServoPendulum::new(vec![EffectKind::QuadraticLoadFriction]);
    let fine = plain.with_max_substep(Some(Duration::from_millis(1)));
    let mut theta = NOMINAL.to_vec();
    theta[5] = 0.01;
    theta.push(0.6);
    let constants = [KP, VIN, MASS, LENGTH];
    // Moving against gravity, the goal ahead: the duty changes from one sub-step to the next.
    let (x0, u) = (SVector::from([0.4, 1.5]), [0.7, 1.0]);
    // 4.5 ms in at most 1 ms: five sub-steps of 0.9 ms.
    let mut by_hand = x0;
    for _ in 0..5 {
        by_hand = plain.step(&theta, &constants, &by_hand, &u, 0.0009);
    }
    let sub = fine.step(&theta, &constants, &x0, &u, 0.0045);
    assert!(
        close(sub[0], by_hand[0]) && close(sub[1], by_hand[1]),
        "{sub:?} vs {by_hand:?}"
    );
    // It is not one step of 4.5 ms.
    let coarse = plain.step(&theta, &constants, &x0, &u, 0.0045);
    assert!((coarse[1] - sub[1]).abs() > 1e-4, "{coarse:?} vs {sub:?}");
    // An interval within the sub-step is one step.
    let one = fine.step(&theta, &constants, &x0, &u, 0.0008);
    assert_eq!(one, plain.step(&theta, &constants, &x0, &u, 0.0008));
}
