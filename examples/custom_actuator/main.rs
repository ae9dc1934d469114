//! Your own actuator in under 50 lines: a DC motor behind a harmonic drive whose flexspline is
//! the joint's spring, lifting a link against gravity — defined once, controlled by the DDP,
//! then deployed two-rate through the same generic executor as the built-in actuators: MPC at
//! 1 kHz, the feedback law at 5 kHz on the estimate of an extended Kalman filter built from
//! the model itself (no hand-written estimator), on a simulated plant whose parameters are
//! off by up to 40 %, with feedforward only, feedback only and both (as `position_control`).
//! The same model, through `Parametric`, is identified from simulated bench logs of that
//! biased joint by the generic fit, starting from the nominal values, and diagnosed by the
//! generic discrepancy workflow (`Diagnosable`: the flexspline is the balance spring effects
//! may enter).
//!
//!     cargo run --release --example custom_actuator -- --out out/custom_actuator
//!
//! Writes `trajectory.csv`, `position.svg`, `current.svg` (the DDP solve), `deployment.csv`,
//! `deployment.svg` (the two-rate runs) and `summary.json` (with the identified parameters and the diagnosis)
//! to `--out`.
//!
//! What a user writes is `joint.rs`; `identification.rs` lists its parameters and signals for
//! the generic fit; `discrepancy.rs` declares its balance for the generic diagnosis;
//! `deployment.rs` has the generic two-rate parts; `output.rs` the files.

pub mod deployment;
pub mod discrepancy;
pub mod error;
pub mod identification;
pub mod joint;
pub mod output;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::prelude::*;
use sinew_cli::report;

use deployment::{FEEDBACK_DT, HORIZON, MPC_DT, STEP_TIME};
use error::CustomActuatorError;
use joint::HarmonicDriveJoint;

/// Position step of a harmonic-drive joint with a DDP, then deployed two-rate.
#[derive(Parser)]
struct Args {
    /// Output folder for CSV, SVG and summary.json.
    #[arg(long, default_value = "out/custom_actuator")]
    out: PathBuf,
    /// Target joint angle (rad).
    #[arg(long, default_value_t = 0.5)]
    target: f64,
    /// Simulated time of each two-rate run (s).
    #[arg(long, default_value_t = 1.0)]
    duration: f64,
    /// Seed of the simulated sensor and current noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("custom_actuator: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), CustomActuatorError> {
    if !(args.duration.is_finite() && args.duration > 2.0 * STEP_TIME) {
        return Err(CustomActuatorError::Duration {
            value: args.duration,
            minimum: 2.0 * STEP_TIME,
        });
    }
    let joint = HarmonicDriveJoint::preset();
    let (dt, horizon, current_limit) = (1e-3, 500, 5.0);
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]), // track q
        reference: SVector::from([args.target]),
        weights: TaskWeights {
            tracking: 1e3,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e-2 / (joint.ratio * joint.ratio), 0.0, 1e-2]),
        },
    };
    let problem = Problem::new(Discretized::new(joint, Rk4, dt), task, horizon)
        .with_bounds(ControlBounds::symmetric(SVector::from([current_limit])));
    let mut solver = Solver::new(problem, Options::default())?;
    let started = Instant::now();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros)?;
    let solve_ms = started.elapsed().as_secs_f64() * 1e3;

    let final_q = s.x[horizon][2];
    let peak = s.max_abs_control();
    // 2 % settling time of q towards the target.
    let band = 0.02 * args.target.abs();
    // `None`: still outside the band at the horizon's end.
    let settled = match s.x.iter().rposition(|x| (x[2] - args.target).abs() > band) {
        None => Some(0.0),
        Some(k) if k + 1 < s.x.len() => Some((k + 1) as f64 * dt),
        Some(_) => None,
    };
    println!(
        "harmonic-drive joint: q(T) = {final_q:.4} rad (target {:.3}), 2 % settling {}, peak current {peak:.2} A, {} iterations ({:?}), {solve_ms:.1} ms",
        args.target,
        settled.map_or_else(|| "not reached".to_string(), |t| format!("{t:.3} s")),
        s.iterations,
        s.status
    );

    report::create_dir(&args.out)?;
    output::write_solve(&args.out, s, dt, args.target)?;
    let runs = output::deployment(&joint, &args.out, args.target, args.duration, args.seed)?;
    // Identification: the biased joint's bench logs, K_T and N from its datasheet, the fit
    // from the nominal values.
    let real = joint.biased();
    let datasheet = real.with_identified(joint.identified());
    let logs = identification::bench_logs(real)?;
    let fit = identification::identify(datasheet, &logs, &joint.identified())?;
    let identified: Vec<_> = fit
        .parameters
        .iter()
        .zip(real.identified())
        .map(|(p, truth)| {
            let error_percent = 100.0 * (p.value - truth) / truth;
            println!("identified {}: {:.4e} {} (true {truth:.4e}, {error_percent:+.2} %)", p.info.name, p.value, p.info.unit);
            serde_json::json!({ "name": p.info.name, "value": p.value, "truth": truth, "error_percent": error_percent })
        })
        .collect();
    // Diagnosis: the same logs through the generic discrepancy workflow, from the identified
    // joint (the real joint is the model's structure: no effect should be missing).
    let identified_p: [f64; 6] = std::array::from_fn(|i| fit.parameters[i].value);
    let diagnosis = discrepancy::diagnose(datasheet.with_identified(identified_p), &logs)?;
    println!(
        "diagnosis: {:?}, effects {:?}; held-out MAE {:.2e} rad (floors: quantisation {:.2e}, current noise {:.2e} rad)",
        diagnosis.verdict,
        diagnosis.effects,
        diagnosis.nominal_heldout_mae_rad,
        diagnosis.quantisation_floor_rad,
        diagnosis.input_noise_floor_rad
    );
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "final_q_rad": final_q,
            "target_rad": args.target,
            "settling_time_s": settled,
            "peak_current_a": peak,
            "iterations": s.iterations,
            "converged": s.converged(),
            "cost": s.cost,
            "solve_ms": solve_ms,
            "deployment": {
                "feedback_rate_hz": 1.0 / FEEDBACK_DT,
                "mpc_rate_hz": 1.0 / MPC_DT,
                "horizon_knots": HORIZON,
                "estimator": "extended Kalman filter on the nominal model (RK4, AD Jacobian)",
            },
            "runs": runs,
            "identification": { "iterations": fit.iterations, "parameters": identified },
            "diagnosis": {
                "verdict": diagnosis.verdict,
                "effects": diagnosis.effects,
                "nominal_heldout_mae_rad": diagnosis.nominal_heldout_mae_rad,
                "quantisation_floor_rad": diagnosis.quantisation_floor_rad,
                "input_noise_floor_rad": diagnosis.input_noise_floor_rad,
                "candidates": diagnosis.candidates,
            },
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
