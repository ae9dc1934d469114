//! The discrepancy workflow on logs with a hidden effect. Truth = the `paper` preset
//! with its parameters perturbed by up to ±20 % plus the hidden effect(s); the log comes from
//! the paper's PID bench with a known τ_ext excitation, current noise and encoder
//! quantisation (`BenchConfig::default()`); the workflow starts from the unperturbed preset.

use sinew_actuators::effects::{
    AsymmetricStiffness, Backlash, CoggingTorque, CurrentLag, HardeningSpring, LoadCoulombFriction,
    LoadDependentFriction, PositionDependentFriction, StribeckFriction,
};
use sinew_actuators::{Effects, FrictionLaw, ScrewCableParameter, ScrewCableSea};
use sinew_identify::{diagnose, simulate_bench, BenchConfig, BenchLog, DiagnoseOptions, Verdict};

/// Log length (s): long enough for ~60 training windows, short enough for the suite.
const DURATION: f64 = 3.0;

/// The nominal model handed to the workflow.
fn nominal() -> ScrewCableSea {
    ScrewCableSea::paper()
}

/// The truth's eq. (1) parameters: the preset perturbed by up to ±20 % (R and μ as designed:
/// only μ·K_T is identifiable and R is fixed from the design).
fn perturbed() -> ScrewCableSea {
    let mut truth = nominal();
    let factors = [1.2, 0.85, 1.15, 1.0, 0.8, 1.1, 0.9, 1.18, 1.0];
    for (&p, f) in ScrewCableParameter::ALL.iter().take(9).zip(factors) {
        truth
            .set_parameter(p, nominal().parameter(p).unwrap() * f)
            .unwrap();
    }
    truth
}

/// The hidden effect `name` at a size docs/reference.md §4 calls typical.
fn hidden(name: &str, effects: &mut Effects, stiffness: f64) {
    match name {
        "position_dependent_friction" => {
            effects.position_dependent_friction = Some(PositionDependentFriction {
                harmonic: 2,
                sin_amplitude: 0.03,
                cos_amplitude: -0.015,
                screw_ratio: 1.0,
            })
        }
        "stribeck_friction" => {
            // F_s/F_c = 1.3 and v_s = 0.1 rad/s at the joint (docs/reference.md §4's ranges). A
            // steeper bump (0.05 N·m at 3 rad/s) makes the plant's net damping negative
            // around 2 rad/s (−0.004 N·m·s/rad against the smooth Coulomb sign's slope): the
            // 40 ms output-error windows then diverge chaotically and the refits fail.
            effects.stribeck_friction = Some(StribeckFriction {
                stiction_excess: 0.03,
                stribeck_velocity: 10.0,
            })
        }
        "load_coulomb_friction" => {
            effects.load_coulomb_friction = Some(LoadCoulombFriction { coulomb: 0.3 })
        }
        "load_dependent_friction" => {
            effects.load_dependent_friction = Some(LoadDependentFriction { coefficient: 0.3 })
        }
        "cogging_torque" => {
            effects.cogging_torque = Some(CoggingTorque {
                amplitude: 0.01,
                cycles_per_revolution: 12,
                phase: 0.5,
            })
        }
        "asymmetric_stiffness" => {
            effects.asymmetric_stiffness = Some(AsymmetricStiffness {
                stiffness_difference: 0.2 * stiffness,
            })
        }
        "hardening_spring" => {
            effects.hardening_spring = Some(HardeningSpring {
                cubic_stiffness: 4e6,
            })
        }
        "backlash" => {
            effects.backlash = Some(Backlash {
                half_width: 3e-4,
                smoothing: 1e-5,
            })
        }
        "current_lag" => {
            effects.current_lag = Some(CurrentLag {
                time_constant: 2e-3,
            })
        }
        other => panic!("unknown effect {other}"),
    }
}

fn truth_with(names: &[&str]) -> ScrewCableSea {
    let base = perturbed();
    let mut effects = Effects::default();
    for name in names {
        hidden(name, &mut effects, base.parameters.stiffness);
    }
    base.with_effects(effects).unwrap()
}

fn log_of(truth: &ScrewCableSea, seed: u64) -> BenchLog {
    let config = BenchConfig {
        duration: DURATION,
        seed,
        ..BenchConfig::default()
    };
    assert!(config.current_noise > 0.0 && config.joint_encoder_counts > 0);
    assert!(config.external_torque.is_some());
    simulate_bench(truth, &config).unwrap()
}

/// The truth's value of the effect parameter `field` of `effect`.
fn true_value(truth: &ScrewCableSea, effect: &str, field: &str) -> f64 {
    let p = ScrewCableParameter::from_name(&format!("{effect}.{field}")).unwrap();
    truth.parameter(p).unwrap()
}

/// Checks one single-effect case; `Err` says what went wrong.
fn check_single(name: &str, seed: u64) -> Result<(), String> {
    let truth = truth_with(&[name]);
    let log = log_of(&truth, seed);
    let d = diagnose(&log, &nominal(), &options()).map_err(|e| e.to_string())?;
    let r = &d.report;
    // One line per case for `--nocapture` runs of the sweep.
    eprintln!(
        "{name}: verdict {:?}, named {:?}, held-out q {:.3e} → {:.3e} (floor {:.3e}), θm {:.3e} → {:.3e} (floor {:.3e}); equation {} {:?} → {:?} N·m",
        r.verdict,
        r.effects.iter().map(|e| e.name).collect::<Vec<_>>(),
        r.rmse_before.q,
        r.rmse_after.q,
        r.noise_floor.q,
        r.rmse_before.theta_m,
        r.rmse_after.theta_m,
        r.noise_floor.theta_m,
        r.localisation.equation,
        r.localisation.equation_rms_before,
        r.localisation.equation_rms_after
    );
    let first = r
        .effects
        .first()
        .ok_or_else(|| format!("{name}: nothing named (verdict {:?})", r.verdict))?;
    if first.name != name {
        return Err(format!("{name}: named {} first", first.name));
    }
    // Where the effect enters eq. (1): the motor equation for the friction ripples, the
    // screw's load-dependent friction and the current loop; the load equation (where the
    // spring torque is largest relative to the rest) for the load's friction and the spring.
    let equation = match name {
        "load_coulomb_friction" | "asymmetric_stiffness" | "hardening_spring" | "backlash" => {
            "load"
        }
        _ => "motor",
    };
    if r.localisation.equation != equation {
        return Err(format!(
            "{name}: localised to the {} equation, enters the {equation} one",
            r.localisation.equation
        ));
    }
    // The truth lies in the model class once the effect is in: the final model must reach
    // its own noise floor.
    if r.verdict != Verdict::EffectsFound {
        return Err(format!("{name}: verdict {:?}", r.verdict));
    }
    for (field, &value) in &first.parameters {
        match field.as_str() {
            "harmonic" | "cycles_per_revolution" | "screw_ratio" | "smoothing" => {}
            "phase" => {
                let truth_phase = true_value(&truth, name, field);
                let wrapped = (value - truth_phase + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                if wrapped.abs() > 0.3 {
                    return Err(format!("{name}.phase {value} vs {truth_phase}"));
                }
            }
            _ => {
                let t = true_value(&truth, name, field);
                if (value - t).abs() > 0.3 * t.abs() {
                    return Err(format!("{name}.{field} {value:.4e} vs truth {t:.4e}"));
                }
            }
        }
    }
    if let Some(h) = first.parameters.get("harmonic") {
        if *h != 2.0 {
            return Err(format!("{name}: harmonic {h}, truth 2"));
        }
    }
    if let Some(c) = first.parameters.get("cycles_per_revolution") {
        if *c != 12.0 {
            return Err(format!("{name}: {c} cycles, truth 12"));
        }
    }
    // The q error halves — or, where the effect barely shows in q (a current lag acts on the
    // motor side), its part above the measured noise floor halves: no model gets below it.
    // The lower of the two models' floors: the stricter reading.
    let floor = r.noise_floor.q.min(r.nominal_noise_floor.q);
    let above_floor = |rmse: f64| (rmse * rmse - floor * floor).max(0.0).sqrt();
    if r.rmse_after.q > 0.5 * r.rmse_before.q
        && above_floor(r.rmse_after.q) > 0.5 * above_floor(r.rmse_before.q)
    {
        return Err(format!(
            "{name}: held-out q RMSE {:.3e} → {:.3e} (floor {:.3e}): less than halved",
            r.rmse_before.q, r.rmse_after.q, floor
        ));
    }
    Ok(())
}

/// Options of every run; `SINEW_DIAGNOSE_PROGRESS=1` prints the workflow's progress.
fn options() -> DiagnoseOptions {
    DiagnoseOptions {
        progress: std::env::var_os("SINEW_DIAGNOSE_PROGRESS").is_some(),
        // Sinew's own bench simulates the smooth sign of the equations, with the sensors of
        // `BenchConfig::default()`: the known law and the data sheet's sensors.
        friction_laws: vec![FrictionLaw::Smooth],
        current_noise: Some(BenchConfig::default().current_noise),
        motor_encoder_counts: Some(BenchConfig::default().motor_encoder_counts),
        joint_encoder_counts: Some(BenchConfig::default().joint_encoder_counts),
        ..DiagnoseOptions::default()
    }
}

/// One test per effect of the library, each a full workflow run on its own log.
macro_rules! each_effect {
    ($($test:ident: $name:literal, $seed:literal;)*) => {$(
        #[test]
        fn $test() {
            if let Err(failure) = check_single($name, $seed) {
                panic!("{failure}");
            }
        }
    )*};
}

each_effect! {
    names_position_dependent_friction: "position_dependent_friction", 100;
    names_stribeck_friction: "stribeck_friction", 101;
    names_load_coulomb_friction: "load_coulomb_friction", 102;
    names_load_dependent_friction: "load_dependent_friction", 103;
    names_cogging_torque: "cogging_torque", 104;
    names_asymmetric_stiffness: "asymmetric_stiffness", 105;
    names_hardening_spring: "hardening_spring", 106;
    names_backlash: "backlash", 107;
    names_current_lag: "current_lag", 108;
}

/// The same checks on fresh logs (seeds 200–208 and 300–308): the workflow is not tuned to
/// the seeds above. About 4 min in release, so not in CI:
/// `cargo test --release -p sinew-identify --test diagnose -- --ignored`.
#[test]
#[ignore = "robustness sweep over 18 more logs (~4 min in release)"]
fn every_effect_is_named_on_fresh_logs() {
    let failures: Vec<String> = [200u64, 300]
        .iter()
        .flat_map(|&base| {
            Effects::NAMES
                .iter()
                .zip(0..)
                .filter_map(move |(name, i)| check_single(name, base + i).err())
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn null_case_gives_no_missing_effect() {
    let truth = truth_with(&[]);
    let d = diagnose(&log_of(&truth, 31), &nominal(), &options()).unwrap();
    assert_eq!(
        d.report.verdict,
        Verdict::NoMissingEffect,
        "{:?}",
        d.report.effects
    );
    assert!(d.report.effects.is_empty());
}

/// A joint-encoder delay of 3 samples is no effect of the library (the test-only truth: the
/// q column shifted by 3 ms): the workflow must not force a name onto it.
#[test]
fn sensor_delay_outside_the_library_gives_unexplained() {
    let truth = truth_with(&[]);
    let mut log = log_of(&truth, 32);
    let delay = 3;
    let delayed: Vec<f64> = (0..log.len())
        .map(|k| log.q[k.saturating_sub(delay)])
        .collect();
    log.q = delayed;
    let d = diagnose(&log, &nominal(), &options()).unwrap();
    assert_eq!(
        d.report.verdict,
        Verdict::Unexplained,
        "{:?}",
        d.report.effects.iter().map(|e| e.name).collect::<Vec<_>>()
    );
}

#[test]
fn two_simultaneous_effects_are_both_named() {
    let names = ["stribeck_friction", "cogging_torque"];
    let truth = truth_with(&names);
    let d = diagnose(&log_of(&truth, 33), &nominal(), &options()).unwrap();
    let found: Vec<&str> = d.report.effects.iter().map(|e| e.name).collect();
    for name in names {
        assert!(found.contains(&name), "{name} not in {found:?}");
    }
    // The gap shrinks: the held-out q error at least halves.
    let r = &d.report;
    assert!(
        r.rmse_after.q < 0.5 * r.rmse_before.q,
        "{:?} → {:?}",
        r.rmse_before,
        r.rmse_after
    );
}
