//! `sinew identify`: a fit of a model to a bench log, written as a loadable preset, a report
//! and overlay figures ([`crate::identify::identify_to_dir`]).

use std::path::PathBuf;

use sinew::identify::{BenchLog, FitOptions};

use super::model::{load_model, FrictionArg};
use crate::error::CliError;
use crate::identify::{identify_to_dir, parse_free};

/// The arguments of `sinew identify`.
#[derive(clap::Args)]
pub struct IdentifyArgs {
    /// The actuator model (screw-cable).
    #[arg(long, default_value = "screw-cable")]
    pub model: String,
    /// The bench log (CSV).
    #[arg(long)]
    pub data: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Start values and effects from a parameter file (default: --preset).
    #[arg(long)]
    pub initial: Option<PathBuf>,
    /// Start values from a shipped preset: paper | romeo-code.
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Parameters to fit, comma-separated (default: all but reduction and efficiency).
    #[arg(long, value_delimiter = ',')]
    pub free: Vec<String>,
    /// Dry-friction law of the simulations: smooth (tanh of the model's sign sharpness) or
    /// stick-slip (default: the start model's, `smooth` unless its file says otherwise).
    #[arg(long, value_enum)]
    pub friction: Option<FrictionArg>,
    /// Window length (s).
    #[arg(long, default_value_t = 0.04)]
    pub window: f64,
    /// Every n-th window is held out for validation (0: none).
    #[arg(long, default_value_t = 5)]
    pub holdout_every: usize,
}

/// Runs `sinew identify`: fits, writes, and prints the fitted parameters with their standard
/// errors.
pub fn run(args: &IdentifyArgs) -> Result<(), CliError> {
    let mut start = load_model(&args.model, &args.preset, args.initial.as_deref())?;
    if let Some(f) = args.friction {
        start.friction = f.law();
    }
    let log = BenchLog::from_csv_file(&args.data)?;
    let free = parse_free(&start, &args.free)?;
    let options = FitOptions {
        window: args.window,
        holdout_every: args.holdout_every,
        ..FitOptions::default()
    };
    let output = identify_to_dir(&start, &log, &free, &options, &args.out, 2.0)?;
    let report = &output.fit.report;
    println!(
        "{}: {} parameters fitted in {} iterations ({}); held-out RMSE q {:.3e} rad, θm {:.3e} rad",
        args.data.display(),
        report.parameter_count,
        report.iterations,
        if report.converged {
            "converged"
        } else {
            "NOT converged"
        },
        report.heldout.rmse.q,
        report.heldout.rmse.theta_m
    );
    for e in report.parameters.iter().filter(|e| e.free) {
        println!(
            "  {:<44} {:>12.5e} {} {}",
            e.name,
            e.value,
            plus_minus(e.standard_error),
            e.unit
        );
    }
    println!(
        "  μ·K_T = {:.5e} {} N·m/A",
        report.motor_torque_gain.value,
        plus_minus(report.motor_torque_gain.standard_error)
    );
    for w in &report.warnings {
        println!("  warning: {w}");
    }
    println!(
        "wrote {}, {} and {} figures/data in {}",
        output.params.display(),
        output.report.display(),
        output.figures.len(),
        args.out.display()
    );
    Ok(())
}

/// `± 1.23e-4`, or `(standard error not determined)` when the fit's covariance gave none
/// (report.json has `null` there).
fn plus_minus(standard_error: f64) -> String {
    if standard_error.is_finite() {
        format!("± {standard_error:.2e}")
    } else {
        "(standard error not determined)".to_string()
    }
}
