//! Parameter files of ScrewCableSea: the shipped presets hold the published numbers, the TOML
//! round trip is the identity, and every kind of bad file gets the precise ParameterError,
//! whose message names the file, the field and the value.

use std::path::{Path, PathBuf};

use sinew_actuators::effects::{
    AsymmetricStiffness, Backlash, CoggingTorque, CurrentLag, HardeningSpring, LoadCoulombFriction,
    LoadDependentFriction, PositionDependentFriction, StribeckFriction,
};
use sinew_actuators::{Effects, ParameterError, ScrewCableParameters, ScrewCableSea};

fn presets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("presets")
}

/// A fresh directory under the system temp dir for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "sinew-actuators-parameter-files-{}-{test}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `name` in the test's temp dir and loads it.
fn load(test: &str, name: &str, text: &str) -> (PathBuf, Result<ScrewCableSea, ParameterError>) {
    let dir = temp_dir(test);
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let result = ScrewCableSea::from_toml_file(&path);
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_dir(&dir).unwrap();
    (path, result)
}

fn paper_text() -> String {
    std::fs::read_to_string(presets_dir().join("screw_cable_paper.toml")).unwrap()
}

/// The paper preset text with the line starting with `key =` replaced by `line` (None: removed).
fn edit(key: &str, line: Option<&str>) -> String {
    let text = paper_text();
    let mut found = false;
    let out: Vec<&str> = text
        .lines()
        .filter_map(|l| {
            if l.trim_start().starts_with(&format!("{key} ")) {
                found = true;
                line
            } else {
                Some(l)
            }
        })
        .collect();
    assert!(found, "no line `{key} = …` in the preset");
    out.join("\n") + "\n"
}

fn assert_mentions(error: &ParameterError, parts: &[&str]) {
    let message = error.to_string();
    println!("{message}");
    for part in parts {
        assert!(
            message.contains(part),
            "`{message}` does not mention `{part}`"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Shipped presets
// ---------------------------------------------------------------------------------------------

#[test]
fn shipped_presets_load_and_hold_the_published_numbers() {
    let paper =
        ScrewCableSea::from_toml_file(presets_dir().join("screw_cable_paper.toml")).unwrap();
    assert_eq!(paper, ScrewCableSea::paper());
    // Paper Table 1 (sign sharpness and current limit are not in the paper).
    let table_1 = ScrewCableParameters {
        motor_inertia: 1.38e-5,
        load_inertia: 8.5e-4,
        stiffness: 588.0,
        reduction: 96.1,
        motor_damping: 0.003,
        load_damping: 0.278,
        coulomb_friction: 0.1,
        torque_constant: 60.3e-3,
        efficiency: 0.78,
        sign_sharpness: paper.parameters.sign_sharpness,
        current_limit: paper.parameters.current_limit,
    };
    assert_eq!(paper.parameters, table_1);
    assert_eq!(paper.effects, Effects::default());
    assert_eq!(paper.external_torque, 0.0);

    let romeo =
        ScrewCableSea::from_toml_file(presets_dir().join("screw_cable_romeo_code.toml")).unwrap();
    assert_eq!(romeo, ScrewCableSea::romeo_code());
    // docs/reference.md §1, Romeo (LAAS) column: C_f disabled, ±1 input bound.
    let romeo_code = ScrewCableParameters {
        motor_inertia: 1.83e-5,
        load_inertia: 8.5e-5,
        stiffness: 588.0,
        reduction: 96.1,
        motor_damping: 5.65e-5,
        load_damping: 0.278,
        coulomb_friction: 0.0,
        torque_constant: 0.0578,
        efficiency: 0.52,
        sign_sharpness: romeo.parameters.sign_sharpness,
        current_limit: 1.0,
    };
    assert_eq!(romeo.parameters, romeo_code);
    assert_eq!(romeo.effects, Effects::default());
}

#[test]
fn every_file_in_presets_loads() {
    let mut count = 0;
    for entry in std::fs::read_dir(presets_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let model = sinew_actuators::AnyActuator::from_toml_file(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // And it reproduces itself.
            assert_eq!(
                sinew_actuators::AnyActuator::from_toml_str(&model.to_toml()).unwrap(),
                model
            );
            count += 1;
        }
    }
    assert_eq!(
        count, 4,
        "a preset was added or removed: list it in the test above"
    );
}

// ---------------------------------------------------------------------------------------------
// Round trip
// ---------------------------------------------------------------------------------------------

fn every_effect() -> Effects {
    Effects {
        position_dependent_friction: Some(PositionDependentFriction {
            harmonic: 3,
            sin_amplitude: -0.012_345_678_901_234_5,
            cos_amplitude: 1.0 / 3.0,
            screw_ratio: 2.5,
        }),
        stribeck_friction: Some(StribeckFriction {
            stiction_excess: 0.03,
            stribeck_velocity: 1e-7,
        }),
        load_coulomb_friction: Some(LoadCoulombFriction { coulomb: 0.0 }),
        load_dependent_friction: Some(LoadDependentFriction {
            coefficient: 0.1 + 0.2,
        }),
        cogging_torque: Some(CoggingTorque {
            amplitude: 2.5e-3,
            cycles_per_revolution: 24,
            phase: -std::f64::consts::PI,
        }),
        asymmetric_stiffness: Some(AsymmetricStiffness {
            stiffness_difference: -117.6,
        }),
        hardening_spring: Some(HardeningSpring {
            cubic_stiffness: 1.5e22,
        }),
        backlash: Some(Backlash {
            half_width: 5e-324,
            smoothing: 1e-300,
        }),
        current_lag: Some(CurrentLag {
            time_constant: 8e-5,
        }),
    }
}

#[test]
fn to_toml_then_from_toml_str_is_the_identity() {
    let all = every_effect();
    assert_eq!(all.enabled(), Effects::NAMES.to_vec());
    for base in [ScrewCableSea::paper(), ScrewCableSea::romeo_code()] {
        for effects in [Effects::default(), all] {
            let sea = base.with_effects(effects).unwrap();
            let text = sea.to_toml();
            let back = ScrewCableSea::from_toml_str(&text)
                .unwrap_or_else(|e| panic!("{e}\n--- text ---\n{text}"));
            assert_eq!(back, sea, "\n{text}");
            // Bit for bit, including the awkward values (1/3, 0.1 + 0.2, subnormals).
            assert_eq!(back.to_toml(), text);
        }
        // One effect at a time too (the others absent from the file).
        for name in Effects::NAMES {
            let mut one = Effects::default();
            match name {
                "position_dependent_friction" => {
                    one.position_dependent_friction = all.position_dependent_friction
                }
                "stribeck_friction" => one.stribeck_friction = all.stribeck_friction,
                "load_coulomb_friction" => one.load_coulomb_friction = all.load_coulomb_friction,
                "load_dependent_friction" => {
                    one.load_dependent_friction = all.load_dependent_friction
                }
                "cogging_torque" => one.cogging_torque = all.cogging_torque,
                "asymmetric_stiffness" => one.asymmetric_stiffness = all.asymmetric_stiffness,
                "hardening_spring" => one.hardening_spring = all.hardening_spring,
                "backlash" => one.backlash = all.backlash,
                "current_lag" => one.current_lag = all.current_lag,
                other => panic!("unknown effect {other}"),
            }
            assert_eq!(one.enabled(), vec![name]);
            let sea = base.with_effects(one).unwrap();
            let text = sea.to_toml();
            assert!(text.contains(&format!("[effects.{name}]")), "{text}");
            assert_eq!(ScrewCableSea::from_toml_str(&text).unwrap(), sea);
        }
    }
}

#[test]
fn round_trip_through_a_file() {
    let sea = ScrewCableSea::romeo_code()
        .with_effects(every_effect())
        .unwrap();
    let (path, loaded) = load("round_trip", "all_effects.toml", &sea.to_toml());
    assert_eq!(loaded.unwrap(), sea, "{}", path.display());
}

// ---------------------------------------------------------------------------------------------
// Bad files
// ---------------------------------------------------------------------------------------------

#[test]
fn missing_field() {
    let (path, result) = load("missing", "no_stiffness.toml", &edit("stiffness", None));
    let error = result.unwrap_err();
    match &error {
        ParameterError::Syntax { file, reason } => {
            assert_eq!(file, &path);
            assert!(reason.contains("missing field `stiffness`"), "{reason}");
        }
        other => panic!("expected Syntax, got {other:?}"),
    }
    assert_mentions(&error, &[&path.display().to_string(), "stiffness"]);
}

#[test]
fn negative_inertia() {
    let text = edit("motor_inertia", Some("motor_inertia = -1.5"));
    let (path, result) = load("negative_inertia", "negative.toml", &text);
    let error = result.unwrap_err();
    assert_eq!(
        error,
        ParameterError::Invalid {
            file: path.clone(),
            field: "parameters.motor_inertia".into(),
            value: -1.5,
            reason: "must be finite and > 0",
        }
    );
    assert_mentions(
        &error,
        &[
            &path.display().to_string(),
            "parameters.motor_inertia",
            "-1.5",
        ],
    );

    let text = edit("load_inertia", Some("load_inertia = -8.5e-4"));
    let (path, result) = load("negative_inertia", "negative_load.toml", &text);
    let error = result.unwrap_err();
    match &error {
        ParameterError::Invalid {
            file, field, value, ..
        } => {
            assert_eq!(file, &path);
            assert_eq!(field, "parameters.load_inertia");
            assert_eq!(*value, -8.5e-4);
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
    // f64 Display writes -8.5e-4 as -0.00085.
    assert_mentions(
        &error,
        &[
            &path.display().to_string(),
            "parameters.load_inertia",
            "-0.00085",
        ],
    );
}

#[test]
fn zero_reduction() {
    let (path, result) = load(
        "zero_r",
        "r0.toml",
        &edit("reduction", Some("reduction = 0.0")),
    );
    let error = result.unwrap_err();
    assert_eq!(
        error,
        ParameterError::Invalid {
            file: path.clone(),
            field: "parameters.reduction".into(),
            value: 0.0,
            reason: "must be finite and ≠ 0",
        }
    );
    assert_mentions(
        &error,
        &[&path.display().to_string(), "`parameters.reduction` = 0"],
    );
}

#[test]
fn unknown_effect_name() {
    let text = paper_text() + "\n[effects.magic_friction]\ncoefficient = 0.2\n";
    let (path, result) = load("unknown_effect", "magic.toml", &text);
    let error = result.unwrap_err();
    match &error {
        ParameterError::Syntax { file, reason } => {
            assert_eq!(file, &path);
            assert!(
                reason.contains("unknown field `magic_friction`"),
                "{reason}"
            );
        }
        other => panic!("expected Syntax, got {other:?}"),
    }
    assert_mentions(&error, &[&path.display().to_string(), "magic_friction"]);
}

#[test]
fn unknown_parameter() {
    let text = edit("stiffness", Some("stiffness = 588.0\ncable_preload = 12.5"));
    let (path, result) = load("unknown_parameter", "preload.toml", &text);
    let error = result.unwrap_err();
    match &error {
        ParameterError::Syntax { file, reason } => {
            assert_eq!(file, &path);
            assert!(reason.contains("unknown field `cable_preload`"), "{reason}");
        }
        other => panic!("expected Syntax, got {other:?}"),
    }
    assert_mentions(
        &error,
        &[&path.display().to_string(), "cable_preload", "12.5"],
    );

    // An unknown parameter inside a known effect.
    let text =
        paper_text() + "\n[effects.backlash]\nhalf_width = 1e-3\nsmoothing = 1e-5\nslop = 4.0\n";
    let (path, result) = load("unknown_parameter", "slop.toml", &text);
    let error = result.unwrap_err();
    assert!(matches!(&error, ParameterError::Syntax { file, .. } if file == &path));
    assert_mentions(
        &error,
        &[&path.display().to_string(), "unknown field `slop`", "4.0"],
    );
}

#[test]
fn bad_effect_value() {
    let text = paper_text()
        + "\n[effects.stribeck_friction]\nstiction_excess = 0.02\nstribeck_velocity = -0.5\n";
    let (path, result) = load("bad_effect", "stribeck.toml", &text);
    let error = result.unwrap_err();
    assert_eq!(
        error,
        ParameterError::Invalid {
            file: path.clone(),
            field: "effects.stribeck_friction.stribeck_velocity".into(),
            value: -0.5,
            reason: "must be finite and > 0",
        }
    );
    assert_mentions(
        &error,
        &[
            &path.display().to_string(),
            "effects.stribeck_friction.stribeck_velocity",
            "-0.5",
        ],
    );
}

#[test]
fn wrong_model_name() {
    let text = edit("model", Some("model = \"mckibben-pair\""));
    let (path, result) = load("wrong_model", "mckibben.toml", &text);
    let error = result.unwrap_err();
    assert_eq!(
        error,
        ParameterError::WrongModel {
            file: path.clone(),
            found: "mckibben-pair".into(),
            expected: "screw-cable",
        }
    );
    assert_mentions(
        &error,
        &[
            &path.display().to_string(),
            "`model`",
            "mckibben-pair",
            "screw-cable",
        ],
    );
}

#[test]
fn malformed_toml() {
    let text = edit("stiffness", Some("stiffness = 588.0.0"));
    let (path, result) = load("malformed", "broken.toml", &text);
    let error = result.unwrap_err();
    match &error {
        ParameterError::Syntax { file, reason } => {
            assert_eq!(file, &path);
            let line = 1 + text.lines().position(|l| l.contains("588.0.0")).unwrap();
            assert!(reason.contains(&format!("line {line}")), "{reason}");
        }
        other => panic!("expected Syntax, got {other:?}"),
    }
    assert_mentions(&error, &[&path.display().to_string(), "588.0.0"]);

    let (path, result) = load(
        "malformed",
        "unclosed.toml",
        "model = \"screw-cable\"\n[parameters\n",
    );
    let error = result.unwrap_err();
    assert!(
        matches!(&error, ParameterError::Syntax { file, .. } if file == &path),
        "{error:?}"
    );
    assert_mentions(&error, &[&path.display().to_string(), "line 2"]);

    // A value of the wrong type.
    let text = edit("reduction", Some("reduction = \"96.1\""));
    let (path, result) = load("malformed", "string.toml", &text);
    let error = result.unwrap_err();
    assert!(
        matches!(&error, ParameterError::Syntax { file, .. } if file == &path),
        "{error:?}"
    );
    assert_mentions(&error, &[&path.display().to_string(), "reduction", "96.1"]);
}

#[test]
fn nonexistent_file() {
    let path = temp_dir("nonexistent").join("does_not_exist.toml");
    std::fs::remove_dir(path.parent().unwrap()).unwrap();
    let error = ScrewCableSea::from_toml_file(&path).unwrap_err();
    match &error {
        ParameterError::Io { file, reason } => {
            assert_eq!(file, &path);
            assert!(!reason.is_empty());
        }
        other => panic!("expected Io, got {other:?}"),
    }
    assert_mentions(&error, &[&path.display().to_string()]);
}

#[test]
fn errors_from_strings_name_the_string_source() {
    let text = edit("reduction", Some("reduction = 0.0"));
    let error = ScrewCableSea::from_toml_str(&text).unwrap_err();
    assert!(
        matches!(&error, ParameterError::Invalid { file, .. } if file == Path::new("<string>")),
        "{error:?}"
    );
}
