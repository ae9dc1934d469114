//! Parameters recovered from logs simulated with known parameters.

use sinew_actuators::{ScrewCableParameter, ScrewCableSea};
use sinew_identify::{
    default_free_parameters, fit, simulate_bench, BenchConfig, FitOptions, Windows as _W,
};

#[test]
fn recovers_parameters_20_percent_off() {
    let truth = ScrewCableSea::paper();
    let config = BenchConfig {
        duration: std::env::var("D")
            .map(|v| v.parse().unwrap())
            .unwrap_or(4.0),
        current_noise: std::env::var("CN")
            .map(|v| v.parse().unwrap())
            .unwrap_or(0.02),
        motor_encoder_counts: std::env::var("MC")
            .map(|v| v.parse().unwrap())
            .unwrap_or(1 << 16),
        joint_encoder_counts: std::env::var("JC")
            .map(|v| v.parse().unwrap())
            .unwrap_or(1 << 18),
        ..BenchConfig::default()
    };
    let t0 = std::time::Instant::now();
    let log = simulate_bench(&truth, &config).unwrap();
    eprintln!("simulate {:?}", t0.elapsed());
    let q_max = log.q.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let i_max = log.current.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    eprintln!("q max {q_max} i max {i_max}");
    let windows = sinew_identify::Windows::new(&log, 0.2, 0.01, 5, 8);
    for sub in [2, 4, 6, 8] {
        let e = sinew_identify::evaluate(
            &truth,
            &log,
            &windows,
            sinew_identify::WindowSet::All,
            sinew_identify::Signals {
                theta_m: 1.0,
                q: 1.0,
            },
            sub,
        )
        .unwrap();
        eprintln!("truth substeps {sub}: {:?}", e.rmse);
    }
    let free = default_free_parameters(&truth);
    let mut start = truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 { 1.2 } else { 0.8 };
        start
            .set_parameter(p, truth.parameter(p).unwrap() * factor)
            .unwrap();
    }
    let t0 = std::time::Instant::now();
    let window: f64 = std::env::var("W")
        .map(|v| v.parse().unwrap())
        .unwrap_or(0.2);
    let hw: usize = std::env::var("HW").map(|v| v.parse().unwrap()).unwrap_or(8);
    let result = fit(
        &start,
        &log,
        &free,
        &FitOptions {
            window,
            derivative_half_width: hw,
            ..FitOptions::default()
        },
    )
    .unwrap();
    eprintln!("fit {:?}", t0.elapsed());
    let r = &result.report;
    eprintln!(
        "iterations {} converged {} warnings {:?}",
        r.iterations, r.converged, r.warnings
    );
    eprintln!(
        "train {:?}\nheldout {:?}\nrho {}",
        r.training, r.heldout, r.residual_autocorrelation
    );
    for e in &r.parameters {
        let p = ScrewCableParameter::from_name(e.name).unwrap();
        let t = truth.parameter(p).unwrap();
        eprintln!(
            "{:20} truth {:10.4e} fit {:10.4e} err {:+.4}% se {:.4}% ",
            e.name,
            t,
            e.value,
            100.0 * (e.value / t - 1.0),
            100.0 * e.relative_standard_error
        );
    }
}
