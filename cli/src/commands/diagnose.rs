//! `sinew diagnose`: the discrepancy workflow on one screw-cable bench log
//! ([`crate::diagnose::diagnose_to_dir`]) or on several servo-pendulum logs
//! ([`crate::servo::servo_diagnose_to_dir`]).

use std::path::PathBuf;

use sinew::actuators::FrictionLaw;
use sinew::identify::servo::diagnose::ServoDiagnoseOptions;
use sinew::identify::servo::SERVO_PENDULUM;
use sinew::identify::{BenchLog, DiagnoseOptions};

use super::model::load_model;
use crate::diagnose::{diagnose_to_dir, verdict_text};
use crate::error::CliError;
use crate::servo::{read_servo_logs, servo_diagnose_to_dir};

/// The arguments of `sinew diagnose`.
#[derive(clap::Args)]
pub struct DiagnoseArgs {
    /// The actuator model: screw-cable (one bench log) or servo-pendulum (named-column
    /// logs with `# key = value` headers, several at once).
    #[arg(long, default_value = "screw-cable")]
    pub model: String,
    /// The log(s) (CSV); servo-pendulum takes several.
    #[arg(long, num_args = 1.., required = true)]
    pub data: Vec<PathBuf>,
    /// servo-pendulum: `signal=column` where a log's column names differ from the
    /// model's (goal_position, torque_enable, position, t), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// servo-pendulum: cross-validation folds by log of the effect selection (log i is
    /// held out in fold i mod folds).
    #[arg(long, default_value_t = 3)]
    pub folds: usize,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The nominal model from a parameter file (default: --preset).
    #[arg(long)]
    pub initial: Option<PathBuf>,
    /// The nominal model from a shipped preset: paper | romeo-code.
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Seconds of log the fits use (from its start; held-out errors use all of it).
    #[arg(long, default_value_t = 6.0)]
    pub fit_duration: f64,
    /// Motor revolutions per screw revolution (for position-dependent friction).
    #[arg(long, default_value_t = 1.0)]
    pub screw_ratio: f64,
    /// Current measurement noise of the bench (A, standard deviation; default: estimated
    /// from the log's current column).
    #[arg(long)]
    pub current_noise: Option<f64>,
    /// Encoder counts per revolution: motor,joint (default: estimated from the log's
    /// quantisation steps; 0: not quantised).
    #[arg(long, value_delimiter = ',')]
    pub encoder_counts: Option<Vec<u32>>,
    /// Motor encoder resolution in bits per motor revolution (overrides --encoder-counts).
    #[arg(long)]
    pub encoder_bits_motor: Option<u32>,
    /// Joint encoder resolution in bits per joint revolution (overrides --encoder-counts).
    #[arg(long)]
    pub encoder_bits_joint: Option<u32>,
    /// Dry-friction law: auto (the one whose nominal fit explains the log best), smooth or
    /// stick-slip.
    #[arg(long, default_value = "auto")]
    pub friction: String,
}

/// Runs `sinew diagnose`: prints the verdict, the effects added with their evidence and the
/// held-out errors before and after.
pub fn run(args: &DiagnoseArgs) -> Result<(), CliError> {
    if args.model == SERVO_PENDULUM {
        return run_servo(args);
    }
    let nominal = load_model(&args.model, &args.preset, args.initial.as_deref())?;
    let [data] = args.data.as_slice() else {
        return Err(CliError::Usage(format!(
            "model `{}` is diagnosed from one bench log, {} given",
            args.model,
            args.data.len()
        )));
    };
    let options = DiagnoseOptions {
        fit_duration: args.fit_duration,
        screw_ratio: args.screw_ratio,
        current_noise: args.current_noise,
        motor_encoder_counts: encoder_bits(args.encoder_bits_motor).or_else(|| {
            args.encoder_counts
                .as_ref()
                .and_then(|c| c.first().copied())
        }),
        joint_encoder_counts: encoder_bits(args.encoder_bits_joint)
            .or_else(|| args.encoder_counts.as_ref().and_then(|c| c.get(1).copied())),
        friction_laws: friction_laws(&args.friction)?,
        progress: true,
        ..DiagnoseOptions::default()
    };
    let log = BenchLog::from_csv_file(data)?;
    let output = diagnose_to_dir(&nominal, &log, &options, &args.out, 2.0)?;
    let report = &output.diagnosis.report;
    println!("{}: {}", data.display(), verdict_text(report.verdict));
    println!(
        "friction law {}; sensors: motor encoder {} counts/rev, joint encoder {} counts/rev, \
         current noise {:.3e} A (estimated: {})",
        report.friction_law,
        report.sensors.motor_encoder_counts,
        report.sensors.joint_encoder_counts,
        report.sensors.current_noise,
        if report.sensors_estimated.is_empty() {
            "none".to_string()
        } else {
            report.sensors_estimated.join(", ")
        }
    );
    for timing in &report.timings {
        println!("  {:>7.1} s  {}", timing.seconds, timing.step);
    }
    for e in &report.effects {
        println!(
            "  + {:<28} ΔBIC {:>9.1}  held-out q RMSE {:.3e} → {:.3e} rad  {:?}",
            e.name,
            e.evidence.criterion_gain,
            e.evidence.heldout_rmse_before.q,
            e.evidence.heldout_rmse_after.q,
            e.parameters
        );
    }
    println!(
        "held-out RMSE q {:.3e} → {:.3e} rad (final model's noise floor {:.3e}), θm {:.3e} → {:.3e} rad (noise floor {:.3e})\nwrote {} and {}",
        report.rmse_before.q,
        report.rmse_after.q,
        report.noise_floor.q,
        report.rmse_before.theta_m,
        report.rmse_after.theta_m,
        report.noise_floor.theta_m,
        output.report.display(),
        output.markdown.display()
    );
    Ok(())
}

/// `sinew diagnose --model servo-pendulum`.
fn run_servo(args: &DiagnoseArgs) -> Result<(), CliError> {
    let logs = read_servo_logs(&args.data, &args.columns)?;
    let options = ServoDiagnoseOptions {
        folds: args.folds,
        ..ServoDiagnoseOptions::default()
    };
    let output = servo_diagnose_to_dir(&logs, &options, &args.out)?;
    let r = &output.report;
    let verdict = serde_json::to_value(r.verdict)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    println!(
        "{verdict}: effects [{}]; held-out mean MAE {:.2} → {:.2} mrad ({} logs, {:.2} s)\nwrote {}, {} and {}",
        r.effects.join(", "),
        1e3 * r.nominal_heldout_mae_rad,
        1e3 * r.final_heldout_mae_rad,
        logs.len(),
        r.total_seconds,
        output.params.display(),
        output.json.display(),
        output.markdown.display()
    );
    Ok(())
}

/// `--friction`: the laws the nominal fit tries.
fn friction_laws(text: &str) -> Result<Vec<FrictionLaw>, CliError> {
    match text {
        "auto" => Ok(vec![FrictionLaw::Smooth, FrictionLaw::StickSlip]),
        "smooth" => Ok(vec![FrictionLaw::Smooth]),
        "stick-slip" | "stick_slip" => Ok(vec![FrictionLaw::StickSlip]),
        other => Err(CliError::Usage(format!(
            "--friction `{other}`: expected auto, smooth or stick-slip"
        ))),
    }
}

/// Counts per revolution of a `bits`-bit encoder.
fn encoder_bits(bits: Option<u32>) -> Option<u32> {
    bits.map(|b| 1u32.checked_shl(b).unwrap_or(0))
}
