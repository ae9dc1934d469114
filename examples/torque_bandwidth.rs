//! Torque bandwidth study (paper §3): the closed-loop torque frequency response of the
//! screw-nut-cable SEA and of a stiff SEA under the same optimal controller.
//!
//!     cargo run --release --example torque_bandwidth -- --out out/torque_bandwidth
//!
//! Each actuator is linearised by AD about rest with its output locked (the torque-bandwidth
//! set-up: q ≡ 0, so the motor block of the Jacobian is the torque plant). The controller is
//! the same design for both: Sinew's Riccati/DDP gain for (τ_s − τ_ref)²/τ_max² + ρ·i²/i_max²
//! at dt = 0.1 ms, with the reference fed forward through the exact steady state, so the DC
//! gain is 1. The response is T(e^{jωdt}) = c (zI − A − BK)⁻¹ B g_r (`sinew_cli::analysis`). Writes `bode.csv`,
//! `bode_magnitude.svg`, `bode_phase.svg` and `summary.json` (`bandwidth_hz`).

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use sinew::actuators::StiffSea;
use sinew::prelude::*;
use sinew_cli::analysis::{
    bandwidth_hz, locked_torque_plant, lqr_torque_controller, torque_response, AnalysisError,
};
use sinew_cli::report::{self, ReportError, Series, XAxis};

/// Closed-loop torque bandwidth of two series-elastic actuators.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/torque_bandwidth")]
    out: PathBuf,
    /// ρ in the controller's cost (τ_s − τ_ref)²/τ_max² + ρ·i²/i_max²: the same design rule for
    /// both actuators, in units of each one's peak torque τ_max = (μ)K_T·R·i_max and current
    /// limit i_max.
    #[arg(long, default_value_t = 1e-2)]
    effort_ratio: f64,
    /// Keep the smooth Coulomb friction in the linearisation. At rest tanh(c·v) makes it a
    /// viscous damper of slope c·C_f (N²·c·C_f at the joint: 923 N·m·s/rad for the paper's
    /// preset), an artefact of the smoothing rather than small-signal physics, so by default the
    /// study linearises without it.
    #[arg(long)]
    with_coulomb: bool,
}

const DT: f64 = 1e-4; // s

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum TorqueBandwidthError {
    /// The LQR torque controller of an actuator could not be designed.
    #[error("the torque controller of the {actuator}: {source}")]
    Controller {
        /// Which actuator.
        actuator: &'static str,
        /// Why.
        source: AnalysisError,
    },
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("torque_bandwidth: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), TorqueBandwidthError> {
    let mut screw = ScrewCableSea::paper();
    let mut stiff = StiffSea::preset();
    if !args.with_coulomb {
        screw.parameters.coulomb_friction = 0.0;
        stiff.parameters.coulomb_friction = 0.0;
    }
    let (sp, tp) = (&screw.parameters, &stiff.parameters);
    // (name, plant, peak torque τ_max (N·m), current limit i_max (A))
    let cases = [
        (
            "screw_cable",
            locked_torque_plant(screw, screw.spring_torque_row(), DT),
            sp.efficiency * sp.torque_constant * sp.reduction * sp.current_limit,
            sp.current_limit,
        ),
        (
            "stiff_sea",
            locked_torque_plant(stiff, stiff.spring_torque_row(), DT),
            tp.torque_constant * tp.reduction * tp.current_limit,
            tp.current_limit,
        ),
    ];
    let frequencies: Vec<f64> = (0..=400)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 400.0))
        .collect(); // 0.1 Hz – 1 kHz
    let mut rows = vec![Vec::new(); frequencies.len()];
    let mut magnitude_curves = Vec::new();
    let mut phase_curves = Vec::new();
    let mut bandwidth = serde_json::Map::new();
    let mut weights = serde_json::Map::new();
    for (name, plant, peak_torque, current_limit) in &cases {
        let (torque_weight, current_weight) = (
            1.0 / (peak_torque * peak_torque),
            args.effort_ratio / (current_limit * current_limit),
        );
        weights.insert((*name).to_string(), serde_json::json!({"torque_per_nm2": torque_weight, "current_per_a2": current_weight, "peak_torque_nm": peak_torque}));
        let controller =
            lqr_torque_controller(plant, torque_weight, current_weight, 2.0).map_err(|source| {
                TorqueBandwidthError::Controller {
                    actuator: name,
                    source,
                }
            })?;
        let dc = torque_response(plant, &controller, 0.0).norm();
        let mut magnitude = Vec::new();
        let mut phase = Vec::new();
        let mut unwrap = 0.0;
        let mut last_phase = 0.0;
        for (i, &f) in frequencies.iter().enumerate() {
            let t = torque_response(plant, &controller, f);
            let db = 20.0 * t.norm().log10();
            let mut deg = t.arg().to_degrees() + unwrap;
            if deg - last_phase > 180.0 {
                unwrap -= 360.0;
                deg -= 360.0;
            }
            last_phase = deg;
            magnitude.push((f, db));
            phase.push((f, deg));
            rows[i].extend([db, deg]);
        }
        let f_bw = bandwidth_hz(plant, &controller, &frequencies);
        let gain = controller.gain;
        let peak = magnitude
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "{name:12}: −3 dB torque bandwidth {}, resonance peak {peak:+.2} dB, DC gain {dc:.4}, K = [{:.4} A/rad, {:.5} A·s/rad]",
            f_bw.map_or_else(|| "not reached".to_string(), |f| format!("{f:7.2} Hz")),
            gain[0],
            gain[1]
        );
        bandwidth.insert((*name).to_string(), serde_json::json!(f_bw));
        magnitude_curves.push((*name, magnitude));
        phase_curves.push((*name, phase));
    }

    report::create_dir(&args.out)?;
    let csv_rows: Vec<Vec<f64>> = frequencies
        .iter()
        .zip(&rows)
        .map(|(f, r)| std::iter::once(*f).chain(r.iter().copied()).collect())
        .collect();
    report::write_csv(
        &args.out.join("bode.csv"),
        &[
            "f_hz",
            "screw_cable_db",
            "screw_cable_deg",
            "stiff_sea_db",
            "stiff_sea_deg",
        ],
        &csv_rows,
    )?;
    let series = |curves: &[(&'static str, Vec<(f64, f64)>)]| -> Vec<(String, Vec<(f64, f64)>)> {
        curves
            .iter()
            .map(|(n, c)| (n.replace('_', " "), c.clone()))
            .collect()
    };
    for (file, title, unit, curves) in [
        (
            "bode_magnitude.svg",
            "Closed-loop torque response |τ_s/τ_ref|",
            "magnitude (dB)",
            series(&magnitude_curves),
        ),
        (
            "bode_phase.svg",
            "Closed-loop torque response, phase",
            "phase (deg)",
            series(&phase_curves),
        ),
    ] {
        let s: Vec<Series<'_>> = curves
            .iter()
            .map(|(n, c)| Series { name: n, points: c })
            .collect();
        report::line_plot(&args.out.join(file), title, "f (Hz)", unit, XAxis::Log, &s)?;
    }
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "bandwidth_hz": bandwidth,
            "controller": {"effort_ratio": args.effort_ratio, "weights": weights, "dt_s": DT},
            "coulomb_friction_in_linearisation": args.with_coulomb,
            "open_loop_locked_resonance_hz": {
                "screw_cable": (sp.stiffness / (sp.reduction * sp.reduction * sp.motor_inertia)).sqrt() / (2.0 * PI),
                "stiff_sea": stiff.locked_natural_frequency() / (2.0 * PI),
            },
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
