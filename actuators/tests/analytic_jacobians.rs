//! The analytic continuous Jacobians of the SEA models (what `Discretized::linearize` chains for
//! the MPC) equal forward-mode AD of the same models' `derivative` over the whole operating range,
//! saturated friction included; with an effect on, the screw-cable model declines (AD is used).
//! The MPC's discrete step and its tangents equal those of the plain model.

use proptest::prelude::*;
use sinew_actuators::effects::{CoggingTorque, CurrentLag, Effects};
use sinew_actuators::{McKibbenPair, ScrewCableSea, StiffSea};
use sinew_dynamics::{
    check, ContinuousDynamics, Discretized, Dynamics, Linearization, SVector, Scalar,
    SemiImplicitEuler,
};

proptest! {
    #[test]
    fn screw_cable_and_stiff_sea_jacobians_match_ad(
        motor_angle in -200.0f64..200.0,
        motor_velocity in -300.0f64..300.0,
        joint_angle in -2.0f64..2.0,
        joint_velocity in -3.0f64..3.0,
        current in -10.0f64..10.0,
        external_torque in -30.0f64..30.0,
    ) {
        let x = SVector::from([motor_angle, motor_velocity, joint_angle, joint_velocity]);
        let u = SVector::from([current]);
        for mut sea in [ScrewCableSea::paper(), ScrewCableSea::romeo_code()] {
            sea.external_torque = external_torque;
            let error = check::continuous_jacobian_error(&sea, &x, &u);
            prop_assert!(error.is_some_and(|e| e < 1e-12), "screw-cable: {:?}", error);
        }
        let mut stiff = StiffSea::preset();
        stiff.external_torque = external_torque;
        let error = check::continuous_jacobian_error(&stiff, &x, &u);
        prop_assert!(error.is_some_and(|e| e < 1e-12), "stiff SEA: {:?}", error);
    }
}

#[test]
fn near_zero_motor_velocity_where_the_smooth_friction_is_steepest() {
    for i in -400..=400 {
        let x = SVector::from([0.3, i as f64 * 0.01, 0.002, 0.0]);
        let u = SVector::from([1.0]);
        let error = check::continuous_jacobian_error(&ScrewCableSea::paper(), &x, &u).unwrap();
        assert!(error < 1e-12, "θ̇m = {}: {error:e}", x[1]);
        let error = check::continuous_jacobian_error(&StiffSea::preset(), &x, &u).unwrap();
        assert!(error < 1e-12, "θ̇m = {}: {error:e}", x[1]);
    }
}

#[test]
fn an_effect_hands_the_jacobian_to_ad_but_the_current_lag_does_not() {
    let (x, u) = (SVector::from([0.3, 1.0, 0.002, 0.0]), SVector::from([1.0]));
    let cogging = ScrewCableSea::paper()
        .with_effects(Effects {
            cogging_torque: Some(CoggingTorque {
                amplitude: 0.01,
                cycles_per_revolution: 24,
                phase: 0.0,
            }),
            ..Effects::default()
        })
        .unwrap();
    assert_eq!(check::continuous_jacobian_error(&cogging, &x, &u), None);
    // The 4-state form has no current state: the lag does not change its dynamics.
    let lag = ScrewCableSea::paper()
        .with_effects(Effects {
            current_lag: Some(CurrentLag {
                time_constant: 1e-3,
            }),
            ..Effects::default()
        })
        .unwrap();
    assert!(check::continuous_jacobian_error(&lag, &x, &u).unwrap() < 1e-12);
}

proptest! {
    #[test]
    fn mckibben_jacobian_matches_ad_including_beyond_the_maximal_contraction(
        // 0 … 3.8 rad is the pair's range; a little beyond on both sides, where one muscle is
        // slack (force clamped) or stretched past its rest length.
        angle in -0.3f64..4.2,
        velocity in -5.0f64..5.0,
        p1 in 0.0f64..0.4e6,
        p2 in 0.0f64..0.4e6,
        u1 in 0.0f64..0.4e6,
        u2 in 0.0f64..0.4e6,
        external_torque in -5.0f64..5.0,
    ) {
        let mut pair = McKibbenPair::preset();
        pair.external_torque = external_torque;
        let x = SVector::from([angle, velocity, p1, p2]);
        let u = SVector::from([u1, u2]);
        let error = check::continuous_jacobian_error(&pair, &x, &u);
        prop_assert!(error.is_some_and(|e| e < 1e-10), "{:?} at {:?}", error, x);
    }
}

/// A model seen through `derivative` and `is_velocity` only: no analytic Jacobian (AD through
/// the step) and no position-rate shortcut.
struct Plain<M>(M);

impl<M: ContinuousDynamics<4, 1>> ContinuousDynamics<4, 1> for Plain<M> {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        self.0.derivative(x, u)
    }
    fn is_velocity(&self, index: usize) -> bool {
        self.0.is_velocity(index)
    }
}

/// The MPC's discretisation (semi-implicit Euler, 4 sub-steps of 0.25 ms): with the shortcuts
/// (position rates, analytic Jacobians chained as tangents through the stages) the step is bit
/// for bit that of the plain model, and f_x, f_u equal AD through the plain step and central
/// differences.
#[test]
fn the_mpc_step_and_its_tangents_equal_the_plain_model_through_ad_and_finite_differences() {
    let sea = ScrewCableSea::paper();
    let stiff = StiffSea::preset();
    for i in -40..=40 {
        let x = SVector::from([
            48.0 + 0.3 * i as f64,
            0.05 * i as f64,
            0.5,
            -0.01 * i as f64,
        ]);
        let u = SVector::from([0.1 * i as f64]);
        compare(sea, &x, &u);
        compare(stiff, &x, &u);
    }
}

fn compare<M: ContinuousDynamics<4, 1> + Copy>(model: M, x: &SVector<f64, 4>, u: &SVector<f64, 1>) {
    let fast = Discretized::new(model, SemiImplicitEuler, 1e-3).with_substeps(4);
    let plain = Discretized::new(Plain(model), SemiImplicitEuler, 1e-3).with_substeps(4);
    assert_eq!(fast.step(x, u), plain.step(x, u));
    let (mut tangents, mut ad) = (Linearization::default(), Linearization::default());
    fast.linearize(x, u, &mut tangents);
    plain.linearize(x, u, &mut ad);
    assert_eq!(tangents.f, fast.step(x, u));
    let fd = check::finite_difference_linearization(&plain, x, u, 1e-6);
    for (truth, tol) in [(&ad, 1e-12), (&fd, 1e-5)] {
        let error = check::max_relative_error(tangents.f_x.as_slice(), truth.f_x.as_slice()).max(
            check::max_relative_error(tangents.f_u.as_slice(), truth.f_u.as_slice()),
        );
        assert!(error < tol, "{error:e} at {x:?}, {u:?}");
    }
}
