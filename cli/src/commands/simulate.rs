//! `sinew simulate`: a synthetic bench log from a model under the paper's low-gain PID.

use std::path::PathBuf;

use sinew::identify::{simulate_bench, BenchConfig, Excitation};

use super::model::load_model;
use crate::error::CliError;

/// The arguments of `sinew simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    /// The actuator model (screw-cable).
    #[arg(long, default_value = "screw-cable")]
    pub model: String,
    /// Shipped preset: paper | romeo-code (ignored with --params).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// A parameter file (TOML, model = "screw-cable"); its [effects] tables switch effects on.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Log length (s).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Sample rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// q reference: default (chirp + speed plateaus) | chirp | multisine | prbs | plateaus.
    #[arg(long, default_value = "default")]
    pub excitation: String,
    /// Amplitude of the q reference (rad; speed in rad/s for plateaus).
    #[arg(long, default_value_t = 0.15)]
    pub amplitude: f64,
    /// Amplitude of the known external torque multisine, 2–300 Hz (N·m; 0: no tau_ext).
    #[arg(long, default_value_t = 1.0)]
    pub tau_ext: f64,
    /// Motor encoder counts per revolution (0: no quantisation).
    #[arg(long, default_value_t = 65536)]
    pub motor_counts: u32,
    /// Joint encoder counts per revolution (0: no quantisation).
    #[arg(long, default_value_t = 262144)]
    pub joint_counts: u32,
    /// Standard deviation of the current measurement noise (A).
    #[arg(long, default_value_t = 0.02)]
    pub current_noise: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The CSV file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// The q reference `--excitation` names.
fn excitation(args: &SimulateArgs) -> Result<Excitation, CliError> {
    let amplitude = args.amplitude;
    Ok(match args.excitation.as_str() {
        "default" => BenchConfig::default().reference,
        "chirp" => Excitation::Chirp {
            amplitude,
            start_frequency: 0.05,
            end_frequency: 4.0,
            duration: args.duration.max(1e-3),
        },
        "multisine" => Excitation::Multisine {
            amplitude,
            frequencies: Excitation::log_frequencies(0.1, 5.0, 12),
        },
        "prbs" => Excitation::Prbs {
            amplitude,
            bit_period: 0.2,
            order: 7,
        },
        "plateaus" => Excitation::SpeedPlateaus {
            speeds: vec![amplitude / 3.0, amplitude],
            plateau: 0.5,
        },
        other => {
            return Err(CliError::Usage(format!(
            "unknown excitation `{other}` (expected default, chirp, multisine, prbs or plateaus)"
        )))
        }
    })
}

/// Runs `sinew simulate`: writes the log and prints its size and peaks.
pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let sea = load_model(&args.model, &args.preset, args.params.as_deref())?;
    let config = BenchConfig {
        duration: args.duration,
        sample_rate: args.rate,
        reference: excitation(args)?,
        external_torque: (args.tau_ext != 0.0).then(|| Excitation::Multisine {
            amplitude: args.tau_ext,
            frequencies: Excitation::log_frequencies(2.0, 300.0, 24),
        }),
        motor_encoder_counts: args.motor_counts,
        joint_encoder_counts: args.joint_counts,
        current_noise: args.current_noise,
        seed: args.seed,
        ..BenchConfig::default()
    };
    let log = simulate_bench(&sea, &config)?;
    log.write_csv(&args.out).map_err(CliError::WriteLog)?;
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    println!(
        "{}: {} samples at {} Hz, effects [{}], |q| ≤ {:.3} rad, |i| ≤ {:.2} A",
        args.out.display(),
        log.len(),
        args.rate,
        sea.effects.enabled().join(", "),
        peak(&log.q),
        peak(&log.current)
    );
    Ok(())
}
