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
use std::process::ExitCode;

use clap::Parser;
use serde::Serialize;
use sinew::actuators::{ScrewCableParameter, ScrewCableSea};
use sinew::identify::{
    default_free_parameters, simulate_bench, BenchConfig, BenchError, FitOptions, LogError,
};
use sinew_cli::identify::{identify_to_dir, IdentifyError};
use sinew_cli::report::{self, ReportError};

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

/// A fitted parameter against the truth; `None` (`null` in summary.json) where the truth
/// model has no value for it or its standard error is not a finite positive number.
#[derive(Serialize)]
struct ParameterAccuracy {
    name: &'static str,
    truth: Option<f64>,
    estimate: f64,
    error_percent: Option<f64>,
    error_in_standard_errors: Option<f64>,
}

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum IdentifyExampleError {
    /// The synthetic bench failed.
    #[error("the synthetic bench: {0}")]
    Bench(#[from] BenchError),
    /// The bench log could not be written.
    #[error("writing {path}: {source}", path = .path.display())]
    WriteLog {
        /// The log's path.
        path: PathBuf,
        /// Why.
        source: LogError,
    },
    /// A start value is outside its parameter's range (`--offset` too large).
    #[error("the start values (--offset {offset}): {source}")]
    Start {
        /// The `--offset` given.
        offset: f64,
        /// What the model said.
        source: sinew::actuators::ParameterError,
    },
    /// The fit failed.
    #[error("the fit: {0}")]
    Identify(#[from] IdentifyError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("identify: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), IdentifyExampleError> {
    let truth = ScrewCableSea::paper();
    let config = BenchConfig {
        duration: args.duration,
        seed: args.seed,
        ..BenchConfig::default()
    };
    let log = simulate_bench(&truth, &config)?;
    report::create_dir(&args.out)?;
    let log_path = args.out.join("log.csv");
    log.write_csv(&log_path)
        .map_err(|source| IdentifyExampleError::WriteLog {
            path: log_path.clone(),
            source,
        })?;
    let free = default_free_parameters(&truth);
    let mut start = truth;
    for (j, &p) in free.iter().enumerate() {
        let factor = if j % 2 == 0 {
            1.0 + args.offset
        } else {
            1.0 - args.offset
        };
        start
            .set_parameter(p, truth.parameter(p).unwrap_or(0.0) * factor)
            .map_err(|source| IdentifyExampleError::Start {
                offset: args.offset,
                source,
            })?;
    }
    let begun = std::time::Instant::now();
    let output = identify_to_dir(&start, &log, &free, &FitOptions::default(), &args.out, 2.0)?;
    let seconds = begun.elapsed().as_secs_f64();
    let errors: Vec<ParameterAccuracy> = output
        .fit
        .report
        .parameters
        .iter()
        .filter(|e| e.free)
        .map(|e| {
            let truth_value =
                ScrewCableParameter::from_name(e.name).and_then(|p| truth.parameter(p));
            let standard_error = Some(e.standard_error).filter(|s| s.is_finite() && *s > 0.0);
            ParameterAccuracy {
                name: e.name,
                truth: truth_value,
                estimate: e.value,
                error_percent: truth_value.map(|t| 100.0 * (e.value / t - 1.0)),
                error_in_standard_errors: truth_value
                    .zip(standard_error)
                    .map(|(t, s)| (e.value - t) / s),
            }
        })
        .collect();
    for e in &errors {
        let truth = e
            .truth
            .map_or_else(|| "none".into(), |t| format!("{t:.4e}"));
        let percent = e
            .error_percent
            .map_or_else(|| "no truth".into(), |p| format!("{p:+.3} %"));
        let sigmas = e
            .error_in_standard_errors
            .map_or_else(|| "no σ".into(), |s| format!("{s:+.1} σ"));
        println!(
            "{:<20} truth {truth:>11}  fit {:>11.4e}  error {percent} ({sigmas})",
            e.name, e.estimate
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
        parameters: &'a [ParameterAccuracy],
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
