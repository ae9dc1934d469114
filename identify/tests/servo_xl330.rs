//! The servo-pendulum model on the real XL330 logs shipped in identify/data/xl330/.

use std::path::PathBuf;
use std::time::Instant;

use sinew_identify::generic_fit::{evaluate_model, mean_mae, LogScore};
use sinew_identify::model::Parametric;
use sinew_identify::named_log::{ColumnMap, SignalLog};
use sinew_identify::servo::diagnose::{diagnose_servo, ServoDiagnoseOptions};
use sinew_identify::servo::ServoPendulum;

fn log(name: &str) -> SignalLog {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/xl330")
        .join(format!("xl330_{name}.csv"));
    let model = ServoPendulum::nominal();
    SignalLog::read(
        &path,
        model.signals(),
        model.constants(),
        &ColumnMap::default(),
    )
    .unwrap()
}

/// Six logs, three trajectories of each gain; the other two are held out.
const TRAINING: [&str; 6] = [
    "kp100_sin_sin",
    "kp100_lift_and_drop",
    "kp100_up_and_down",
    "kp800_lift_and_drop",
    "kp800_sin_time_square",
    "kp800_up_and_down",
];
const HELD_OUT: [&str; 2] = ["kp100_sin_time_square", "kp800_sin_sin"];

#[test]
fn the_diagnosed_model_beats_coulomb_viscous_on_logs_it_was_not_fitted_on() {
    let train: Vec<_> = TRAINING.map(log).to_vec();
    let test: Vec<_> = HELD_OUT.map(log).to_vec();
    let start = Instant::now();
    let d = diagnose_servo(&train, &ServoDiagnoseOptions::default()).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let nominal = evaluate_model(&d.nominal.model, &d.nominal.theta, &test).unwrap();
    let diagnosed = evaluate_model(&d.final_model.model, &d.final_model.theta, &test).unwrap();
    println!(
        "diagnose {seconds:.2} s: {:?}, effects {:?}; held-out MAE nominal {:.2} mrad {:?}, diagnosed {:.2} mrad {:?}",
        d.verdict,
        d.effects,
        1e3 * mean_mae(&nominal),
        nominal.iter().map(|s| 1e3 * s.mae).collect::<Vec<_>>(),
        1e3 * mean_mae(&diagnosed),
        diagnosed.iter().map(|s| 1e3 * s.mae).collect::<Vec<_>>()
    );
    for c in &d.candidates {
        println!("  {c:?}");
    }
    assert!(!d.effects.is_empty(), "{:?}", d.verdict);
    // Measured: 36.1 mrad against 71.0 mrad for Coulomb + viscous (README, "Real logs"); one
    // integration step per logged interval gave 42.4 mrad.
    assert!(
        mean_mae(&diagnosed) < 0.6 * mean_mae(&nominal) && mean_mae(&diagnosed) < 0.040,
        "diagnosed {} vs nominal {} rad",
        mean_mae(&diagnosed),
        mean_mae(&nominal)
    );
    // The final model is at least as good as the nominal one on the logs it was fitted on.
    assert!(mean_mae(&d.final_per_log) < mean_mae(&d.nominal_per_log));
}

#[test]
#[ignore = "one and two starts per new parameter, on the shipped logs (a few minutes)"]
fn sweep() {
    let train: Vec<_> = TRAINING.map(log).to_vec();
    let test: Vec<_> = HELD_OUT.map(log).to_vec();
    for starts in [1, 2] {
        let options = ServoDiagnoseOptions {
            starts_per_parameter: starts,
            ..ServoDiagnoseOptions::default()
        };
        let start = Instant::now();
        let d = diagnose_servo(&train, &options).unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let n = evaluate_model(&d.nominal.model, &d.nominal.theta, &test).unwrap();
        let f = evaluate_model(&d.final_model.model, &d.final_model.theta, &test).unwrap();
        println!(
            "starts per parameter {starts}: {seconds:.1} s, {:?}; held-out nominal {:.1} {:?} final {:.1} {:?}; train final {:.1}",
            d.effects,
            1e3 * mean_mae(&n),
            n.iter().map(|s| (1e3 * s.mae) as i32).collect::<Vec<_>>(),
            1e3 * mean_mae(&f),
            f.iter().map(|s| (1e3 * s.mae) as i32).collect::<Vec<_>>(),
            1e3 * mean_mae(&d.final_per_log)
        );
    }
}

#[test]
fn the_shipped_diagnosed_model_reads_back_and_round_trips() {
    use sinew_identify::servo::ServoParams;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/xl330/diagnosed_params.toml");
    let params = ServoParams::read(&path).unwrap();
    assert_eq!(params.theta.len(), params.model.parameters().len());
    assert!(!params.model.effects().is_empty());
    let again = ServoParams::parse(&path, &params.to_toml()).unwrap();
    assert_eq!(again.model, params.model);
    for (a, b) in again.theta.iter().zip(&params.theta) {
        assert!((a - b).abs() <= 1e-8 * b.abs());
    }
    // A missing parameter and an unknown effect are named.
    let text = params.to_toml().replace("armature =", "armatur =");
    let e = ServoParams::parse(&path, &text).unwrap_err().to_string();
    assert!(e.contains("[parameters] armature"), "{e}");
    let text = params.to_toml() + "\n[effects.backlash]\nwidth = 1.0\n";
    let e = ServoParams::parse(&path, &text).unwrap_err().to_string();
    assert!(e.contains("[effects.backlash]"), "{e}");
    // The shipped model is integrated in sub-steps, and a bad sub-step is named.
    assert!(params.model.max_substep().is_some());
    let text = params
        .to_toml()
        .replace("max_substep_s = 1e-3", "max_substep_s = -1e-3");
    let e = ServoParams::parse(&path, &text).unwrap_err().to_string();
    assert!(e.contains("max_substep_s = -0.001"), "{e}");
    let e = ServoParams::parse(&path, "model = \"screw-cable\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`screw-cable`"), "{e}");
}

#[test]
#[ignore = "four diagnoses, each holding out one trajectory at both gains (about 2 min)"]
fn by_trajectory() {
    let trajectories = ["sin_sin", "lift_and_drop", "up_and_down", "sin_time_square"];
    let (mut all, mut all_nominal): (Vec<LogScore>, Vec<LogScore>) = (Vec::new(), Vec::new());
    for held in trajectories {
        let names = |keep: bool| -> Vec<SignalLog> {
            trajectories
                .iter()
                .filter(|&&t| (t == held) != keep)
                .flat_map(|t| [log(&format!("kp100_{t}")), log(&format!("kp800_{t}"))])
                .collect()
        };
        let (train, test) = (names(true), names(false));
        let start = Instant::now();
        let d = diagnose_servo(&train, &ServoDiagnoseOptions::default()).unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let n = evaluate_model(&d.nominal.model, &d.nominal.theta, &test).unwrap();
        let f = evaluate_model(&d.final_model.model, &d.final_model.theta, &test).unwrap();
        println!(
            "held out {held}: {seconds:.1} s, {:?}; nominal kp100 {:.1} kp800 {:.1}, diagnosed kp100 {:.1} kp800 {:.1} mrad",
            d.effects,
            1e3 * n[0].mae,
            1e3 * n[1].mae,
            1e3 * f[0].mae,
            1e3 * f[1].mae
        );
        all.extend(f);
        all_nominal.extend(n);
    }
    println!(
        "mean over the eight held-out logs: diagnosed {:.1} mrad, nominal {:.1} mrad",
        1e3 * mean_mae(&all),
        1e3 * mean_mae(&all_nominal)
    );
    // Measured: 36.4 against 73.1 mrad; one integration step per logged interval gave 61.5
    // against 74.0 mrad.
    assert!(
        mean_mae(&all) < 0.6 * mean_mae(&all_nominal) && mean_mae(&all) < 0.045,
        "diagnosed {} vs nominal {} rad",
        mean_mae(&all),
        mean_mae(&all_nominal)
    );
}
