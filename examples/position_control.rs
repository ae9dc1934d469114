//! Position control of a series-elastic actuator with the two-rate scheme of the paper
//! (§3.3, Fig. 8–10): a DDP running as MPC at 1 kHz publishes u*, x* and the Riccati gains; the
//! feedback law at 5 kHz computes the current from a Kalman estimate of the encoders; the plant
//! is integrated at 20 kHz with quantised encoders and current noise. A step from 0 to 0.5 rad,
//! on the ideal plant with feedforward + feedback, and on a plant whose parameters are biased by
//! up to ±50 % (seeded) with feedforward only, feedback only, and both.
//!
//!     cargo run --release --example position_control -- --out out/position_control
//!
//! With `--actuator mckibben` the plant is the antagonistic McKibben pair (x = [θ, θ̇, P₁, P₂],
//! u = the two pressure references in [0, P_max]): the step starts at rest at the pair's
//! equal-pressure angle 1.90 rad (held against gravity at 0.2 MPa mean pressure) and goes to
//! 1.90 rad + `--step`; the board estimates θ̇ and the pressures from the joint encoder and the
//! pressure sensors ([`McKibbenEstimator`](sinew::executor::McKibbenEstimator)), the MPC looks
//! 0.5 s ahead at 200 Hz. The `current` columns then hold P₁_ref (Pa) and `current2` P₂_ref.
//!
//! With `--backend can-udp:HOST:PORT` (or `can:IFACE`) the plant is a board behind the CAN FD
//! protocol, e.g. `sinew node --transport udp:HOST:PORT`: the board runs the feedback law, the
//! estimator and its own (unbiased preset) plant; one run `can_ff_fb`, q from the board's joint
//! encoder. Start a fresh node for each run.
//!
//! With `--actuator stiff-sea --backend mit-udp:HOST:PORT` the plant is an MIT-protocol motor,
//! e.g. `sinew node --protocol mit --actuator stiff-sea --transport udp:HOST:PORT`: the host
//! runs the MPC and the Kalman filter and sends each policy's stiff-joint projection as
//! impedance commands at 5 kHz (docs/mit_protocol.md); one run `mit_ff_fb`, q from the motor's
//! output encoder.
//!
//! Writes `<run>.csv`, `position.svg`, `current.svg` and `summary.json` to `--out`.

use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use serde::Serialize;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::{McKibbenPair, StiffSea};
use sinew::costs::StepReference;
use sinew::executor::{ExternalTorqueInput, PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;
use sinew_cli::report::{self, Series, XAxis};

use sinew::can::two_rate as can_two_rate;
use sinew::can::two_rate::BackendChoice;
use sinew::can::Clock;
use sinew::executor::two_rate::{self, Bias, HORIZON, MPC_DT};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Actuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
    /// The antagonistic McKibben pair preset (pressure-driven, 2 inputs).
    Mckibben,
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
    /// McKibben pair: offset-free MPC, the estimator's disturbance torque fed to the MPC's
    /// model (less offset on a biased plant, more overshoot).
    #[arg(long)]
    offset_free: bool,
    /// The plant: sim, can-udp:HOST:PORT or can:IFACE (a board behind the CAN FD protocol),
    /// mit-udp:HOST:PORT or mit:IFACE (an MIT-protocol motor; --actuator stiff-sea).
    #[arg(long, default_value = "sim")]
    backend: BackendChoice,
    /// With a CAN backend: lockstep (the host drives the board's clock) or realtime.
    #[arg(long, value_enum, default_value_t = BackendClock::Lockstep)]
    backend_clock: BackendClock,
    /// With a CAN backend: write the host's candump log of the link to this file.
    #[arg(long)]
    can_log: Option<PathBuf>,
    /// With a CAN backend: fraction of the host's knot frames dropped on purpose (0–1).
    #[arg(long, default_value_t = 0.0)]
    can_drop: f64,
    /// With a CAN backend: fraction of the host's knot frames sent after the next one (0–1).
    #[arg(long, default_value_t = 0.0)]
    can_reorder: f64,
    /// With a CAN backend: delay of the host's knot frames, in knot frames (3 per MPC tick).
    #[arg(long, default_value_t = 0)]
    can_delay: usize,
    /// SEA actuators: the MPC keeps the spring deflection |θm/R − q| within this (rad).
    #[arg(long, value_name = "RAD")]
    deflection_limit: Option<f64>,
    /// SEA actuators: the MPC keeps the motor speed |ωm| within this (rad/s, motor side).
    #[arg(long, value_name = "RAD_PER_S")]
    speed_limit: Option<f64>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum BackendClock {
    Lockstep,
    Realtime,
}

const STEP_TIME: f64 = 0.05; // s

#[derive(Serialize)]
struct RunSummary {
    name: String,
    rise_time_s: Option<f64>,
    settling_time_s: Option<f64>,
    overshoot_pct: f64,
    steady_state_error_rad: f64,
    integrated_abs_error_rad_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    peak_current_a: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    peak_pressure_mpa: Option<f64>,
    mpc_tick_us_mean: f64,
    mpc_tick_us_p99: f64,
    safe_commands: u64,
    mpc_errors: usize,
    /// Largest |θm/R − q| of the plant (rad; SEA actuators in simulation).
    #[serde(skip_serializing_if = "Option::is_none")]
    max_spring_deflection_rad: Option<f64>,
    /// Largest |ωm| of the plant (rad/s; SEA actuators in simulation).
    #[serde(skip_serializing_if = "Option::is_none")]
    max_motor_speed_rad_s: Option<f64>,
}

struct Trace {
    time: Vec<f64>,
    q: Vec<f64>,
    q_hat: Vec<f64>,
    current: Vec<f64>,
    /// The second input (P₂_ref, Pa) of the McKibben pair; empty otherwise.
    current2: Vec<f64>,
}

/// The actuator-specific pieces of a run.
struct Actuated<M> {
    nominal: M,
    biased: M,
    linear: M,
    design: two_rate::Design,
}

fn run<M>(
    name: &str,
    a: &Actuated<M>,
    biased: bool,
    terms: PolicyTerms,
    args: &Args,
) -> Result<(RunSummary, Trace), Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([args.step]),
        step_knot: (STEP_TIME / MPC_DT).round() as usize,
    };
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([
                0.0,
                1e2 / (a.design.reduction * a.design.reduction),
                0.0,
                1e2,
            ]),
        },
    };
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let estimator = two_rate::estimator(a.linear, a.design.reduction, a.design.stiffness, &sim)?;
    let backend = SimBackend::new(if biased { a.biased } else { a.nominal }, sim);
    let mut trace = Trace {
        time: Vec::new(),
        q: Vec::new(),
        q_hat: Vec::new(),
        current: Vec::new(),
        current2: Vec::new(),
    };
    let mut can = can_two_rate::CanOptions {
        clock: match args.backend_clock {
            BackendClock::Lockstep => Clock::Lockstep,
            BackendClock::Realtime => Clock::FreeRunning,
        },
        log: args.can_log.as_deref(),
        ..can_two_rate::CanOptions::default()
    };
    can.faults.drop_fraction = args.can_drop;
    can.faults.reorder_fraction = args.can_reorder;
    can.faults.delay_frames = args.can_delay;
    can.faults.seed = args.seed;
    let limits = two_rate::StateLimits {
        reduction: a.design.reduction,
        deflection_rad: args.deflection_limit,
        motor_speed_rad_s: args.speed_limit,
    };
    let (mut max_deflection, mut max_speed) = (None::<f64>, None::<f64>);
    let stats = match &args.backend {
        BackendChoice::Mit(spec) => {
            if args.deflection_limit.is_some() || args.speed_limit.is_some() {
                return Err(
                    "--deflection-limit / --speed-limit are not available with --backend mit-udp"
                        .into(),
                );
            }
            can_two_rate::run_two_rate_mit(
                spec,
                can.clock,
                a.nominal,
                a.linear,
                a.design,
                task,
                terms,
                args.duration,
                |sample: &sinew::executor::Sample<4, 1>, q: f64| {
                    trace.time.push(sample.time);
                    trace.q.push(q);
                    trace.q_hat.push(sample.estimate[2]);
                    trace.current.push(sample.command[0]);
                },
            )?
        }
        _ => can_two_rate::run_two_rate_on_limited(
            &args.backend,
            &can,
            a.nominal,
            estimator,
            backend,
            task,
            a.design.current_limit,
            terms,
            args.duration,
            limits,
            |sample, q, truth| {
                trace.time.push(sample.time);
                trace.q.push(q);
                trace.q_hat.push(sample.estimate[2]);
                trace.current.push(sample.command[0]);
                if let Some(x) = truth {
                    let deflection = (x[0] / a.design.reduction - x[2]).abs();
                    max_deflection = Some(max_deflection.unwrap_or(0.0).max(deflection));
                    max_speed = Some(max_speed.unwrap_or(0.0).max(x[1].abs()));
                }
            },
        )?,
    };
    let m = two_rate::step_metrics(&trace.time, &trace.q, args.step, STEP_TIME);
    let (mean, p99) = two_rate::tick_times_us(&stats);
    let summary = RunSummary {
        name: name.to_string(),
        rise_time_s: m.rise_time_s,
        settling_time_s: m.settling_time_s,
        overshoot_pct: m.overshoot_pct,
        steady_state_error_rad: m.steady_state_error,
        integrated_abs_error_rad_s: m.integrated_abs_error,
        peak_current_a: Some(trace.current.iter().fold(0.0, |m, i| m.max(i.abs()))),
        peak_pressure_mpa: None,
        mpc_tick_us_mean: mean,
        mpc_tick_us_p99: p99,
        safe_commands: stats.safe_commands,
        mpc_errors: stats.mpc_errors,
        max_spring_deflection_rad: max_deflection,
        max_motor_speed_rad_s: max_speed,
    };
    Ok((summary, trace))
}

/// One McKibben run: the step from rest at 1.90 rad to 1.90 rad + `--step`.
fn run_mckibben(
    name: &str,
    nominal: McKibbenPair,
    plant: McKibbenPair,
    terms: PolicyTerms,
    args: &Args,
) -> Result<(RunSummary, Trace), Box<dyn std::error::Error>> {
    let start = two_rate::MCKIBBEN_REST_ANGLE;
    let reference = StepReference {
        before: SVector::from([start]),
        after: SVector::from([start + args.step]),
        step_knot: (STEP_TIME / two_rate::MCKIBBEN_MPC_DT).round() as usize,
    };
    // Both plants start at rest: the biased one held by its own pressures.
    let x0 = two_rate::mckibben_rest_state(&plant, start)?;
    let mut trace = Trace {
        time: Vec::new(),
        q: Vec::new(),
        q_hat: Vec::new(),
        current: Vec::new(),
        current2: Vec::new(),
    };
    let stats = two_rate::run_mckibben(
        nominal,
        plant,
        two_rate::mckibben_task(reference),
        terms,
        args.duration,
        x0,
        args.seed,
        args.offset_free,
        |sample, backend| {
            trace.time.push(sample.time);
            trace.q.push(backend.true_state()[0]);
            trace.q_hat.push(sample.estimate[0]);
            trace.current.push(sample.command[0]);
            trace.current2.push(sample.command[1]);
        },
    )?;
    let displacement: Vec<f64> = trace.q.iter().map(|q| q - start).collect();
    let m = two_rate::step_metrics(&trace.time, &displacement, args.step, STEP_TIME);
    let (mean, p99) = two_rate::tick_times_us(&stats);
    let peak = trace
        .current
        .iter()
        .chain(&trace.current2)
        .fold(0.0, |m: f64, p| m.max(p.abs()));
    let summary = RunSummary {
        name: name.to_string(),
        rise_time_s: m.rise_time_s,
        settling_time_s: m.settling_time_s,
        overshoot_pct: m.overshoot_pct,
        steady_state_error_rad: m.steady_state_error,
        integrated_abs_error_rad_s: m.integrated_abs_error,
        peak_current_a: None,
        peak_pressure_mpa: Some(peak * 1e-6),
        mpc_tick_us_mean: mean,
        mpc_tick_us_p99: p99,
        safe_commands: stats.safe_commands,
        mpc_errors: stats.mpc_errors,
        max_spring_deflection_rad: None,
        max_motor_speed_rad_s: None,
    };
    Ok((summary, trace))
}

fn all_runs<M>(
    a: &Actuated<M>,
    args: &Args,
) -> Result<Vec<(RunSummary, Trace)>, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let feedforward_only = PolicyTerms {
        feedforward: true,
        feedback: false,
    };
    let feedback_only = PolicyTerms {
        feedforward: false,
        feedback: true,
    };
    if let BackendChoice::Can(_) = args.backend {
        // The board has one plant: one run on it.
        return Ok(vec![run("can_ff_fb", a, false, PolicyTerms::BOTH, args)?]);
    }
    if let BackendChoice::Mit(_) = args.backend {
        return Ok(vec![run("mit_ff_fb", a, false, PolicyTerms::BOTH, args)?]);
    }
    Ok(vec![
        run("ideal_ff_fb", a, false, PolicyTerms::BOTH, args)?,
        run("biased_ff", a, true, feedforward_only, args)?,
        run("biased_fb", a, true, feedback_only, args)?,
        run("biased_ff_fb", a, true, PolicyTerms::BOTH, args)?,
    ])
}

/// The SEA `M`'s preset, biased plant and estimator model.
fn actuated<M: two_rate::TwoMassSea>(bias: &mut Bias) -> Actuated<M> {
    let nominal = M::preset_model();
    Actuated {
        nominal,
        biased: nominal.biased(bias),
        linear: nominal.linear(),
        design: nominal.design(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut bias = Bias::new(args.seed, args.bias);
    let results = match args.actuator {
        Actuator::ScrewCable | Actuator::Mckibben
            if matches!(args.backend, BackendChoice::Mit(_)) =>
        {
            return Err(format!(
                "the MIT backend drives --actuator stiff-sea (the simulated motor model {})",
                can_two_rate::MIT_MODEL
            )
            .into());
        }
        Actuator::ScrewCable => all_runs(&actuated::<ScrewCableSea>(&mut bias), &args)?,
        Actuator::StiffSea => all_runs(&actuated::<StiffSea>(&mut bias), &args)?,
        Actuator::Mckibben if matches!(args.backend, BackendChoice::Can(_)) => {
            return Err(
                "the CAN protocol carries the two-mass actuators only (one current)".into(),
            );
        }
        Actuator::Mckibben => {
            let nominal = McKibbenPair::preset();
            let biased = two_rate::biased_mckibben(&nominal, &mut bias);
            let feedforward_only = PolicyTerms {
                feedforward: true,
                feedback: false,
            };
            let feedback_only = PolicyTerms {
                feedforward: false,
                feedback: true,
            };
            vec![
                run_mckibben("ideal_ff_fb", nominal, nominal, PolicyTerms::BOTH, &args)?,
                run_mckibben("biased_ff", nominal, biased, feedforward_only, &args)?,
                run_mckibben("biased_fb", nominal, biased, feedback_only, &args)?,
                run_mckibben("biased_ff_fb", nominal, biased, PolicyTerms::BOTH, &args)?,
            ]
        }
    };
    let (offset, unit, mpc_dt, iterations) = match args.actuator {
        Actuator::Mckibben => (
            two_rate::MCKIBBEN_REST_ANGLE,
            "Pa",
            two_rate::MCKIBBEN_MPC_DT,
            two_rate::MCKIBBEN_MPC_ITERATIONS,
        ),
        _ if args.deflection_limit.is_some() || args.speed_limit.is_some() => {
            (0.0, "A", MPC_DT, two_rate::MPC_CONSTRAINED_ITERATIONS)
        }
        _ => (0.0, "A", MPC_DT, two_rate::MPC_ITERATIONS),
    };

    report::create_dir(&args.out)?;
    println!(
        "{:?} actuator, step {offset} → {} rad at t = {STEP_TIME} s, plant bias up to ±{:.0} % (seed {}):",
        args.actuator,
        offset + args.step,
        100.0 * args.bias,
        args.seed
    );
    for (s, trace) in &results {
        let peak = match (s.peak_current_a, s.peak_pressure_mpa) {
            (Some(i), _) => format!("{i:5.2} A"),
            (None, Some(p)) => format!("{p:5.3} MPa"),
            (None, None) => String::new(),
        };
        println!(
            "  {:13} rise {:>11}  settle {:>11}  overshoot {:5.1} %  steady error {:.2e} rad  IAE {:.4} rad·s  peak {peak}  MPC tick {:5.0} µs (p99 {:5.0})",
            s.name, two_rate::format_time(s.rise_time_s), two_rate::format_time(s.settling_time_s), s.overshoot_pct, s.steady_state_error_rad, s.integrated_abs_error_rad_s, s.mpc_tick_us_mean, s.mpc_tick_us_p99
        );
        if let (Some(d), Some(w)) = (s.max_spring_deflection_rad, s.max_motor_speed_rad_s) {
            println!(
                "  {:13} max spring deflection {d:.3e} rad  max motor speed {w:.1} rad/s",
                ""
            );
        }
        let rows: Vec<Vec<f64>> = (0..trace.time.len())
            .map(|k| {
                let mut row = vec![
                    trace.time[k],
                    trace.q[k],
                    trace.q_hat[k],
                    offset
                        + if trace.time[k] >= STEP_TIME {
                            args.step
                        } else {
                            0.0
                        },
                    trace.current[k],
                ];
                if let Some(p2) = trace.current2.get(k) {
                    row.push(*p2);
                }
                row
            })
            .collect();
        let header: &[&str] = if trace.current2.is_empty() {
            &["t", "q", "q_hat", "q_ref", "current"]
        } else {
            &["t", "q", "q_hat", "q_ref", "current", "current2"]
        };
        report::write_csv(&args.out.join(format!("{}.csv", s.name)), header, &rows)?;
    }
    let curves = |pick: fn(&Trace) -> &Vec<f64>| -> Vec<Vec<(f64, f64)>> {
        results
            .iter()
            .map(|(_, tr)| {
                tr.time
                    .iter()
                    .copied()
                    .zip(pick(tr).iter().copied())
                    .collect()
            })
            .collect()
    };
    let (q_curves, i_curves) = (curves(|t| &t.q), curves(|t| &t.current));
    let reference: Vec<(f64, f64)> = results[0]
        .1
        .time
        .iter()
        .map(|&t| (t, offset + if t >= STEP_TIME { args.step } else { 0.0 }))
        .collect();
    let series = |c: &'_ [Vec<(f64, f64)>]| -> Vec<(String, Vec<(f64, f64)>)> {
        results
            .iter()
            .zip(c)
            .map(|((s, _), c)| (s.name.clone(), c.clone()))
            .collect()
    };
    let mut q_series = series(&q_curves);
    q_series.push(("reference".into(), reference));
    for (file, title, unit, curves) in [
        (
            "position.svg",
            "Position step (true joint angle)",
            "q (rad)",
            q_series,
        ),
        (
            "current.svg",
            if unit == "A" {
                "Motor current"
            } else {
                "Agonist pressure reference P1_ref"
            },
            if unit == "A" { "i (A)" } else { "P1_ref (Pa)" },
            series(&i_curves),
        ),
    ] {
        let s: Vec<Series<'_>> = curves
            .iter()
            .map(|(n, c)| Series { name: n, points: c })
            .collect();
        report::line_plot(
            &args.out.join(file),
            title,
            "t (s)",
            unit,
            XAxis::Linear,
            &s,
        )?;
    }
    let runs: Vec<&RunSummary> = results.iter().map(|(s, _)| s).collect();
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "actuator": format!("{:?}", args.actuator),
            "step_rad": args.step,
            "start_rad": offset,
            "bias": args.bias,
            "seed": args.seed,
            "mpc": {"rate_hz": 1.0 / mpc_dt, "horizon_knots": HORIZON, "dt_s": mpc_dt, "iterations_per_update": iterations, "offset_free": args.offset_free},
            "feedback_rate_hz": 5000,
            "runs": runs,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
