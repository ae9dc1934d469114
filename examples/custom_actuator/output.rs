//! What the example writes: the DDP solve's trajectory and figures, and the two-rate runs'
//! lines, `deployment.csv` and `deployment.svg`.

use std::path::Path;

use sinew::executor::two_rate;
use sinew::prelude::*;
use sinew_cli::report::{self, ReportError, Series, XAxis};

use super::deployment::{deploy, step_figures, Trace, RUNS, STEP_TIME};
use super::error::CustomActuatorError;
use super::joint::HarmonicDriveJoint;

/// Writes `trajectory.csv`, `position.svg` and `current.svg` of the DDP solve `s` (knot
/// period `dt`, s) of the step to `target` (rad).
pub fn write_solve(
    out: &Path,
    s: &Solution<4, 1>,
    dt: f64,
    target: f64,
) -> Result<(), ReportError> {
    let rows: Vec<Vec<f64>> = (0..s.u.len())
        .map(|k| {
            let x = s.x[k];
            vec![k as f64 * dt, x[0], x[1], x[2], x[3], s.u[k][0]]
        })
        .collect();
    report::write_csv(
        &out.join("trajectory.csv"),
        &["t", "theta_m", "omega_m", "q", "v", "current"],
        &rows,
    )?;
    let q: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[3])).collect();
    let reference: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], target)).collect();
    let current: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[5])).collect();
    report::line_plot(
        &out.join("position.svg"),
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
        &out.join("current.svg"),
        "Motor current (DDP feedforward)",
        "t (s)",
        "i (A)",
        XAxis::Linear,
        &[Series {
            name: "i",
            points: &current,
        }],
    )
}

/// The four two-rate runs of [`RUNS`] (step to `target`, rad, for `duration` s, noise `seed`):
/// prints a line each, writes `deployment.csv` and `deployment.svg` to `out`, returns the
/// `runs` of summary.json (the tick times `null` for a run without MPC ticks).
pub fn deployment(
    joint: &HarmonicDriveJoint,
    out: &Path,
    target: f64,
    duration: f64,
    seed: u64,
) -> Result<Vec<serde_json::Value>, CustomActuatorError> {
    let mut runs = Vec::new();
    let mut traces = Vec::new();
    for (name, biased, terms) in RUNS {
        let real = if biased { joint.biased() } else { *joint };
        let (trace, stats) = deploy(*joint, real, target, terms, duration, seed)?;
        let (steady, overshoot, iae) = step_figures(&trace, target);
        let ticks = two_rate::tick_times_us(&stats);
        println!(
            "  {name:<13} steady-state error {:7.2} mrad, overshoot {overshoot:5.1} %, IAE {iae:.4} rad·s, MPC tick {}, {} safe ticks",
            steady * 1e3,
            two_rate::format_tick_times(ticks),
            stats.safe_commands
        );
        runs.push(serde_json::json!({
            "name": name,
            "steady_state_error_rad": steady,
            "overshoot_pct": overshoot,
            "integrated_abs_error_rad_s": iae,
            "mpc_tick_us_mean": ticks.map(|t| t.mean),
            "mpc_tick_us_p99": ticks.map(|t| t.p99),
            "mpc_errors": stats.mpc_errors,
            "safe_commands": stats.safe_commands,
        }));
        traces.push((name, trace));
    }
    write_deployment(out, &traces, target)?;
    Ok(runs)
}

fn write_deployment(out: &Path, traces: &[(&str, Trace)], target: f64) -> Result<(), ReportError> {
    let mut header = vec!["t".to_string()];
    for (name, _) in traces {
        header.push(format!("q_{name}"));
        header.push(format!("current_{name}"));
    }
    let rows: Vec<Vec<f64>> = (0..traces[0].1.len())
        .step_by(5)
        .map(|k| {
            let mut row = vec![traces[0].1[k][0]];
            for (_, trace) in traces {
                row.extend([trace[k][1], trace[k][2]]);
            }
            row
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    report::write_csv(&out.join("deployment.csv"), &header, &rows)?;
    let curves: Vec<Vec<(f64, f64)>> = traces
        .iter()
        .map(|(_, trace)| trace.iter().step_by(5).map(|r| (r[0], r[1])).collect())
        .collect();
    let reference: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r[0], if r[0] >= STEP_TIME { target } else { 0.0 }))
        .collect();
    let mut series: Vec<Series> = traces
        .iter()
        .zip(&curves)
        .map(|((name, _), points)| Series { name, points })
        .collect();
    series.push(Series {
        name: "reference",
        points: &reference,
    });
    report::line_plot(
        &out.join("deployment.svg"),
        "Harmonic-drive joint: two-rate MPC, biased plant",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &series,
    )?;
    Ok(())
}
