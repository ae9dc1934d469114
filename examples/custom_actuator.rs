//! Your own actuator in under 50 lines: a DC motor behind a harmonic drive whose flexspline is
//! the joint's spring, lifting a link against gravity — defined once, controlled by the DDP.
//!
//!     cargo run --release --example custom_actuator -- --out out/custom_actuator
//!
//! Writes `trajectory.csv`, `position.svg`, `current.svg` and `summary.json` to `--out`.

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::prelude::*;
use sinew::report::{self, Series, XAxis};

// ---- the actuator: everything a user writes ------------------------------------------------
/// x = [θm (rad), ωm (rad/s), q (rad), v (rad/s)], u = [i (A)].
struct HarmonicDriveJoint {
    motor_inertia: f64,   // J_m, kg·m²
    torque_constant: f64, // K_T, N·m/A
    motor_damping: f64,   // b_m, N·m·s/rad
    ratio: f64,           // N, –
    flex_stiffness: f64,  // k_j, N·m/rad (flexspline, joint side)
    link_inertia: f64,    // J_L, kg·m²
    link_damping: f64,    // b_L, N·m·s/rad
    gravity_torque: f64,  // m g l, N·m
}

impl ContinuousDynamics<4, 1> for HarmonicDriveJoint {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let flex_torque = (x[0] * (1.0 / self.ratio) - x[2]) * self.flex_stiffness;
        let motor = u[0] * self.torque_constant
            - x[1] * self.motor_damping
            - flex_torque * (1.0 / self.ratio);
        let link = flex_torque - x[3] * self.link_damping - x[2].sin() * self.gravity_torque;
        SVector::from([
            x[1],
            motor * (1.0 / self.motor_inertia),
            x[3],
            link * (1.0 / self.link_inertia),
        ])
    }
}
// ---------------------------------------------------------------------------------------------

/// Position step of a harmonic-drive joint with a DDP.
#[derive(Parser)]
struct Args {
    /// Output folder for CSV, SVG and summary.json.
    #[arg(long, default_value = "out/custom_actuator")]
    out: PathBuf,
    /// Target joint angle (rad).
    #[arg(long, default_value_t = 0.5)]
    target: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let joint = HarmonicDriveJoint {
        motor_inertia: 3e-5,
        torque_constant: 0.05,
        motor_damping: 1e-4,
        ratio: 100.0,
        flex_stiffness: 2000.0,
        link_inertia: 0.05,
        link_damping: 0.5,
        gravity_torque: 2.0,
    };
    let (dt, horizon, current_limit) = (1e-3, 500, 5.0);
    let task = OutputTracking {
        horizon,
        output: SVector::from([0.0, 0.0, 1.0, 0.0]), // track q
        reference: SVector::from([args.target]),
        weights: TaskWeights {
            tracking: 1e3,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e-2 / (joint.ratio * joint.ratio), 0.0, 1e-2]),
        },
        knot_offset: 0,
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
    let settled =
        s.x.iter()
            .rposition(|x| (x[2] - args.target).abs() > band)
            .map_or(0, |k| k + 1);
    println!(
        "harmonic-drive joint: q(T) = {final_q:.4} rad (target {:.3}), 2 % settling {:.3} s, peak current {peak:.2} A, {} iterations ({:?}), {solve_ms:.1} ms",
        args.target,
        settled as f64 * dt,
        s.iterations,
        s.status
    );

    report::create_dir(&args.out)?;
    let rows: Vec<Vec<f64>> = (0..horizon)
        .map(|k| {
            let x = s.x[k];
            vec![k as f64 * dt, x[0], x[1], x[2], x[3], s.u[k][0]]
        })
        .collect();
    report::write_csv(
        &args.out.join("trajectory.csv"),
        &["t", "theta_m", "omega_m", "q", "v", "current"],
        &rows,
    )?;
    let q: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[3])).collect();
    let reference: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], args.target)).collect();
    let current: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[5])).collect();
    report::line_plot(
        &args.out.join("position.svg"),
        "Harmonic-drive joint: position step",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &[
            Series {
                name: "q",
                points: &q,
            },
            Series {
                name: "reference",
                points: &reference,
            },
        ],
    )?;
    report::line_plot(
        &args.out.join("current.svg"),
        "Motor current (DDP feedforward)",
        "t (s)",
        "i (A)",
        XAxis::Linear,
        &[Series {
            name: "i",
            points: &current,
        }],
    )?;
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "final_q_rad": final_q,
            "target_rad": args.target,
            "settling_time_s": settled as f64 * dt,
            "peak_current_a": peak,
            "iterations": s.iterations,
            "converged": s.converged(),
            "cost": s.cost,
            "solve_ms": solve_ms,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
