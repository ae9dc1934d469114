//! Identification and the discrepancy workflow on logs of the independent screw-cable bench
//! (`sinew_testing::screw_bench`, docs/independent_bench.md): another integrator, stick–slip dry
//! friction, 14-bit motor / 16-bit joint encoders, effects up to 2.5× the Coulomb level. The
//! workflow starts from the `paper` preset and knows nothing of the bench: sensors and the
//! friction law come from the data.

use std::time::Instant;

use sinew_actuators::{FrictionLaw, ScrewCableSea};
use sinew_identify::{
    default_free_parameters, diagnose, fit, BenchLog, DiagnoseOptions, FitOptions, SensorModel,
    Verdict,
};
use sinew_testing::screw_bench::{simulate, BenchCase, HiddenEffect};

/// The log of `effect` (seed as in the sweep example: 1 + its index) of `duration` s, read
/// through the CSV the CLI reads.
fn log_of(effect: HiddenEffect, seed: u64, duration: f64) -> BenchLog {
    let case = BenchCase {
        duration,
        ..BenchCase::new(effect, seed)
    };
    BenchLog::from_csv_str(&simulate(&case).to_csv()).expect("the simulator writes valid CSV")
}

fn options() -> DiagnoseOptions {
    DiagnoseOptions {
        progress: std::env::var_os("SINEW_DIAGNOSE_PROGRESS").is_some(),
        ..DiagnoseOptions::default()
    }
}

#[test]
fn sensors_are_estimated_from_the_log() {
    let log = log_of(HiddenEffect::None, 1, 5.0);
    let sensors = SensorModel::estimate(&log);
    assert_eq!(sensors.motor_encoder_counts, 1 << 14);
    assert_eq!(sensors.joint_encoder_counts, 1 << 16);
    // The PID's own sample-to-sample changes (encoder counts through k_p and k_d) add to the
    // second differences: the estimate is a little high.
    assert!(
        (sensors.current_noise / 0.03 - 1.0).abs() < 0.2,
        "current noise {} A, truth 0.03 A",
        sensors.current_noise
    );
}

/// One workflow run: (verdict, first effect named, seconds).
fn run(effect: HiddenEffect, seed: u64, duration: f64) -> (Verdict, String, f64) {
    let log = log_of(effect, seed, duration);
    let started = Instant::now();
    let diagnosis = diagnose(&log, &ScrewCableSea::paper(), &options()).unwrap();
    let seconds = started.elapsed().as_secs_f64();
    let first = diagnosis
        .report
        .effects
        .first()
        .map_or("-".to_string(), |e| e.name.to_string());
    (diagnosis.report.verdict, first, seconds)
}

fn expected(effect: HiddenEffect) -> (Verdict, &'static str) {
    match effect {
        HiddenEffect::None => (Verdict::NoMissingEffect, "-"),
        e => (Verdict::EffectsFound, e.name()),
    }
}

/// The CI version of the sweep: the null case on a 10 s log. A smooth-sign model with
/// sensors assumed at 16/18 bits ended `unexplained` here with a spurious Stribeck bump; with
/// the sensors from the data and the friction law chosen by the data (stick–slip) it is at its
/// noise floor.
#[test]
fn null_case_on_a_short_independent_log_has_no_missing_effect() {
    let log = log_of(HiddenEffect::None, 1, 10.0);
    let diagnosis = diagnose(&log, &ScrewCableSea::paper(), &options()).unwrap();
    let report = &diagnosis.report;
    assert_eq!(
        report.friction_law, "stick_slip",
        "{:?}",
        report.friction_law_costs
    );
    assert_eq!(report.sensors.motor_encoder_counts, 1 << 14);
    assert_eq!(
        report.verdict,
        Verdict::NoMissingEffect,
        "effects {:?}, held-out RMSE {:?}, floor {:?}",
        report.effects.iter().map(|e| e.name).collect::<Vec<_>>(),
        report.rmse_after,
        report.noise_floor
    );
    assert!(report.timings.last().is_some_and(|t| t.step == "total"));
}

/// The full sweep on 30 s logs, every case timed (run by hand, results in the README):
/// `cargo test --release -p sinew-identify --test independent -- --ignored --nocapture`.
#[test]
#[ignore = "ten workflow runs on 30 s logs (minutes)"]
fn every_effect_is_named_first_on_30_s_independent_logs() {
    sweep(1);
}

/// The same sweep on logs the workflow was never tuned on: other noise, excitation phases and
/// encoder offsets (seeds 101…110; `SINEW_SWEEP_FIRST_SEED` picks another first seed).
#[test]
#[ignore = "ten workflow runs on 30 s logs (minutes)"]
fn every_effect_is_named_first_on_fresh_seeds() {
    let first = std::env::var("SINEW_SWEEP_FIRST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(101);
    sweep(first);
}

/// Every case of the sweep, case i on seed `first_seed + i`; fails naming the cases whose
/// verdict or first effect is wrong or that took over 60 s.
fn sweep(first_seed: u64) {
    let mut failures = Vec::new();
    println!("| case | seed | verdict | first effect named | time (s) |");
    println!("|---|---|---|---|---|");
    for (i, effect) in HiddenEffect::sweep().into_iter().enumerate() {
        let seed = first_seed + i as u64;
        let (verdict, first, seconds) = run(effect, seed, 30.0);
        println!(
            "| {} | {seed} | {verdict:?} | {first} | {seconds:.1} |",
            effect.name()
        );
        let (want_verdict, want_first) = expected(effect);
        if verdict != want_verdict || first != want_first || seconds > 60.0 {
            failures.push(effect.name());
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}

/// `sinew identify` on the null log: every identifiable parameter within 2 % of the truth
/// (μK_T as the product; R fixed by design), with the stick–slip friction law.
#[test]
#[ignore = "a fit of a 30 s log (about a minute in release)"]
fn identify_recovers_the_null_log_within_2_percent() {
    let log = log_of(HiddenEffect::None, 1, 30.0);
    let mut start = ScrewCableSea::paper();
    start.friction = FrictionLaw::StickSlip;
    let fitted = fit(
        &start,
        &log,
        &default_free_parameters(&start),
        &FitOptions::default(),
    )
    .unwrap()
    .model;
    let truth = BenchCase::truth();
    let p = fitted.parameters;
    let pairs = [
        ("J_M", p.motor_inertia, truth.motor_inertia),
        ("J_L", p.load_inertia, truth.load_inertia),
        ("k", p.stiffness, truth.stiffness),
        ("d_M", p.motor_damping, truth.motor_damping),
        ("d_L", p.load_damping, truth.load_damping),
        ("C_f", p.coulomb_friction, truth.coulomb_friction),
        ("μK_T", p.efficiency * p.torque_constant, truth.torque_gain),
    ];
    let mut worst = 0.0f64;
    for (name, value, true_value) in pairs {
        let error = value / true_value - 1.0;
        println!(
            "{name}: {value:.5e} (truth {true_value:.5e}, {:+.2} %)",
            100.0 * error
        );
        worst = worst.max(error.abs());
    }
    assert!(worst < 0.02, "worst relative error {:.2} %", 100.0 * worst);
}

/// One case of the sweep with progress on stderr, chosen by name in `SINEW_INDEPENDENT_CASE`
/// (e.g. `stribeck_friction`; absent: the null case): prints every candidate scored and the
/// nominal and final parameters, to see why a case ends as it does, and checks the verdict
/// and the first effect named as the sweep does. `SINEW_INDEPENDENT_LAW`
/// (`smooth` or `stick_slip`) fixes the friction law instead of choosing it from the data;
/// `SINEW_INDEPENDENT_SEED` replaces the sweep's seed (1 + the case's index), e.g. to rerun a
/// case of the fresh-seed sweep.
#[test]
#[ignore = "one workflow run on a 30 s log"]
fn one_case_in_detail() {
    let wanted = std::env::var("SINEW_INDEPENDENT_CASE").unwrap_or_else(|_| "none".into());
    let (i, effect) = HiddenEffect::sweep()
        .into_iter()
        .enumerate()
        .find(|(_, e)| e.name() == wanted)
        .unwrap_or_else(|| panic!("no sweep case named {wanted:?}"));
    let seed = std::env::var("SINEW_INDEPENDENT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1 + i as u64);
    let log = log_of(effect, seed, 30.0);
    let mut options = DiagnoseOptions {
        progress: true,
        ..DiagnoseOptions::default()
    };
    if let Ok(law) = std::env::var("SINEW_INDEPENDENT_LAW") {
        let law = [FrictionLaw::Smooth, FrictionLaw::StickSlip]
            .into_iter()
            .find(|l| l.name() == law)
            .unwrap_or_else(|| panic!("no friction law named {law:?}"));
        options.friction_laws = vec![law];
    }
    let started = Instant::now();
    let diagnosis = diagnose(&log, &ScrewCableSea::paper(), &options).unwrap();
    let report = &diagnosis.report;
    println!(
        "{wanted}: {:?} in {:.1} s; held-out RMSE before {:?}, after {:?}; nominal floor {:?}, \
         final floor {:?}",
        report.verdict,
        started.elapsed().as_secs_f64(),
        report.rmse_before,
        report.rmse_after,
        report.nominal_noise_floor,
        report.noise_floor
    );
    for c in &report.candidates {
        println!(
            "step {} {} ({}): profile gain {:.1} %, ΔBIC {:.1}, held-out gain {:.1} %, {:?}; {:?}",
            c.step,
            c.name,
            c.shape,
            100.0 * c.profile_gain,
            c.criterion_gain,
            100.0 * c.heldout_improvement,
            c.rejection,
            c.parameters
        );
    }
    println!("nominal {:?}", report.nominal_parameters);
    println!("final {:?}", report.final_parameters);
    let (want_verdict, want_first) = expected(effect);
    let first = report.effects.first().map_or("-", |e| e.name);
    assert_eq!(
        (report.verdict, first),
        (want_verdict, want_first),
        "{wanted}"
    );
}
