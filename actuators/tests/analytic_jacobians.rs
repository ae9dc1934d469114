//! The analytic continuous Jacobians of the SEA models (what `Discretized::linearize` chains for
//! the MPC) equal forward-mode AD of the same models' `derivative` over the whole operating range,
//! saturated friction included; with an effect on, the screw-cable model declines (AD is used).

use proptest::prelude::*;
use sinew_actuators::effects::{CoggingTorque, CurrentLag, Effects};
use sinew_actuators::{ScrewCableSea, StiffSea};
use sinew_dynamics::{check, SVector};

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
