//! The built-in actuators through the generic fit: logs simulated by each actuator's own
//! dynamics ([`ContinuousDynamics::derivative`] with the true parameters, RK4 with the logs'
//! zero-order hold), quantised by encoders; the fit of its `Parametric` model starts 20 %
//! off and must recover every free parameter within 2 %.

use std::path::PathBuf;

use nalgebra::SVector;
use sinew_actuators::{McKibbenPair, StiffSea};
use sinew_dynamics::ContinuousDynamics;
use sinew_identify::generic_fit::{evaluate_model, fit_model, GenericFit, GenericFitOptions};
use sinew_identify::model::{rk4, McKibbenModel, StiffSeaModel};
use sinew_identify::named_log::SignalLog;
use sinew_identify::Excitation;

/// A log of `plant` driven by `inputs` (one vector per sample, held over each interval),
/// sampled every `dt` s with two RK4 sub-steps, outputs `output(x)` rounded to `steps`.
fn log_of<P: ContinuousDynamics<4, NU>, const NU: usize>(
    plant: &P,
    x0: SVector<f64, 4>,
    inputs: &[SVector<f64, NU>],
    dt: f64,
    output: impl Fn(&SVector<f64, 4>) -> Vec<f64>,
    steps: &[f64],
    name: &str,
) -> (Vec<f64>, Vec<Vec<f64>>, PathBuf) {
    let mut x = x0;
    let mut t = Vec::with_capacity(inputs.len());
    let mut y = Vec::with_capacity(inputs.len());
    for (k, u) in inputs.iter().enumerate() {
        t.push(k as f64 * dt);
        y.push(
            output(&x)
                .iter()
                .zip(steps)
                .map(|(v, s)| (v / s).round() * s)
                .collect(),
        );
        for _ in 0..2 {
            x = rk4(|x| plant.derivative(x, u), &x, 0.5 * dt);
        }
    }
    (t, y, PathBuf::from(format!("{name}.csv")))
}

/// The start: every free parameter 20 % off, alternately above and below.
fn start_of(truth: &[f64]) -> Vec<f64> {
    truth
        .iter()
        .enumerate()
        .map(|(i, v)| v * if i % 2 == 0 { 1.2 } else { 0.8 })
        .collect()
}

fn assert_within_2_percent(fit: &GenericFit, truth: &[f64], label: &str) {
    for (p, &truth) in fit.parameters.iter().zip(truth) {
        let error = (p.value - truth).abs() / truth.abs();
        println!(
            "{label} {}: {:.6e} vs {truth:.6e} {} ({:+.3} %)",
            p.info.name,
            p.value,
            p.info.unit,
            100.0 * (p.value - truth) / truth
        );
        assert!(
            error < 0.02,
            "{label} {}: {} vs {truth} ({:.2} %), {} iterations",
            p.info.name,
            p.value,
            100.0 * error,
            fit.iterations
        );
    }
}

/// Tighter than the default: the logs are exact up to quantisation.
fn options() -> GenericFitOptions {
    GenericFitOptions {
        max_iterations: 200,
        tolerance: 1e-10,
        ..GenericFitOptions::default()
    }
}

/// Encoder step (rad) of `counts` per revolution.
fn encoder(counts: f64) -> f64 {
    std::f64::consts::TAU / counts
}

#[test]
fn the_stiff_sea_is_identified_from_simulated_logs_within_2_percent() {
    let truth_model = StiffSea::preset();
    let model = StiffSeaModel::new(truth_model);
    let truth = model.theta();
    let dt = 1e-3;
    let n = 600;
    // Motor encoder 2^14 counts on the motor shaft (referred to the joint: /N), joint encoder
    // 2^17 counts.
    let steps = [
        encoder(16384.0) / truth_model.parameters.reduction,
        encoder(131072.0),
    ];
    // Short logs from rest: over a long log a resonance 10 % off drifts by whole periods and
    // the output error has local minima; six 0.6 s logs keep it convex enough from 20 % off.
    let logs: Vec<SignalLog> = (0..6)
        .map(|i| {
            // Current: a chirp through the spring resonance (31.5 Hz free-free) on a slow
            // multisine that swings the pendulum; a known load on every other log.
            let chirp = Excitation::Chirp {
                amplitude: 0.3,
                start_frequency: 2.0 + i as f64,
                end_frequency: 60.0,
                duration: 0.6,
            }
            .sample(dt, n);
            let slow = Excitation::Multisine {
                amplitude: 0.6,
                frequencies: Excitation::log_frequencies(0.5 + 0.2 * i as f64, 8.0, 5),
            }
            .sample(dt, n);
            let load = if i % 2 == 1 { 3.0 } else { 0.0 };
            let mut plant = truth_model;
            plant.external_torque = load;
            let sign = if i % 3 == 0 { -1.0 } else { 1.0 };
            let inputs: Vec<SVector<f64, 1>> = chirp
                .iter()
                .zip(&slow)
                .map(|(c, s)| SVector::from([c + sign * s]))
                .collect();
            let reduction = truth_model.parameters.reduction;
            // At rest under gravity and the load at q0: spring deflection balances them.
            let q0 = 0.3 * i as f64 - 0.6;
            let deflection = (truth[7] * f64::sin(q0) - load) / truth[2];
            let x0 = SVector::from([(q0 + deflection) * reduction, 0.0, q0, 0.0]);
            let (t, y, file) = log_of(
                &plant,
                x0,
                &inputs,
                dt,
                |x| vec![x[0] / reduction, x[2]],
                &steps,
                &format!("stiff_sea_{i}"),
            );
            SignalLog {
                file,
                t,
                u: inputs.iter().map(|u| vec![u[0], load]).collect(),
                y,
                constants: vec![],
            }
        })
        .collect();
    let start = start_of(&truth);
    // Continuation: fit the first 0.15 s of every log (under five periods of the resonance,
    // so 10 % off in frequency is still inside the basin), then the whole logs from there.
    let heads: Vec<SignalLog> = logs
        .iter()
        .map(|log| SignalLog {
            file: log.file.clone(),
            t: log.t[..150].to_vec(),
            u: log.u[..150].to_vec(),
            y: log.y[..150].to_vec(),
            constants: vec![],
        })
        .collect();
    let head = fit_model(&model, &heads, &start, &options()).unwrap();
    println!(
        "stiff SEA, first 0.15 s: {} iterations, {:?}",
        head.iterations,
        head.theta()
    );
    let fit = fit_model(&model, &logs, &head.theta(), &options()).unwrap();
    println!(
        "stiff SEA: {} iterations, converged {}, training MAE {:?}",
        fit.iterations,
        fit.converged,
        fit.training.iter().map(|s| s.mae).collect::<Vec<_>>()
    );
    assert_within_2_percent(&fit, &truth, "stiff SEA");
    let score = evaluate_model(&model, &fit.theta(), &logs).unwrap();
    assert!(score.iter().all(|s| s.mae < 2.0 * steps[1]), "{score:?}");
}

#[test]
fn the_mckibben_pair_is_identified_from_simulated_logs_within_2_percent() {
    let truth_model = McKibbenPair::preset();
    let model = McKibbenModel::new(truth_model);
    let truth = model.theta();
    let dt = 2e-3;
    let n = 3000;
    let steps = [encoder(16384.0)];
    let base = 0.25e6;
    let logs: Vec<SignalLog> = (0..2)
        .map(|i| {
            // Differential and common-mode multisines on the pressure references, 0.05–4 Hz,
            // inside [0, P_max].
            let differential = Excitation::Multisine {
                amplitude: 0.12e6,
                frequencies: Excitation::log_frequencies(0.05 + 0.02 * i as f64, 4.0, 10),
            }
            .sample(dt, n);
            let common = Excitation::Multisine {
                amplitude: 0.08e6,
                frequencies: Excitation::log_frequencies(0.07, 3.0 - i as f64, 7),
            }
            .sample(dt, n);
            let inputs: Vec<SVector<f64, 2>> = differential
                .iter()
                .zip(&common)
                .map(|(d, c)| {
                    let (agonist, antagonist) = (base + c + d, base + c - d);
                    SVector::from([
                        agonist.clamp(0.0, truth_model.pressure_limit()),
                        antagonist.clamp(0.0, truth_model.pressure_limit()),
                    ])
                })
                .collect();
            let theta0 = 1.2 + 0.4 * i as f64;
            let x0 = SVector::from([theta0, 0.0, inputs[0][0], inputs[0][1]]);
            let (t, y, file) = log_of(
                &truth_model,
                x0,
                &inputs,
                dt,
                |x| vec![x[0]],
                &steps,
                &format!("mckibben_{i}"),
            );
            SignalLog {
                file,
                t,
                u: inputs.iter().map(|u| vec![u[0], u[1]]).collect(),
                y,
                constants: vec![],
            }
        })
        .collect();
    let start = start_of(&truth);
    let fit = fit_model(&model, &logs, &start, &options()).unwrap();
    println!(
        "McKibben pair: {} iterations, converged {}, training MAE {:?}",
        fit.iterations,
        fit.converged,
        fit.training.iter().map(|s| s.mae).collect::<Vec<_>>()
    );
    assert_within_2_percent(&fit, &truth, "McKibben pair");
}
