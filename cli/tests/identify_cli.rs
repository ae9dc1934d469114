//! `sinew identify` as a library call: the written params.toml loads back as a model preset
//! and reproduces the fitted model; report.json carries the fields the issue names.

use sinew::actuators::ScrewCableSea;
use sinew::identify::{simulate_bench, BenchConfig, FitOptions};
use sinew_cli::identify::{identify_to_dir, parse_free};

#[test]
fn identify_writes_a_loadable_preset_a_report_and_overlays() {
    let truth = ScrewCableSea::paper();
    let log = simulate_bench(
        &truth,
        &BenchConfig {
            duration: 3.0,
            ..BenchConfig::default()
        },
    )
    .unwrap();
    let mut start = truth;
    start.parameters.stiffness *= 1.15;
    start.parameters.coulomb_friction *= 0.85;
    let free = parse_free(&start, &["stiffness".into(), "coulomb_friction".into()]).unwrap();
    let dir = std::env::temp_dir().join(format!("sinew-identify-cli-{}", std::process::id()));
    let output = identify_to_dir(&start, &log, &free, &FitOptions::default(), &dir, 1.0).unwrap();

    let loaded = ScrewCableSea::from_toml_file(&output.params).unwrap();
    assert_eq!(loaded, output.fit.model);
    assert!((loaded.parameters.stiffness / 588.0 - 1.0).abs() < 0.01);
    assert!((loaded.parameters.coulomb_friction / 0.1 - 1.0).abs() < 0.05);

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output.report).unwrap()).unwrap();
    for key in [
        "parameters",
        "heldout",
        "correlation",
        "warnings",
        "motor_torque_gain",
    ] {
        assert!(report.get(key).is_some(), "report.json lacks `{key}`");
    }
    assert!(report["heldout"]["rmse"]["q"].as_f64().unwrap() > 0.0);
    assert!(report["parameters"][2]["standard_error"].as_f64().unwrap() > 0.0);
    for figure in &output.figures {
        let text = std::fs::read_to_string(figure).unwrap();
        assert!(text.len() > 1000, "{} is nearly empty", figure.display());
    }
    assert!(parse_free(&start, &["stifness".into()]).is_err());
}
