//! The `sinew` command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use sinew::benchmarks::{self, BenchProblem};
use sinew::ddp::{Mode, Options};

/// Sinew: optimal control of flexible robot actuators.
#[derive(Parser)]
#[command(name = "sinew", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Time repeated cold-start solves of a benchmark problem (the problems of
    /// shared/anchors/results.md, for side-by-side comparison with crocoddyl).
    Bench {
        /// unicycle | unicycle-boxed | lqr | actuator-b | actuator-c
        problem: String,
        /// Horizon T in knots (default: 100 for unicycle and lqr, 1000 for the actuator).
        #[arg(long)]
        horizon: Option<usize>,
        /// Number of timed solves (after one warm-up solve).
        #[arg(long, default_value_t = 100)]
        repeat: usize,
        /// Print one JSON object on stdout instead of a summary.
        #[arg(long)]
        json: bool,
        /// ilqr (Gauss–Newton) or ddp (full second order). Default: ddp for unicycle-boxed,
        /// whose iLQR convergence is linear, ilqr for the others.
        #[arg(long)]
        mode: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Bench {
            problem,
            horizon,
            repeat,
            json,
            mode,
        } => {
            let Some(which) = BenchProblem::from_name(&problem) else {
                let names: Vec<_> = BenchProblem::ALL.iter().map(|p| p.name()).collect();
                eprintln!(
                    "sinew bench: unknown problem `{problem}` (expected one of: {})",
                    names.join(", ")
                );
                return ExitCode::from(2);
            };
            let horizon = horizon.unwrap_or(which.default_horizon());
            let mode = match mode.as_deref() {
                None => which.default_mode(),
                Some("ilqr") => Mode::IterativeLqr,
                Some("ddp") => Mode::FullDdp,
                Some(other) => {
                    eprintln!("sinew bench: unknown mode `{other}` (expected ilqr or ddp)");
                    return ExitCode::from(2);
                }
            };
            let options = Options {
                mode,
                ..Options::default()
            };
            match benchmarks::run_with(which, horizon, repeat, options) {
                Ok(report) if json => {
                    println!(
                        "{}",
                        serde_json::to_string(&report).expect("a report always serialises")
                    );
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    println!(
                        "{} T={} ({}): cost {:.10} after {} iterations ({}), median {:.1} µs (min {:.1} µs, {:.2} µs/iteration over {} solves), max |u| {:.4}",
                        r.problem, r.horizon, r.mode, r.cost, r.iterations, r.status, r.median_us, r.min_us, r.us_per_iteration, r.repeat, r.max_abs_u
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("sinew bench {problem}: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
