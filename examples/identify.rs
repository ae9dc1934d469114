//! Identification from a bench log (paper Fig. 6), end to end on a synthetic bench.
//!
//!     cargo run --release --example identify -- --out out/identify
//!
//! Simulates the paper's bench (low-gain PID on q following a chirp and speed plateaus, a
//! known 2–300 Hz multisine τ_ext, 16/18-bit encoders, 0.02 A current noise) on the `paper`
//! preset, starts the fit 20 % away from it, and writes what `sinew identify` writes —
//! `params.toml`, `report.json`, `overlay.csv`, `overlay_q.svg`, `overlay_theta_m.svg` —
//! plus `log.csv` and `summary.json` (each parameter's error against the truth, in
//! percent and in standard errors).

use std::path::PathBuf;

use clap::Parser;
use serde::Serialize;
use sinew::actuators::{ScrewCableParameter, ScrewCableSea};
use sinew::identify::{default_free_parameters, simulate_bench, BenchConfig, FitOptions};
use sinew_cli::identify::identify_to_dir;
use sinew_cli::report;

/// Fit the screw-cable model to a synthetic bench log.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/identify")]
    out: PathBuf,
    /// Log length (s).
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
    /// Start-value error: each free parameter is moved by ±this fraction.
    #[arg(long, default_value_t = 0.2)]
    offset: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Serialize)]
struct ParameterError {
    name: &'static str,
    truth: f64,
    estimate: f64,
    error_percent: f64,
    error_in_standard_errors: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let truth = ScrewCableSea::paper();
    let config = BenchConfig {
        duration: args.duration,
        seed: args.seed,
        ..BenchConfig::default()
    };
    let log = simulate_bench(&truth, &config)?;
    report::create_dir(&args.out)?;
    log.write_csv(args.out.join("log.csv"))?;
    let free = default_free_parameters(&truth);
    let mut start = truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 {
            1.0 + args.offset
        } else {
            1.0 - args.offset
        };
        start.set_parameter(p, truth.parameter(p).unwrap_or(0.0) * factor)?;
    }
    let begun = std::time::Instant::now();
    let output = identify_to_dir(&start, &log, &free, &FitOptions::default(), &args.out, 2.0)?;
    let seconds = begun.elapsed().as_secs_f64();
    let errors: Vec<ParameterError> = output
        .fit
        .report
        .parameters
        .iter()
        .filter(|e| e.free)
        .map(|e| {
            let truth_value = ScrewCableParameter::from_name(e.name)
                .and_then(|p| truth.parameter(p))
                .unwrap_or(f64::NAN);
            ParameterError {
                name: e.name,
                truth: truth_value,
                estimate: e.value,
                error_percent: 100.0 * (e.value / truth_value - 1.0),
                error_in_standard_errors: (e.value - truth_value) / e.standard_error,
            }
        })
        .collect();
    for e in &errors {
        println!(
            "{:<20} truth {:>11.4e}  fit {:>11.4e}  error {:+.3} % ({:+.1} σ)",
            e.name, e.truth, e.estimate, e.error_percent, e.error_in_standard_errors
        );
    }
    let held_out = output.fit.report.heldout.rmse;
    println!(
        "{} s log fitted in {seconds:.2} s; held-out RMSE q {:.2e} rad, θm {:.2e} rad; wrote {}",
        args.duration,
        held_out.q,
        held_out.theta_m,
        args.out.display()
    );
    #[derive(Serialize)]
    struct Summary<'a> {
        fit_seconds: f64,
        parameters: &'a [ParameterError],
        heldout_rmse_q: f64,
        heldout_rmse_theta_m: f64,
        warnings: &'a [String],
    }
    report::write_json(
        &args.out.join("summary.json"),
        &Summary {
            fit_seconds: seconds,
            parameters: &errors,
            heldout_rmse_q: held_out.q,
            heldout_rmse_theta_m: held_out.theta_m,
            warnings: &output.fit.report.warnings,
        },
    )?;
    Ok(())
}
