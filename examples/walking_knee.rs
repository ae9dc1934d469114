//! A knee trajectory of a humanoid climbing a 15 cm stair, tracked by the two-rate controller
//! (paper §4: the HRP-2 knee data, tracked with under 1 % error of the motion range).
//!
//!     cargo run --release --example walking_knee -- --out out/walking_knee
//!
//! The HRP-2 data are not public, so the trajectory is synthesised: the knee-flexion keyframes
//! of human stair ascent (Riener, Rabuffetti & Frigo 2002: about 60° at foot contact, extending
//! to about 10° in late stance to lift the body by the step height, flexing to about 90° in
//! swing to clear the next step, back to 60° for the next contact), joined by minimum-jerk
//! (quintic) segments and time-scaled so that the peak joint speed stays within what the
//! actuator can do at its current limit (1.28 rad/s for the paper's bench preset). The MPC gets
//! the whole trajectory as its reference (a whole-body planner's preview).
//! Writes `trajectory.csv`, `knee.svg`, `error.svg` and `summary.json` to `--out`.
//!
//! With `--actuator mckibben` the knee is the antagonistic McKibben pair: the knee angle q maps
//! to the joint angle θ = q + (1.90 rad − 60°), so that the contact posture (60°) is the pair's
//! equal-pressure rest angle 1.90 rad and the cycle (10° … 90°) spans θ = 1.03 … 2.42 rad, well
//! inside its 0 … 3.8 rad range. The MPC gets the reference every 5 ms (its knot period, 0.5 s
//! ahead at 200 Hz); the outputs are in knee angles (θ − offset), and `current` is P₁_ref (Pa).

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::{McKibbenPair, StiffSea};
use sinew::costs::TrajectoryReference;
use sinew::executor::{EstimatorError, PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;
use sinew_cli::report::{self, ReportError, Series, XAxis};

use sinew::executor::two_rate::{self, TickTimes, TwoRateError, MPC_DT};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Actuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
    /// The antagonistic McKibben pair preset (pressure-driven, 2 inputs).
    Mckibben,
}

/// Stair-climbing knee trajectory on a simulated actuator.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/walking_knee")]
    out: PathBuf,
    /// Actuator model.
    #[arg(long, value_enum, default_value_t = Actuator::ScrewCable)]
    actuator: Actuator,
    /// Peak joint speed of the synthesised trajectory (rad/s).
    #[arg(long, default_value_t = 1.0)]
    peak_speed: f64,
    /// Number of stair steps.
    #[arg(long, default_value_t = 2)]
    steps: usize,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// SEA actuators: the MPC keeps the spring deflection |θm/R − q| within this (rad).
    #[arg(long, value_name = "RAD")]
    deflection_limit: Option<f64>,
    /// SEA actuators: the MPC keeps the motor speed |ωm| within this (rad/s, motor side).
    #[arg(long, value_name = "RAD_PER_S")]
    speed_limit: Option<f64>,
}

/// Knee-flexion keyframes of one stair-ascent cycle (rad): contact, late stance, swing peak.
const KEYFRAMES: [f64; 3] = [60.0 * PI / 180.0, 10.0 * PI / 180.0, 90.0 * PI / 180.0];

/// Minimum-jerk segment from a to b over `duration` s, sampled at `dt`.
fn quintic(a: f64, b: f64, duration: f64, dt: f64, out: &mut Vec<f64>) {
    let n = (duration / dt).round() as usize;
    for k in 0..n {
        let s = k as f64 / n as f64;
        out.push(a + (b - a) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s));
    }
}

/// The knee reference at 1 kHz: a rest, `steps` cycles, a rest. A quintic's peak speed is
/// 1.875·Δ/T, so each segment lasts T = 1.875·|Δ|/peak_speed.
fn knee_trajectory(steps: usize, peak_speed: f64) -> Vec<f64> {
    let mut q = vec![KEYFRAMES[0]; 300];
    for _ in 0..steps {
        for (a, b) in [
            (KEYFRAMES[0], KEYFRAMES[1]),
            (KEYFRAMES[1], KEYFRAMES[2]),
            (KEYFRAMES[2], KEYFRAMES[0]),
        ] {
            quintic(a, b, 1.875 * (b - a).abs() / peak_speed, MPC_DT, &mut q);
        }
    }
    q.extend(std::iter::repeat_n(KEYFRAMES[0], 500));
    q
}

/// Time (s), true q (rad), command (A or Pa), the MPC tick times (none without ticks) and, for
/// an SEA, the plant's largest spring deflection (rad) and motor speed (rad/s).
type Tracked = (
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
    Option<TickTimes>,
    Option<(f64, f64)>,
);

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum WalkingKneeError {
    /// The SEA's Kalman filter could not be built or reset.
    #[error("the Kalman filter: {0}")]
    Estimator(#[from] EstimatorError),
    /// The two-rate run (or the McKibben pair's rest state) failed.
    #[error("the two-rate run: {0}")]
    TwoRate(#[from] TwoRateError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn track<M: two_rate::TwoMassSea>(
    nominal: M,
    reference: &[f64],
    args: &Args,
) -> Result<Tracked, WalkingKneeError> {
    let linear = nominal.linear();
    let two_rate::Design {
        reduction,
        stiffness,
        current_limit,
        ..
    } = nominal.design();
    let samples = reference.iter().map(|&q| SVector::from([q])).collect();
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference: TrajectoryReference::new(samples),
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::zeros(),
        },
    };
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let mut estimator = two_rate::estimator(linear, reduction, stiffness, &sim)?;
    // Start at rest at the first keyframe, motor angle consistent with a relaxed spring.
    let q0 = reference[0];
    let backend =
        SimBackend::new(nominal, sim).with_state(SVector::from([q0 * reduction, 0.0, q0, 0.0]));
    let duration = reference.len() as f64 * MPC_DT;
    let (mut time, mut q, mut current) = (Vec::new(), Vec::new(), Vec::new());
    estimator.reset(
        SVector::from([q0 * reduction, 0.0, q0, 0.0]),
        SMatrix::identity() * 1e-6,
    )?;
    let limits = two_rate::StateLimits {
        reduction,
        deflection_rad: args.deflection_limit,
        motor_speed_rad_s: args.speed_limit,
    };
    let mut peaks = (0.0f64, 0.0f64);
    let stats = two_rate::run_two_rate_limited(
        nominal,
        estimator,
        backend,
        task,
        current_limit,
        PolicyTerms::BOTH,
        duration,
        limits,
        |sample, backend| {
            let x = backend.true_state();
            time.push(sample.time);
            q.push(x[2]);
            current.push(sample.command[0]);
            peaks.0 = peaks.0.max((x[0] / reduction - x[2]).abs());
            peaks.1 = peaks.1.max(x[1].abs());
        },
    )?;
    Ok((
        time,
        q,
        current,
        two_rate::tick_times_us(&stats),
        Some(peaks),
    ))
}

/// The McKibben knee: the reference shifted by `offset` (rad) and sampled at the MPC knots;
/// returns the knee angle θ − offset.
fn track_mckibben(
    reference: &[f64],
    offset: f64,
    args: &Args,
) -> Result<Tracked, WalkingKneeError> {
    let nominal = McKibbenPair::preset();
    let stride = (two_rate::MCKIBBEN_MPC_DT / MPC_DT).round() as usize;
    let samples = reference
        .iter()
        .step_by(stride)
        .map(|&q| SVector::from([q + offset]))
        .collect();
    let task = two_rate::mckibben_task(TrajectoryReference::new(samples));
    let x0 = two_rate::mckibben_rest_state(&nominal, reference[0] + offset)?;
    let duration = reference.len() as f64 * MPC_DT;
    let (mut time, mut q, mut current) = (Vec::new(), Vec::new(), Vec::new());
    let stats = two_rate::run_mckibben(
        nominal,
        nominal,
        task,
        PolicyTerms::BOTH,
        duration,
        x0,
        args.seed,
        false,
        |sample, backend| {
            time.push(sample.time);
            q.push(backend.true_state()[0] - offset);
            current.push(sample.command[0]);
        },
    )?;
    Ok((time, q, current, two_rate::tick_times_us(&stats), None))
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("walking_knee: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), WalkingKneeError> {
    let reference = knee_trajectory(args.steps, args.peak_speed);
    let (time, q, current, ticks, peaks) = match args.actuator {
        Actuator::ScrewCable => track(ScrewCableSea::paper(), &reference, args)?,
        Actuator::StiffSea => track(StiffSea::preset(), &reference, args)?,
        Actuator::Mckibben => track_mckibben(
            &reference,
            two_rate::MCKIBBEN_REST_ANGLE - KEYFRAMES[0],
            args,
        )?,
    };
    let (command_name, command_unit, command_scale) = match args.actuator {
        Actuator::Mckibben => ("P1_ref", "MPa", 1e-6),
        _ => ("current", "A", 1.0),
    };
    let reference_at = |t: f64| reference[((t / MPC_DT) as usize).min(reference.len() - 1)];
    let errors: Vec<f64> = time
        .iter()
        .zip(&q)
        .map(|(&t, &q)| q - reference_at(t))
        .collect();
    let range = KEYFRAMES.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
        - KEYFRAMES.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    let mean_abs = errors.iter().map(|e| e.abs()).sum::<f64>() / errors.len() as f64;
    let max_abs = errors.iter().fold(0.0, |m: f64, e| m.max(e.abs()));
    let pct = 100.0 * mean_abs / range;
    println!(
        "{:?}: stair-climbing knee, {} steps, range {:.3} rad, peak speed {} rad/s: mean |error| {:.2e} rad = {:.3} % of range (max {:.2e} rad), peak {command_name} {:.2} {command_unit}, MPC tick {}",
        args.actuator, args.steps, range, args.peak_speed, mean_abs, pct, max_abs, command_scale * current.iter().fold(0.0, |m: f64, i| m.max(i.abs())), two_rate::format_tick_times(ticks)
    );
    if let Some((deflection, speed)) = peaks {
        println!("  max spring deflection {deflection:.3e} rad, max motor speed {speed:.1} rad/s");
    }

    report::create_dir(&args.out)?;
    let rows: Vec<Vec<f64>> = (0..time.len())
        .map(|k| vec![time[k], reference_at(time[k]), q[k], errors[k], current[k]])
        .collect();
    report::write_csv(
        &args.out.join("trajectory.csv"),
        &["t", "q_ref", "q", "error", "current"],
        &rows,
    )?;
    let q_curve: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[2])).collect();
    let ref_curve: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
    let err_curve: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[3])).collect();
    report::line_plot(
        &args.out.join("knee.svg"),
        "Stair-climbing knee trajectory",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &[
            Series {
                name: "reference",
                points: &ref_curve,
            },
            Series {
                name: "q",
                points: &q_curve,
            },
        ],
    )?;
    report::line_plot(
        &args.out.join("error.svg"),
        "Tracking error",
        "t (s)",
        "q − q_ref (rad)",
        XAxis::Linear,
        &[Series {
            name: "error",
            points: &err_curve,
        }],
    )?;
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "actuator": format!("{:?}", args.actuator),
            "steps": args.steps,
            "peak_speed_rad_s": args.peak_speed,
            "range_rad": range,
            "joint_offset_rad": match args.actuator {
                Actuator::Mckibben => two_rate::MCKIBBEN_REST_ANGLE - KEYFRAMES[0],
                _ => 0.0,
            },
            "mean_abs_error_rad": mean_abs,
            "max_abs_error_rad": max_abs,
            "mean_abs_error_pct_of_range": pct,
            "mpc_tick_us_mean": ticks.map(|t| t.mean),
            "mpc_tick_us_p99": ticks.map(|t| t.p99),
            "max_spring_deflection_rad": peaks.map(|p| p.0),
            "max_motor_speed_rad_s": peaks.map(|p| p.1),
            "trajectory": "synthesised: min-jerk segments through 60°, 10°, 90° knee flexion (Riener et al. 2002 stair ascent), time-scaled to the peak speed",
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
