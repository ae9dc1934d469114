//! `sinew diagnose` as a library call on a log with a hidden position-dependent friction:
//! report.json carries the documented fields (docs/design.md, data formats), in the types a reader of the file expects,
//! and report.md links SVG figures that exist and are drawn.

use sinew::actuators::effects::PositionDependentFriction;
use sinew::actuators::{Effects, ScrewCableSea};
use sinew::identify::{simulate_bench, BenchConfig, DiagnoseOptions};
use sinew_cli::diagnose::diagnose_to_dir;

#[test]
fn diagnose_writes_the_report_the_issue_names() {
    let nominal = ScrewCableSea::paper();
    let mut truth = nominal;
    truth.parameters.stiffness *= 1.1;
    truth.parameters.motor_inertia *= 0.9;
    let truth = truth
        .with_effects(Effects {
            position_dependent_friction: Some(PositionDependentFriction {
                harmonic: 2,
                sin_amplitude: 0.03,
                cos_amplitude: -0.015,
                screw_ratio: 1.0,
            }),
            ..Effects::default()
        })
        .unwrap();
    let log = simulate_bench(
        &truth,
        &BenchConfig {
            duration: 2.0,
            seed: 5,
            ..BenchConfig::default()
        },
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("sinew-diagnose-cli-{}", std::process::id()));
    let output = diagnose_to_dir(&nominal, &log, &DiagnoseOptions::default(), &dir, 1.0).unwrap();

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output.report).unwrap()).unwrap();
    assert_eq!(report["verdict"], "effects_found");
    let first = &report["effects"][0];
    assert_eq!(first["name"], "position_dependent_friction");
    let amplitude = first["parameters"]["sin_amplitude"].as_f64().unwrap();
    assert!(
        (amplitude / 0.03 - 1.0).abs() < 0.3,
        "sin amplitude {amplitude} N·m, truth 0.03"
    );
    let evidence = &first["evidence"];
    assert!(evidence["criterion_gain"].as_f64().unwrap() > 10.0);
    let before = evidence["heldout_rmse_before"]["q"].as_f64().unwrap();
    let after = evidence["heldout_rmse_after"]["q"].as_f64().unwrap();
    assert!(after < 0.5 * before, "q RMSE {before:e} → {after:e} rad");
    for signal in ["q", "theta_m"] {
        let before = report["rmse_before"][signal].as_f64().unwrap();
        let after = report["rmse_after"][signal].as_f64().unwrap();
        assert!(after < before, "{signal}: {before:e} → {after:e} rad");
    }
    for key in ["nominal_parameters", "final_parameters"] {
        let stiffness = report[key]["stiffness"].as_f64().unwrap();
        assert!(stiffness > 0.0, "{key}.stiffness {stiffness}");
    }
    assert!(report["nominal_parameters"]
        .get("position_dependent_friction.sin_amplitude")
        .is_none());
    assert!(report["final_parameters"]
        .get("position_dependent_friction.sin_amplitude")
        .is_some());

    let markdown = std::fs::read_to_string(&output.markdown).unwrap();
    assert!(markdown.contains("position_dependent_friction"));
    assert!(output.figures.len() >= 4, "{:?}", output.figures);
    for figure in &output.figures {
        let name = figure.file_name().unwrap().to_string_lossy();
        assert!(markdown.contains(&*name), "report.md does not show {name}");
        let svg = std::fs::read_to_string(figure).unwrap();
        // A data curve, not just the axes: some polyline has at least 20 points.
        let longest = svg
            .split("points=\"")
            .skip(1)
            .map(|rest| {
                rest.split('"')
                    .next()
                    .unwrap_or("")
                    .split_whitespace()
                    .count()
            })
            .max()
            .unwrap_or(0);
        assert!(
            svg.starts_with("<svg") && longest >= 20,
            "{name} draws no curve (longest polyline {longest} points)"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
