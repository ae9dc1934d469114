//! Position control of a series-elastic actuator with the two-rate scheme of the paper
//! (§3.3, Fig. 8–10): a DDP running as MPC at 1 kHz publishes u*, x* and the Riccati gains; the
//! feedback law at 5 kHz computes the current from a Kalman estimate of the encoders. A step
//! from 0 to 0.5 rad, on the ideal plant with feedforward + feedback, and on a plant whose
//! parameters are biased by up to ±50 % (seeded) with feedforward only, feedback only, both.
//!
//!     cargo run --release --example position_control -- --out out/position_control
//!
//! Writes `<run>.csv`, `position.svg`, `current.svg` and `summary.json` to `--out`.

use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use serde::Serialize;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::StiffSea;
use sinew::costs::StepReference;
use sinew::ddp::Mpc;
use sinew::dynamics::Linearization;
use sinew::executor::{
    ComputeDelay, Estimator, Executor, ExecutorConfig, ExternalTorqueInput, FeedbackLaw,
    PolicyTerms, SafeMode, SimBackend, SimConfig,
};
use sinew::prelude::*;
use sinew::report::{self, Series, XAxis};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Actuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
}

/// Two-rate MPC position step on a simulated actuator.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/position_control")]
    out: PathBuf,
    /// Actuator model.
    #[arg(long, value_enum, default_value_t = Actuator::ScrewCable)]
    actuator: Actuator,
    /// Step size (rad).
    #[arg(long, default_value_t = 0.5)]
    step: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.0)]
    duration: f64,
    /// Largest relative parameter bias of the biased plant (0.5 = ±50 %).
    #[arg(long, default_value_t = 0.5)]
    bias: f64,
    /// Seed of the parameter bias and of the sensor noise.
    #[arg(long, default_value_t = 7)]
    seed: u64,
}

const MPC_DT: f64 = 1e-3; // s
const HORIZON: usize = 100; // knots: 0.1 s
const STEP_TIME: f64 = 0.05; // s

#[derive(Serialize)]
struct RunSummary {
    name: String,
    rise_time_s: f64,
    settling_time_s: f64,
    overshoot_pct: f64,
    steady_state_error_rad: f64,
    integrated_abs_error_rad_s: f64,
    peak_current_a: f64,
    mpc_tick_us_mean: f64,
    mpc_tick_us_p99: f64,
    safe_commands: u64,
    mpc_errors: usize,
}

/// A uniform factor in [1 − bias, 1 + bias] from a seeded stream.
struct Bias(u64, f64);
impl Bias {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        1.0 + self.1 * (2.0 * unit - 1.0)
    }
}

fn biased_screw_cable(nominal: &ScrewCableSea, bias: &mut Bias) -> ScrewCableSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    for value in [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ] {
        *value *= bias.next();
    }
    m
}

fn biased_stiff_sea(nominal: &StiffSea, bias: &mut Bias) -> StiffSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    for value in [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.spring_damping,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ] {
        *value *= bias.next();
    }
    m
}

/// Continuous A_c, B_c at rest by AD: an explicit-Euler step of 1 s is x + ẋ.
fn continuous_linearization<M: ContinuousDynamics<4, 1>>(
    model: M,
) -> (SMatrix<f64, 4, 4>, SVector<f64, 4>) {
    let mut lin = Linearization::default();
    Discretized::new(model, ExplicitEuler, 1.0).linearize(
        &SVector::zeros(),
        &SVector::zeros(),
        &mut lin,
    );
    (
        lin.f_x - SMatrix::<f64, 4, 4>::identity(),
        lin.f_u.column(0).into_owned(),
    )
}

struct Trace {
    time: Vec<f64>,
    q: Vec<f64>,
    q_hat: Vec<f64>,
    current: Vec<f64>,
}

#[allow(clippy::too_many_arguments)]
fn run<M>(
    name: &str,
    nominal: M,
    estimator_model: M,
    plant: M,
    reduction: f64,
    stiffness: f64,
    current_limit: f64,
    terms: PolicyTerms,
    args: &Args,
) -> Result<(RunSummary, Trace), Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let step_knot = (STEP_TIME / MPC_DT).round() as usize;
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([args.step]),
        step_knot,
    };
    let task = OutputTracking {
        horizon: HORIZON,
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2 / (reduction * reduction), 0.0, 1e2]),
        },
        knot_offset: 0,
    };
    // RK4 at 1 ms in 4 sub-steps: the smooth friction is stiff (REFERENCE §1).
    let dynamics = Discretized::new(nominal, Rk4, MPC_DT).with_substeps(4);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([current_limit])));
    let mpc = Mpc::new(problem, MPC_DT, Options::default(), 2)?;

    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let (a_c, b_c) = continuous_linearization(estimator_model);
    let encoder_variance = |counts: u32| (std::f64::consts::TAU / counts as f64).powi(2) / 12.0;
    let estimator = Estimator::from_continuous(
        a_c,
        b_c,
        1.0 / 5000.0,
        SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        SMatrix::from_diagonal(&SVector::from([
            encoder_variance(sim.motor_encoder_counts),
            encoder_variance(sim.joint_encoder_counts),
        ])),
    )?
    .with_spring(reduction, stiffness)?;
    let law = FeedbackLaw::<4, 1, HORIZON>::symmetric(
        SVector::from([current_limit]),
        SafeMode::ZeroCurrent,
    )?;
    let backend = SimBackend::new(plant, sim);
    let config = ExecutorConfig {
        terms,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, estimator, backend, config)?;

    let mut trace = Trace {
        time: Vec::new(),
        q: Vec::new(),
        q_hat: Vec::new(),
        current: Vec::new(),
    };
    let stats = executor.run_simulated(args.duration, |sample, backend| {
        trace.time.push(sample.time);
        trace.q.push(backend.true_state()[2]);
        trace.q_hat.push(sample.estimate[2]);
        trace.current.push(sample.current);
    })?;

    // Step metrics on the true joint angle.
    let target = args.step;
    let after: Vec<(f64, f64)> = trace
        .time
        .iter()
        .zip(&trace.q)
        .filter(|(t, _)| **t >= STEP_TIME)
        .map(|(t, q)| (*t, *q))
        .collect();
    let first_time = |level: f64| {
        after
            .iter()
            .find(|(_, q)| *q >= level * target)
            .map_or(f64::NAN, |(t, _)| *t)
    };
    let rise = first_time(0.9) - first_time(0.1);
    let band = 0.02 * target.abs();
    let settling = after
        .iter()
        .rposition(|(_, q)| (q - target).abs() > band)
        .map_or(0.0, |i| {
            after.get(i + 1).map_or(f64::NAN, |p| p.0 - STEP_TIME)
        });
    let peak = after
        .iter()
        .map(|(_, q)| *q)
        .fold(f64::NEG_INFINITY, f64::max);
    let tail = &after[after.len() * 9 / 10..];
    let steady = tail.iter().map(|(_, q)| (q - target).abs()).sum::<f64>() / tail.len() as f64;
    let dt = 1.0 / 5000.0;
    let iae = after
        .iter()
        .map(|(_, q)| (q - target).abs() * dt)
        .sum::<f64>();
    let mut ticks: Vec<f64> = stats.mpc_compute_s.iter().map(|s| s * 1e6).collect();
    ticks.sort_by(f64::total_cmp);
    let summary = RunSummary {
        name: name.to_string(),
        rise_time_s: rise,
        settling_time_s: settling,
        overshoot_pct: 100.0 * ((peak - target) / target).max(0.0),
        steady_state_error_rad: steady,
        integrated_abs_error_rad_s: iae,
        peak_current_a: trace.current.iter().fold(0.0, |m, i| m.max(i.abs())),
        mpc_tick_us_mean: ticks.iter().sum::<f64>() / ticks.len() as f64,
        mpc_tick_us_p99: ticks[((ticks.len() as f64 * 0.99) as usize).min(ticks.len() - 1)],
        safe_commands: stats.safe_commands,
        mpc_errors: stats.mpc_errors,
    };
    Ok((summary, trace))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut bias = Bias(args.seed, args.bias);
    let runs = [
        ("ideal_ff_fb", false, PolicyTerms::BOTH),
        (
            "biased_ff",
            true,
            PolicyTerms {
                feedforward: true,
                feedback: false,
            },
        ),
        (
            "biased_fb",
            true,
            PolicyTerms {
                feedforward: false,
                feedback: true,
            },
        ),
        ("biased_ff_fb", true, PolicyTerms::BOTH),
    ];
    let mut results = Vec::new();
    match args.actuator {
        Actuator::ScrewCable => {
            let nominal = ScrewCableSea::paper();
            let biased = biased_screw_cable(&nominal, &mut bias);
            let mut linear = nominal;
            linear.parameters.coulomb_friction = 0.0; // the estimator's linear model: friction as noise
            let p = nominal.parameters;
            for (name, use_bias, terms) in runs {
                let plant = if use_bias { biased } else { nominal };
                results.push(run(
                    name,
                    nominal,
                    linear,
                    plant,
                    p.reduction,
                    p.stiffness,
                    p.current_limit,
                    terms,
                    &args,
                )?);
            }
        }
        Actuator::StiffSea => {
            let nominal = StiffSea::preset();
            let biased = biased_stiff_sea(&nominal, &mut bias);
            let mut linear = nominal;
            linear.parameters.coulomb_friction = 0.0;
            let p = nominal.parameters;
            for (name, use_bias, terms) in runs {
                let plant = if use_bias { biased } else { nominal };
                results.push(run(
                    name,
                    nominal,
                    linear,
                    plant,
                    p.reduction,
                    p.stiffness,
                    p.current_limit,
                    terms,
                    &args,
                )?);
            }
        }
    }

    report::create_dir(&args.out)?;
    println!(
        "{:?} actuator, step 0 → {} rad at t = {STEP_TIME} s, plant bias up to ±{:.0} % (seed {}):",
        args.actuator,
        args.step,
        100.0 * args.bias,
        args.seed
    );
    for (s, trace) in &results {
        println!(
            "  {:13} rise {:6.3} s  settle {:6.3} s  overshoot {:5.1} %  steady error {:.2e} rad  IAE {:.4} rad·s  peak {:5.2} A  MPC tick {:5.0} µs (p99 {:5.0})",
            s.name, s.rise_time_s, s.settling_time_s, s.overshoot_pct, s.steady_state_error_rad, s.integrated_abs_error_rad_s, s.peak_current_a, s.mpc_tick_us_mean, s.mpc_tick_us_p99
        );
        let rows: Vec<Vec<f64>> = (0..trace.time.len())
            .map(|k| {
                let reference = if trace.time[k] >= STEP_TIME {
                    args.step
                } else {
                    0.0
                };
                vec![
                    trace.time[k],
                    trace.q[k],
                    trace.q_hat[k],
                    reference,
                    trace.current[k],
                ]
            })
            .collect();
        report::write_csv(
            &args.out.join(format!("{}.csv", s.name)),
            &["t", "q", "q_hat", "q_ref", "current"],
            &rows,
        )?;
    }
    let q_curves: Vec<Vec<(f64, f64)>> = results
        .iter()
        .map(|(_, tr)| tr.time.iter().copied().zip(tr.q.iter().copied()).collect())
        .collect();
    let i_curves: Vec<Vec<(f64, f64)>> = results
        .iter()
        .map(|(_, tr)| {
            tr.time
                .iter()
                .copied()
                .zip(tr.current.iter().copied())
                .collect()
        })
        .collect();
    let reference: Vec<(f64, f64)> = results[0]
        .1
        .time
        .iter()
        .map(|&t| (t, if t >= STEP_TIME { args.step } else { 0.0 }))
        .collect();
    let mut q_series: Vec<Series<'_>> = results
        .iter()
        .zip(&q_curves)
        .map(|((s, _), c)| Series {
            name: &s.name,
            points: c,
        })
        .collect();
    q_series.push(Series {
        name: "reference",
        points: &reference,
    });
    report::line_plot(
        &args.out.join("position.svg"),
        "Position step (true joint angle)",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &q_series,
    )?;
    let i_series: Vec<Series<'_>> = results
        .iter()
        .zip(&i_curves)
        .map(|((s, _), c)| Series {
            name: &s.name,
            points: c,
        })
        .collect();
    report::line_plot(
        &args.out.join("current.svg"),
        "Motor current",
        "t (s)",
        "i (A)",
        XAxis::Linear,
        &i_series,
    )?;
    let runs: Vec<&RunSummary> = results.iter().map(|(s, _)| s).collect();
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "actuator": format!("{:?}", args.actuator),
            "step_rad": args.step,
            "bias": args.bias,
            "seed": args.seed,
            "mpc": {"rate_hz": 1000, "horizon_knots": HORIZON, "dt_s": MPC_DT, "iterations_per_update": 2},
            "feedback_rate_hz": 5000,
            "runs": runs,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
