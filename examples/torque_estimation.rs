//! Online joint-torque estimation on static load points (paper Fig. 7).
//!
//!     cargo run --release --example torque_estimation -- --out out/torque_estimation
//!
//! Known masses hang from the joint at several angles (τ_ext = −m·g·l·sin q). The truth has
//! cables of different stiffness (the paper's §4.1 defect) and a joint encoder mounted
//! slightly off; the estimators know only the nominal (paper) model. Each point is held 2 s at
//! 1 kHz. Three estimates of τ_ext: from the two encoders through the spring model (precise,
//! biased), from the current through the full model (unbiased, noisy), and the two fused by a
//! Kalman filter that learns the spring estimate's bias. Writes `points.csv` (per point: true
//! torque and the mean and standard deviation of each estimate over its static part),
//! `estimates.svg` (estimate against truth, like Fig. 7) and `summary.json` (each
//! estimator's RMSE).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use serde::Serialize;
use sinew::actuators::effects::AsymmetricStiffness;
use sinew::actuators::{Effects, ParameterError, ScrewCableSea};
use sinew::identify::torque::{
    current_torque_estimate, spring_torque_estimate, static_load_measurements,
    FusedTorqueEstimator, FusionNoise, StaticLoad, StaticLoadSensors,
};
use sinew::identify::SensorModel;
use sinew_cli::report::{self, ReportError, Series, XAxis};

/// Torque estimation from encoders, current and both, on static load points.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/torque_estimation")]
    out: PathBuf,
    /// Joint encoder mounting offset (rad).
    #[arg(long, default_value_t = 5e-4)]
    encoder_offset: f64,
    /// k₊ − k₋ of the true cables, as a fraction of k.
    #[arg(long, default_value_t = 0.2)]
    asymmetry: f64,
    /// Current measurement noise (A).
    #[arg(long, default_value_t = 0.05)]
    current_noise: f64,
}

#[derive(Serialize)]
struct Summary {
    points: usize,
    samples_per_point: usize,
    rmse_spring: f64,
    rmse_current: f64,
    rmse_fused: f64,
}

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum TorqueEstimationError {
    /// `--asymmetry` makes the preset's spring invalid.
    #[error("--asymmetry {asymmetry}: {source}")]
    Asymmetry {
        /// The `--asymmetry` given.
        asymmetry: f64,
        /// What the model said.
        source: ParameterError,
    },
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("torque_estimation: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), TorqueEstimationError> {
    let nominal = ScrewCableSea::paper();
    let truth = nominal
        .with_effects(Effects {
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: args.asymmetry * nominal.parameters.stiffness,
            }),
            ..Effects::default()
        })
        .map_err(|source| TorqueEstimationError::Asymmetry {
            asymmetry: args.asymmetry,
            source,
        })?;
    let sensors = StaticLoadSensors {
        sensors: SensorModel {
            motor_encoder_counts: 1 << 16,
            joint_encoder_counts: 1 << 18,
            current_noise: args.current_noise,
        },
        joint_encoder_offset: args.encoder_offset,
    };
    // Five masses on a 0.3 m lever, each at four angles ("each color a different load").
    let mut loads = Vec::new();
    for mass in [0.5, 1.0, 2.0, 3.0, 4.0] {
        for q in [-0.8f64, -0.3, 0.4, 0.9] {
            loads.push(StaticLoad {
                q,
                external_torque: -mass * 9.81 * 0.3 * q.sin(),
            });
        }
    }
    let samples = 2000;
    let data = static_load_measurements(&truth, &loads, samples, &sensors, 1);
    // Noise levels of the filter: the spring estimate's quantisation (k × joint count / √12)
    // and R·μK_T·σ_i for the current.
    let p = &nominal.parameters;
    let noise = FusionNoise {
        spring: p.stiffness * std::f64::consts::TAU / (1u64 << 18) as f64 / 12f64.sqrt(),
        current: p.reduction * p.efficiency * p.torque_constant * args.current_noise,
        torque_rate: 20.0,
        bias_rate: 1.0,
    };
    let mut fused = FusedTorqueEstimator::new(noise, 1e-3);

    let mut rows = Vec::new();
    let mut squares = [0.0; 3];
    let mut count = 0;
    let (mut spring_points, mut current_points, mut fused_points, mut truth_line) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (point, chunk) in data.chunks(samples).enumerate() {
        let mut sums = [[0.0; 2]; 3];
        let mut n = 0.0;
        for (k, (tau, m)) in chunk.iter().enumerate() {
            let estimates = [
                spring_torque_estimate(&nominal, m),
                current_torque_estimate(&nominal, m),
                0.0,
            ];
            let estimates = [
                estimates[0],
                estimates[1],
                fused.update(estimates[0], estimates[1]),
            ];
            // The static part: the last three quarters of the point.
            if k >= samples / 4 {
                for (j, e) in estimates.iter().enumerate() {
                    squares[j] += (e - tau).powi(2);
                    sums[j][0] += e;
                    sums[j][1] += e * e;
                }
                n += 1.0;
                count += 1;
            }
        }
        let tau = chunk[0].0;
        let mut row = vec![point as f64, loads[point].q, tau];
        for (j, s) in sums.iter().enumerate() {
            let mean = s[0] / n;
            let std = (s[1] / n - mean * mean).max(0.0).sqrt();
            row.extend([mean, std]);
            [&mut spring_points, &mut current_points, &mut fused_points][j].push((tau, mean));
        }
        truth_line.push((tau, tau));
        rows.push(row);
    }
    let rmse = squares.map(|s| (s / count as f64).sqrt());
    report::create_dir(&args.out)?;
    report::write_csv(
        &args.out.join("points.csv"),
        &[
            "point",
            "q",
            "tau_ext",
            "spring_mean",
            "spring_std",
            "current_mean",
            "current_std",
            "fused_mean",
            "fused_std",
        ],
        &rows,
    )?;
    truth_line.sort_by(|a, b| a.0.total_cmp(&b.0));
    for points in [&mut spring_points, &mut current_points, &mut fused_points] {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    report::line_plot(
        &args.out.join("estimates.svg"),
        "Estimated vs known joint torque on static load points (Fig. 7)",
        "known τ_ext (N·m)",
        "estimated τ_ext (N·m)",
        XAxis::Linear,
        &[
            Series {
                name: "truth",
                points: &truth_line,
            },
            Series {
                name: "encoders (spring model)",
                points: &spring_points,
            },
            Series {
                name: "current (full model)",
                points: &current_points,
            },
            Series {
                name: "fused (Kalman)",
                points: &fused_points,
            },
        ],
    )?;
    let summary = Summary {
        points: loads.len(),
        samples_per_point: samples,
        rmse_spring: rmse[0],
        rmse_current: rmse[1],
        rmse_fused: rmse[2],
    };
    report::write_json(&args.out.join("summary.json"), &summary)?;
    println!(
        "{} static points: τ_ext RMSE from encoders {:.3} N·m (biased), from current {:.3} N·m (noisy), fused {:.3} N·m; wrote {}",
        summary.points,
        rmse[0],
        rmse[1],
        rmse[2],
        args.out.display()
    );
    Ok(())
}
