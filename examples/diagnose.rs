//! The discrepancy workflow end to end on a synthetic bench with a hidden effect.
//!
//!     cargo run --release --example diagnose -- --effect stribeck_friction --out out/diagnose
//!
//! Simulates the paper's bench (low-gain PID on q, a known 2–300 Hz multisine τ_ext, 16/18-bit
//! encoders, 0.02 A current noise) on the `paper` preset with its parameters perturbed by
//! ±10–20 % and one hidden effect switched on, then runs what `sinew diagnose` runs from the
//! unperturbed preset: writes `log.csv`, `report.json`, `report.md` and the SVG figures, and
//! prints whether the hidden effect was named.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use sinew::actuators::effects::{CoggingTorque, LoadCoulombFriction, StribeckFriction};
use sinew::actuators::{Effects, FrictionLaw, ParameterError, ScrewCableParameter, ScrewCableSea};
use sinew::identify::{simulate_bench, BenchConfig, BenchError, DiagnoseOptions, LogError};
use sinew_cli::diagnose::{diagnose_to_dir, verdict_text, DiagnoseRunError};
use sinew_cli::report::{self, ReportError};

/// Hide an effect in a synthetic bench log and let the workflow find it.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/diagnose")]
    out: PathBuf,
    /// The hidden effect: stribeck_friction | cogging_torque | load_coulomb_friction | none.
    #[arg(long, default_value = "stribeck_friction")]
    effect: String,
    /// Log length (s).
    #[arg(long, default_value_t = 4.0)]
    duration: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum DiagnoseExampleError {
    /// `--effect` names no effect this example can hide.
    #[error("unknown --effect {0:?} (stribeck_friction | cogging_torque | load_coulomb_friction | none)")]
    UnknownEffect(String),
    /// The perturbed preset or its hidden effect is invalid.
    #[error("the hidden model: {0}")]
    Model(#[from] ParameterError),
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
    /// The output folder could not be created (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The discrepancy workflow failed.
    #[error("the discrepancy workflow: {0}")]
    Diagnose(#[from] DiagnoseRunError),
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("diagnose: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), DiagnoseExampleError> {
    let nominal = ScrewCableSea::paper();
    let mut truth = nominal;
    let factors = [1.2, 0.85, 1.15, 1.0, 0.8, 1.1, 0.9, 1.18, 1.0];
    for (&p, f) in ScrewCableParameter::ALL.iter().take(9).zip(factors) {
        truth.set_parameter(p, nominal.parameter(p).unwrap_or(0.0) * f)?;
    }
    let mut effects = Effects::default();
    match args.effect.as_str() {
        "stribeck_friction" => {
            effects.stribeck_friction = Some(StribeckFriction {
                stiction_excess: 0.05,
                stribeck_velocity: 3.0,
            })
        }
        "cogging_torque" => {
            effects.cogging_torque = Some(CoggingTorque {
                amplitude: 0.01,
                cycles_per_revolution: 12,
                phase: 0.5,
            })
        }
        "load_coulomb_friction" => {
            effects.load_coulomb_friction = Some(LoadCoulombFriction { coulomb: 0.3 })
        }
        "none" => {}
        other => return Err(DiagnoseExampleError::UnknownEffect(other.to_string())),
    }
    let truth = truth.with_effects(effects)?;
    let log = simulate_bench(
        &truth,
        &BenchConfig {
            duration: args.duration,
            seed: args.seed,
            ..BenchConfig::default()
        },
    )?;
    report::create_dir(&args.out)?;
    let log_path = args.out.join("log.csv");
    log.write_csv(&log_path)
        .map_err(|source| DiagnoseExampleError::WriteLog {
            path: log_path.clone(),
            source,
        })?;
    let started = std::time::Instant::now();
    let output = diagnose_to_dir(
        &nominal,
        &log,
        &DiagnoseOptions {
            progress: true,
            // Sinew's own bench simulates the smooth sign of the equations: the known law.
            friction_laws: vec![FrictionLaw::Smooth],
            ..DiagnoseOptions::default()
        },
        &args.out,
        1.0,
    )?;
    let report = &output.diagnosis.report;
    println!(
        "hidden: {}; {} ({:.1} s)",
        args.effect,
        verdict_text(report.verdict),
        started.elapsed().as_secs_f64()
    );
    for e in &report.effects {
        println!(
            "  named {} ({:?}), held-out q RMSE {:.3e} → {:.3e} rad",
            e.name, e.parameters, e.evidence.heldout_rmse_before.q, e.evidence.heldout_rmse_after.q
        );
    }
    println!(
        "truth effects: {:?}; wrote {}",
        truth.effects.enabled(),
        output.markdown.display()
    );
    Ok(())
}
