//! The named parameter vector of the screw-cable model: get/set by name with the file's
//! validation, and the parameter-generic equations equal the model's own derivative.

use nalgebra::SVector;
use sinew_actuators::effects::{
    AsymmetricStiffness, Backlash, CoggingTorque, CurrentLag, HardeningSpring, LoadCoulombFriction,
    LoadDependentFriction, PositionDependentFriction, StribeckFriction,
};
use sinew_actuators::{
    Effects, ParameterError, ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT,
};
use sinew_dynamics::num_dual::DualSVec64;
use sinew_dynamics::ContinuousDynamics;

fn every_effect() -> ScrewCableSea {
    ScrewCableSea::paper()
        .with_effects(Effects {
            position_dependent_friction: Some(PositionDependentFriction {
                harmonic: 2,
                sin_amplitude: 0.02,
                cos_amplitude: -0.01,
                screw_ratio: 1.5,
            }),
            stribeck_friction: Some(StribeckFriction {
                stiction_excess: 0.03,
                stribeck_velocity: 4.0,
            }),
            load_coulomb_friction: Some(LoadCoulombFriction { coulomb: 0.2 }),
            load_dependent_friction: Some(LoadDependentFriction { coefficient: 0.05 }),
            cogging_torque: Some(CoggingTorque {
                amplitude: 0.004,
                cycles_per_revolution: 24,
                phase: 0.3,
            }),
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: 60.0,
            }),
            hardening_spring: Some(HardeningSpring {
                cubic_stiffness: 1e5,
            }),
            backlash: Some(Backlash {
                half_width: 2e-4,
                smoothing: 5e-5,
            }),
            current_lag: Some(CurrentLag {
                time_constant: 1e-3,
            }),
        })
        .unwrap()
}

#[test]
fn names_round_trip_and_every_parameter_is_available_with_every_effect() {
    let sea = every_effect();
    assert_eq!(sea.available_parameters().len(), PARAMETER_COUNT);
    for p in ScrewCableParameter::ALL {
        assert_eq!(ScrewCableParameter::from_name(p.name()), Some(p));
        assert_eq!(ScrewCableParameter::ALL[p as usize], p);
        if let Some(effect) = p.effect() {
            assert!(Effects::NAMES.contains(&effect), "{p}");
        }
    }
    assert_eq!(ScrewCableSea::paper().available_parameters().len(), 9);
}

#[test]
fn set_parameter_validates_and_refuses_effects_that_are_off() {
    let mut sea = ScrewCableSea::paper();
    assert_eq!(
        sea.set_parameter(ScrewCableParameter::CubicStiffness, 1.0),
        Err(ParameterError::EffectOff {
            field: "hardening_spring.cubic_stiffness"
        })
    );
    let before = sea;
    let error = sea
        .set_parameter(ScrewCableParameter::MotorInertia, -1.0)
        .unwrap_err();
    assert!(
        matches!(error, ParameterError::Invalid { ref field, .. } if field == "parameters.motor_inertia")
    );
    assert_eq!(sea, before, "a refused value leaves the model unchanged");
    let mut all = every_effect();
    for p in ScrewCableParameter::ALL {
        let value = all.parameter(p).unwrap() * 0.9;
        all.set_parameter(p, value).unwrap();
        assert_eq!(all.parameter(p), Some(value));
    }
}

/// With every effect on, the generic equations evaluated with the model's own values equal
/// `derivative` exactly (4- and 5-state), and seeding one parameter gives the derivative that
/// central differences of `derivative` give.
#[test]
fn parameter_generic_equations_equal_the_model_and_its_differences() {
    let sea = every_effect();
    let values: [f64; PARAMETER_COUNT] =
        std::array::from_fn(|i| sea.parameter(ScrewCableParameter::ALL[i]).unwrap());
    let x4 = SVector::from([1.3, 0.7, 0.004, -0.2]);
    let x5 = SVector::from([1.3, 0.7, 0.004, -0.2, 1.1]);
    let u = SVector::from([1.7]);
    let own4: SVector<f64, 4> = sea.derivative(&x4, &u);
    let own5: SVector<f64, 5> = sea.derivative(&x5, &u);
    assert_eq!(sea.derivative_with_parameters(&values, &x4, &u), own4);
    assert_eq!(sea.derivative_with_parameters5(&values, &x5, &u), own5);

    type D = DualSVec64<1>;
    for p in ScrewCableParameter::ALL {
        let mut seeded: [D; PARAMETER_COUNT] = std::array::from_fn(|i| D::from_re(values[i]));
        seeded[p as usize] = D::from_re(values[p as usize]).derivative(0);
        let ad = sea.derivative_with_parameters5(&seeded, &x5.map(D::from_re), &u.map(D::from_re));
        let h = 1e-6 * values[p as usize].abs().max(1e-3);
        let (mut plus, mut minus) = (sea, sea);
        plus.set_parameter(p, values[p as usize] + h).unwrap();
        minus.set_parameter(p, values[p as usize] - h).unwrap();
        let fd = (ContinuousDynamics::<5, 1>::derivative(&plus, &x5, &u)
            - ContinuousDynamics::<5, 1>::derivative(&minus, &x5, &u))
            / (2.0 * h);
        for i in 0..5 {
            let a = ad[i].eps.unwrap_generic(nalgebra::Const::<1>, nalgebra::U1)[0];
            assert!(
                (a - fd[i]).abs() <= 1e-5 * fd[i].abs().max(1.0),
                "{p}: ẋ[{i}] AD {a} vs differences {}",
                fd[i]
            );
            assert_eq!(ad[i].re, own5[i]);
        }
    }
}
