//! The fit with effects switched on: the effect's parameters are fitted with the nominal ones
//! (the discrepancy workflow refits exactly so).

use sinew_actuators::effects::{HardeningSpring, LoadCoulombFriction};
use sinew_actuators::{Effects, ScrewCableParameter, ScrewCableSea};
use sinew_identify::{default_free_parameters, fit, simulate_bench, BenchConfig, FitOptions};

#[test]
fn effect_parameters_are_recovered_with_the_nominal_ones() {
    let truth = ScrewCableSea::paper()
        .with_effects(Effects {
            load_coulomb_friction: Some(LoadCoulombFriction { coulomb: 0.3 }),
            hardening_spring: Some(HardeningSpring {
                cubic_stiffness: 3e6,
            }),
            ..Effects::default()
        })
        .unwrap();
    let log = simulate_bench(
        &truth,
        &BenchConfig {
            duration: 4.0,
            seed: 11,
            ..BenchConfig::default()
        },
    )
    .unwrap();
    let free = default_free_parameters(&truth);
    assert_eq!(free.len(), 9);
    let mut start = truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 { 1.15 } else { 0.85 };
        start
            .set_parameter(p, truth.parameter(p).unwrap() * factor)
            .unwrap();
    }
    let result = fit(&start, &log, &free, &FitOptions::default()).unwrap();
    for (p, tolerance) in [
        (ScrewCableParameter::LoadCoulomb, 0.05),
        // k₃δ³ is a few percent of k·δ at this bench's deflections: weakly determined.
        (ScrewCableParameter::CubicStiffness, 0.15),
        (ScrewCableParameter::Stiffness, 0.01),
        (ScrewCableParameter::LoadInertia, 0.01),
    ] {
        let estimate = result.model.parameter(p).unwrap();
        let true_value = truth.parameter(p).unwrap();
        assert!(
            (estimate / true_value - 1.0).abs() < tolerance,
            "{p}: {estimate} vs {true_value}"
        );
    }
    assert_eq!(result.report.parameter_count, 9);
    assert_eq!(
        result.report.effects,
        vec!["load_coulomb_friction", "hardening_spring"]
    );
}
