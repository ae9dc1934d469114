//! `sinew bench`: repeated cold-start solves of a benchmark problem, timed.

use sinew::ddp::{Mode, Options};

use crate::benchmarks::{self, BenchProblem};
use crate::error::CliError;

/// The arguments of `sinew bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// unicycle | unicycle-boxed | lqr | actuator-b | actuator-c | point-mass-constrained
    pub problem: String,
    /// Horizon T in knots (default: 100 for unicycle and lqr, 1000 for the actuator).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Number of timed solves (after one warm-up solve).
    #[arg(long, default_value_t = 100)]
    pub repeat: usize,
    /// Print one JSON object on stdout instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// ilqr (Gauss–Newton) or ddp (full second order). Default: ddp for unicycle-boxed,
    /// whose iLQR convergence is linear, ilqr for the others.
    #[arg(long)]
    pub mode: Option<String>,
    /// actuator-b only: the spring-deflection limit |θm/R − q| ≤ D on knots 1..T (rad; the
    /// unconstrained peak is 7.6e-4 rad).
    #[arg(long, value_name = "D")]
    pub deflection_limit: Option<f64>,
}

/// Runs `sinew bench`: a one-line summary, or the [`benchmarks::BenchReport`] as JSON.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let Some(which) = BenchProblem::from_name(&args.problem) else {
        let names: Vec<_> = BenchProblem::ALL.iter().map(|p| p.name()).collect();
        return Err(CliError::Usage(format!(
            "unknown problem `{}` (expected one of: {})",
            args.problem,
            names.join(", ")
        )));
    };
    let horizon = args.horizon.unwrap_or(which.default_horizon());
    let mode = match args.mode.as_deref() {
        None => which.default_mode(),
        Some("ilqr") => Mode::IterativeLqr,
        Some("ddp") => Mode::FullDdp,
        Some(other) => {
            return Err(CliError::Usage(format!(
                "unknown mode `{other}` (expected ilqr or ddp)"
            )))
        }
    };
    if args.deflection_limit.is_some() && which != BenchProblem::ActuatorB {
        return Err(CliError::Usage(
            "--deflection-limit applies to actuator-b only".into(),
        ));
    }
    if let Some(d) = args
        .deflection_limit
        .filter(|d| !(d.is_finite() && *d > 0.0))
    {
        return Err(CliError::Usage(format!(
            "--deflection-limit {d} must be a finite angle > 0 (rad)"
        )));
    }
    let options = Options {
        mode,
        ..Options::default()
    };
    let r = benchmarks::run_with(which, horizon, args.repeat, options, args.deflection_limit)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&r).expect("a report always serialises")
        );
    } else {
        println!(
            "{} T={} ({}): cost {:.10} after {} iterations ({}), median {:.1} µs (min {:.1} µs, {:.2} µs/iteration over {} solves), max |u| {:.4}, max violation {:.1e}",
            r.problem, r.horizon, r.mode, r.cost, r.iterations, r.status, r.median_us, r.min_us, r.us_per_iteration, r.repeat, r.max_abs_u, r.max_violation
        );
    }
    Ok(())
}
