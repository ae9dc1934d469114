//! The performance target: a 30 s log at 1 kHz fitted (7 parameters from 20 % off the
//! paper preset, both Levenberg–Marquardt passes, covariance) in under 10 s on the 2-core
//! machine. Also the pieces: one residual evaluation and one Jacobian of the whole log.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use sinew_actuators::ScrewCableSea;
use sinew_identify::{
    default_free_parameters, evaluate, fit, simulate_bench, BenchConfig, FitOptions, Signals,
    WindowSet, Windows,
};

fn fit_30_seconds(c: &mut Criterion) {
    let truth = ScrewCableSea::paper();
    let log = simulate_bench(
        &truth,
        &BenchConfig {
            duration: 30.0,
            ..BenchConfig::default()
        },
    )
    .unwrap();
    assert_eq!(log.len(), 30_000);
    let free = default_free_parameters(&truth);
    let mut start = truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 { 1.2 } else { 0.8 };
        start
            .set_parameter(p, truth.parameter(p).unwrap() * factor)
            .unwrap();
    }
    let options = FitOptions::default();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(40));
    group.warm_up_time(Duration::from_secs(1));
    group.bench_function("fit_30s_1khz_7_parameters", |b| {
        b.iter(|| {
            let result = fit(&start, &log, &free, &options).unwrap();
            assert!(result.report.converged);
            result
        })
    });
    let windows = Windows::new(&log, options.window, 0.0, options.holdout_every, 4);
    let weights = Signals {
        theta_m: 1e-3,
        q: 1e-5,
    };
    group.bench_function("evaluate_30s_1khz", |b| {
        b.iter(|| evaluate(&truth, &log, &windows, WindowSet::All, weights, 6).unwrap())
    });
    group.finish();
}

criterion_group!(benches, fit_30_seconds);
criterion_main!(benches);
