//! `sinew evaluate`: a fitted model scored on named-column logs
//! ([`crate::servo::evaluate_to_dir`]).

use std::path::PathBuf;

use sinew::identify::model::BuiltinModel;

use crate::error::CliError;
use crate::servo::{evaluate_to_dir, read_servo_logs, read_servo_params};

/// The arguments of `sinew evaluate`.
#[derive(clap::Args)]
pub struct EvaluateArgs {
    /// The model (servo-pendulum).
    #[arg(long)]
    pub model: String,
    /// Its parameter file (params.toml as `sinew diagnose` writes it).
    #[arg(long)]
    pub params: PathBuf,
    /// The logs (CSV with named columns and `# key = value` headers).
    #[arg(long, num_args = 1.., required = true)]
    pub data: Vec<PathBuf>,
    /// `signal=column` where a log's column names differ from the model's.
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `sinew evaluate`: prints MAE and RMSE per log and their mean.
pub fn run(args: &EvaluateArgs) -> Result<(), CliError> {
    BuiltinModel::from_name(&args.model)?;
    let params = read_servo_params(&args.params)?;
    let logs = read_servo_logs(&args.data, &args.columns)?;
    let summary = evaluate_to_dir(&params, &logs, &args.out)?;
    for l in &summary.logs {
        println!(
            "  {:<40} MAE {:7.2} mrad  RMSE {:7.2} mrad",
            l.file,
            1e3 * l.mae_rad,
            1e3 * l.rmse_rad
        );
    }
    println!(
        "mean MAE {:.2} mrad over {} logs; wrote {}",
        1e3 * summary.mean_mae_rad,
        summary.logs.len(),
        args.out.join("evaluation.json").display()
    );
    Ok(())
}
