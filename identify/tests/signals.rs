//! Excitation signals against their defining properties, and the synthetic bench.

use std::f64::consts::PI;

use sinew_actuators::effects::CurrentLag;
use sinew_actuators::{Effects, ScrewCableSea};
use sinew_identify::{prbs_period, simulate_bench, BenchConfig, BenchError, Excitation, Pid};

#[test]
fn prbs_registers_are_maximum_length_and_balanced() {
    for order in 3..=16u32 {
        let bits = prbs_period(order);
        let n = (1usize << order) - 1;
        assert_eq!(bits.len(), n);
        // Balance: 2^(order−1) ones in a period.
        let ones = bits.iter().filter(|b| **b).count();
        assert_eq!(ones, 1 << (order - 1), "order {order}");
        // Two-valued autocorrelation of the ±1 sequence: N at lag 0, −1 at every other lag
        // (a property of m-sequences only). Checked on a few lags for the long ones.
        let s: Vec<i64> = bits.iter().map(|&b| if b { 1 } else { -1 }).collect();
        for lag in (1..n).step_by((n / 50).max(1)) {
            let c: i64 = (0..n).map(|i| s[i] * s[(i + lag) % n]).sum();
            assert_eq!(c, -1, "order {order}, lag {lag}");
        }
    }
}

#[test]
fn sampled_prbs_equals_pointwise_values() {
    let prbs = Excitation::Prbs {
        amplitude: 0.3,
        bit_period: 0.0025,
        order: 7,
    };
    let sampled = prbs.sample(1e-3, 400);
    for (k, v) in sampled.iter().enumerate() {
        assert_eq!(*v, prbs.value(k as f64 * 1e-3));
        assert_eq!(v.abs(), 0.3);
    }
}

#[test]
fn schroeder_multisine_has_its_lines_and_a_low_crest_factor() {
    // Frequencies on a 1 Hz grid: over 1 s the components are orthogonal.
    let frequencies: Vec<f64> = (1..=20).map(|k| 3.0 * k as f64).collect();
    let amplitude = 2.0;
    let signal = Excitation::Multisine {
        amplitude,
        frequencies: frequencies.clone(),
    };
    let n = 100_000;
    let dt = 1.0 / n as f64;
    let x = signal.sample(dt, n);
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    assert!((rms - amplitude / 2f64.sqrt()).abs() < 1e-9, "rms {rms}");
    // Each line has amplitude a/√K (Fourier coefficient over one period).
    for f in &frequencies {
        let (mut c, mut s) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let phase = 2.0 * PI * f * k as f64 * dt;
            c += v * phase.cos() * 2.0 / n as f64;
            s += v * phase.sin() * 2.0 / n as f64;
        }
        assert!((c.hypot(s) - amplitude / 20f64.sqrt()).abs() < 1e-9);
    }
    // Schroeder phases: crest factor well below that of zero phases (√(2K) = 6.3 here).
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak / rms < 2.5, "crest factor {}", peak / rms);
}

#[test]
fn chirp_sweeps_its_band_and_plateaus_hold_their_speeds() {
    let chirp = Excitation::Chirp {
        amplitude: 1.0,
        start_frequency: 1.0,
        end_frequency: 21.0,
        duration: 2.0,
    };
    let x = chirp.sample(1e-5, 200_000);
    // Zero crossings: twice the number of cycles, ∫f dt = (1 + 21)/2 · 2 = 22.
    let crossings = x
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    assert!((crossings as i64 - 44).abs() <= 1, "{crossings}");

    let plateaus = Excitation::SpeedPlateaus {
        speeds: vec![0.1, 0.4],
        plateau: 0.5,
    };
    for (t, speed) in [
        (0.25, 0.1),
        (0.75, -0.1),
        (1.25, 0.4),
        (1.75, -0.4),
        (2.25, 0.1),
    ] {
        let slope = (plateaus.value(t + 1e-4) - plateaus.value(t - 1e-4)) / 2e-4;
        assert!((slope - speed).abs() < 1e-9, "t {t}: {slope}");
    }
    assert!(plateaus.value(2.0).abs() < 1e-12); // back at the start after a cycle
}

#[test]
fn the_bench_tracks_its_reference_quantises_and_is_deterministic() {
    let sea = ScrewCableSea::paper();
    let config = BenchConfig {
        duration: 2.0,
        reference: Excitation::Chirp {
            amplitude: 0.1,
            start_frequency: 0.2,
            end_frequency: 0.5,
            duration: 2.0,
        },
        external_torque: None,
        ..BenchConfig::default()
    };
    let log = simulate_bench(&sea, &config).unwrap();
    assert!(log.tau_ext.is_none());
    // Encoder quantisation: every angle is a whole number of counts.
    for (theta, q) in log.theta_m.iter().zip(&log.q) {
        let counts = theta / (2.0 * PI / config.motor_encoder_counts as f64);
        assert!((counts - counts.round()).abs() < 1e-6);
        let counts = q / (2.0 * PI / config.joint_encoder_counts as f64);
        assert!((counts - counts.round()).abs() < 1e-6);
    }
    // The low-gain PID lags (it must build up ~2.1 A against the motor's dry friction,
    // C_f/(μK_T)), but follows: past the start, q goes where the reference went.
    let lagging = (500..log.len())
        .map(|k| (log.q[k] - config.reference.value(log.t[k])).abs())
        .fold(0.0, f64::max);
    assert!(lagging > 0.01, "a low-gain bench lags: {lagging} rad");
    let peak = log.q.iter().fold(0.0f64, |m, q| m.max(*q));
    assert!(
        (peak - 0.1).abs() < 0.01,
        "peak {peak} rad for a 0.1 rad reference"
    );
    // A stiff PID on the same plant tracks to 2 % of the amplitude.
    let stiff = BenchConfig {
        pid: Pid {
            proportional: 3000.0,
            integral: 30000.0,
            derivative: 10.0,
            derivative_filter: 1e-3,
        },
        ..config.clone()
    };
    let tight = simulate_bench(&sea, &stiff).unwrap();
    let worst = (500..tight.len())
        .map(|k| (tight.q[k] - config.reference.value(tight.t[k])).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "tracking error {worst} rad");
    // The noise is seeded: same seed, same log; another seed, another current.
    assert_eq!(simulate_bench(&sea, &config).unwrap(), log);
    let other = simulate_bench(
        &sea,
        &BenchConfig {
            seed: 2,
            ..config.clone()
        },
    )
    .unwrap();
    assert_ne!(other.current, log.current);
}

#[test]
fn a_current_lag_delays_the_motor() {
    // With a 5 ms current loop the motor starts later on a step: at 5 ms it has moved less.
    let step = BenchConfig {
        duration: 0.05,
        reference: Excitation::Prbs {
            amplitude: 0.05,
            bit_period: 1.0,
            order: 3,
        },
        external_torque: None,
        current_noise: 0.0,
        ..BenchConfig::default()
    };
    let plain = simulate_bench(&ScrewCableSea::paper(), &step).unwrap();
    let lagged = ScrewCableSea::paper()
        .with_effects(Effects {
            current_lag: Some(CurrentLag {
                time_constant: 5e-3,
            }),
            ..Effects::default()
        })
        .unwrap();
    let slow = simulate_bench(&lagged, &step).unwrap();
    assert!(plain.theta_m[5].abs() > 0.0);
    assert!(slow.theta_m[5].abs() < 0.5 * plain.theta_m[5].abs());
}

#[test]
fn bad_bench_settings_are_named() {
    let error = simulate_bench(
        &ScrewCableSea::paper(),
        &BenchConfig {
            sample_rate: -1.0,
            ..BenchConfig::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        error,
        BenchError::Invalid {
            field: "sample_rate",
            ..
        }
    ));
}
