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
/// sampled every `dt` s with `substeps` RK4 sub-steps per interval, outputs `output(x)`
/// rounded to `steps`.
fn log_of<P: ContinuousDynamics<4, NU>, const NU: usize>(
    plant: &P,
    x0: SVector<f64, 4>,
    inputs: &[SVector<f64, NU>],
    (dt, substeps): (f64, usize),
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
        for _ in 0..substeps {
            x = rk4(|x| plant.derivative(x, u), &x, dt / substeps as f64);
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

/// Six 0.6 s logs at 1 kHz of the plant `plant_of(load)` (a known load on every other log),
/// each from rest at the linear spring's static deflection: motor encoder 2^14 counts on the
/// motor shaft (referred to the joint: /N), joint encoder 2^17 counts.
fn stiff_sea_logs<P: ContinuousDynamics<4, 1>>(plant_of: impl Fn(f64) -> P) -> Vec<SignalLog> {
    let truth_model = StiffSea::preset();
    let truth = StiffSeaModel::new(truth_model).theta();
    let dt = 1e-3;
    let n = 600;
    let steps = [
        encoder(16384.0) / truth_model.parameters.reduction,
        encoder(131072.0),
    ];
    // Short logs from rest: over a long log a resonance 10 % off drifts by whole periods and
    // the output error has local minima; six 0.6 s logs keep it convex enough from 20 % off.
    (0..6)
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
            let plant = plant_of(load);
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
                (dt, 2),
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
        .collect()
}

/// The stiff SEA's fit from `start`: first on the logs' first 0.15 s (under five periods of
/// the resonance, so 10 % off in frequency is still inside the basin), then on the whole logs.
fn fit_stiff_sea(model: &StiffSeaModel, logs: &[SignalLog], start: &[f64]) -> GenericFit {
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
    let head = fit_model(model, &heads, start, &options()).unwrap();
    println!(
        "stiff SEA, first 0.15 s: {} iterations, {:?}",
        head.iterations,
        head.theta()
    );
    fit_model(model, logs, &head.theta(), &options()).unwrap()
}

#[test]
fn the_stiff_sea_is_identified_from_simulated_logs_within_2_percent() {
    let truth_model = StiffSea::preset();
    let model = StiffSeaModel::new(truth_model);
    let truth = model.theta();
    let logs = stiff_sea_logs(|load| {
        let mut plant = truth_model;
        plant.external_torque = load;
        plant
    });
    let start = start_of(&truth);
    let fit = fit_stiff_sea(&model, &logs, &start);
    println!(
        "stiff SEA: {} iterations, converged {}, training MAE {:?}",
        fit.iterations,
        fit.converged,
        fit.training.iter().map(|s| s.mae).collect::<Vec<_>>()
    );
    assert_within_2_percent(&fit, &truth, "stiff SEA");
    let score = evaluate_model(&model, &fit.theta(), &logs).unwrap();
    assert!(
        score.iter().all(|s| s.mae < 2.0 * encoder(131072.0)),
        "{score:?}"
    );
}

/// The stiff SEA with a spring that hardens, τ_s = k_s·δ + k₃·δ³ + d_s·δ̇, written as a
/// physical cubic (independently of the effect library's parameterisation).
struct HardeningStiffSea {
    sea: StiffSea,
    cubic: f64,
}

impl ContinuousDynamics<4, 1> for HardeningStiffSea {
    fn derivative<S: sinew_dynamics::Scalar>(
        &self,
        x: &SVector<S, 4>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 4> {
        sinew_actuators::StiffSeaCoefficients::of(&self.sea)
            .derivative_with(x, u[0], |d| d * d * d * self.cubic)
    }
}

#[test]
fn the_stiff_sea_is_diagnosed_through_the_generic_workflow() {
    use sinew_identify::effects::EffectKind;
    use sinew_identify::generic_diagnose::{
        diagnose_model, ModelDiagnoseOptions, ModelDiagnosis, ModelVerdict,
    };
    let truth_model = StiffSea::preset();
    let nominal = StiffSeaModel::new(truth_model);
    let truth = nominal.theta();
    let diagnose = |logs: &[SignalLog]| -> ModelDiagnosis<StiffSeaModel> {
        // Identified from 20 % off, then diagnosed from the identified model.
        let fit = fit_stiff_sea(&nominal, logs, &start_of(&truth));
        let mut identified = nominal.clone();
        let p = &mut identified.base.parameters;
        let t = fit.theta();
        (
            p.motor_inertia,
            p.load_inertia,
            p.stiffness,
            p.spring_damping,
        ) = (t[0], t[1], t[2], t[3]);
        (p.motor_damping, p.load_damping, p.coulomb_friction) = (t[4], t[5], t[6]);
        p.link_mass = t[7] / (p.gravity * p.link_com_distance);
        let options = ModelDiagnoseOptions {
            fit: options(),
            head_seconds: Some(0.15),
            starts_per_parameter: 3,
            ..ModelDiagnoseOptions::default()
        };
        let d = diagnose_model(&identified, logs, &options).unwrap();
        println!(
            "stiff SEA diagnosis: {:?} {:?}; held-out MAE {:.3e} -> {:.3e} rad, floor {:.3e} rad",
            d.verdict,
            d.effects,
            d.nominal_heldout_mae_rad,
            d.final_heldout_mae_rad,
            d.quantisation_floor_rad
        );
        for c in &d.candidates {
            println!("  {c:?}");
        }
        d
    };
    let plain = |load: f64| {
        let mut plant = truth_model;
        plant.external_torque = load;
        plant
    };
    let null = diagnose(&stiff_sea_logs(plain));
    assert_eq!(null.verdict, ModelVerdict::NoMissingEffect);
    // 10 % stiffer at the spring's deflection under gravity.
    let reference = nominal.reference_deflection();
    let cubic = 0.1 * truth[2] / reference.powi(2);
    let logs = stiff_sea_logs(|load| HardeningStiffSea {
        sea: plain(load),
        cubic,
    });
    let d = diagnose(&logs);
    assert_eq!(d.verdict, ModelVerdict::EffectsFound);
    assert_eq!(d.effects.first(), Some(&EffectKind::HardeningSpring));
    let theta = &d.final_model.theta;
    let fitted = theta[8] * theta[2] / d.final_model.model.reference_deflection().powi(2);
    println!("stiff SEA k3 fitted {fitted:.4e} vs {cubic:.4e} N·m/rad³");
    assert!((fitted - cubic).abs() < 0.1 * cubic, "{fitted} vs {cubic}");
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
                (dt, 2),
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

#[test]
fn the_screw_cable_sea_is_identified_from_simulated_logs_within_2_percent() {
    use sinew_actuators::ScrewCableSea;
    use sinew_identify::model::ScrewCableModel;
    let truth_model = ScrewCableSea::paper();
    let model = ScrewCableModel::new(truth_model);
    let truth = model.theta();
    let (dt, n) = (1e-3, 1000);
    // The bench's 16-bit motor and 18-bit joint encoders.
    let steps = [encoder(65536.0), encoder(262144.0)];
    let logs: Vec<SignalLog> = (0..4)
        .map(|i| {
            // Current: a chirp through the joint's resonance (about 130 Hz) on a slow
            // multisine that moves the motor through its dry friction; a known load on every
            // other log.
            let chirp = Excitation::Chirp {
                amplitude: 1.5,
                start_frequency: 2.0 + i as f64,
                end_frequency: 180.0,
                duration: 1.0,
            }
            .sample(dt, n);
            let slow = Excitation::Multisine {
                amplitude: 4.0,
                frequencies: Excitation::log_frequencies(0.7 + 0.3 * i as f64, 10.0, 5),
            }
            .sample(dt, n);
            let load = if i % 2 == 1 { 1.5 } else { 0.0 };
            let mut plant = truth_model;
            plant.external_torque = load;
            let inputs: Vec<SVector<f64, 1>> = chirp
                .iter()
                .zip(&slow)
                .map(|(c, s)| SVector::from([c + s]))
                .collect();
            // At rest: the spring holds the load.
            let q0 = -load / truth[2];
            let x0 = SVector::from([0.0, 0.0, q0, 0.0]);
            let (t, y, file) = log_of(
                &plant,
                x0,
                &inputs,
                // Twenty sub-steps per sample: accurate at the 130 Hz resonance, unlike the
                // model's eight (the fit meets a truth integrated otherwise).
                (dt, 20),
                |x| vec![x[0], x[2]],
                &steps,
                &format!("screw_cable_{i}"),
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
    let heads: Vec<SignalLog> = logs.iter().map(|l| l.head(0.15)).collect();
    let head = fit_model(&model, &heads, &start_of(&truth), &options()).unwrap();
    let fit = fit_model(&model, &logs, &head.theta(), &options()).unwrap();
    println!(
        "screw-cable: {} + {} iterations, training MAE {:?}",
        head.iterations,
        fit.iterations,
        fit.training.iter().map(|s| s.mae).collect::<Vec<_>>()
    );
    assert_within_2_percent(&fit, &truth, "screw-cable");
    let sea = model.model_at(&fit.theta()).unwrap();
    assert!((sea.parameters.stiffness - truth[2]).abs() < 0.02 * truth[2]);
}
