//! The `sinew` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use sinew::actuators::{FrictionLaw, ScrewCableSea, StiffSea};
use sinew::benchmarks::{self, BenchProblem};
use sinew::can::candump::CandumpWriter;
use sinew::can::node::{Node, NodeConfig};
use sinew::can::profile::FrameProfile;
use sinew::can::protocol::NodeId;
use sinew::can::{
    open_transport_with, FrameFormat, Logged, Transport, TransportSpec, UdpTransport,
};
use sinew::ddp::{Mode, Options};
use sinew::diagnosis::{diagnose_to_dir, verdict_text};
use sinew::executor::{
    sim_estimator, ExternalTorqueInput, FeedbackLaw, SafeMode, SimBackend, SimConfig,
};
use sinew::identification::{identify_to_dir, parse_free};
use sinew::identify::model::BuiltinModel;
use sinew::identify::servo::diagnose::ServoDiagnoseOptions;
use sinew::identify::servo::SERVO_PENDULUM;
use sinew::identify::{
    simulate_bench, BenchConfig, BenchLog, DiagnoseOptions, Excitation, FitOptions,
};
use sinew::prelude::*;
use sinew::servo_workflow::{
    evaluate_to_dir, read_servo_logs, read_servo_params, servo_diagnose_to_dir,
};

#[path = "../cli/mit_node.rs"]
mod mit_node;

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
        /// unicycle | unicycle-boxed | lqr | actuator-b | actuator-c | point-mass-constrained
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
        /// actuator-b only: the spring-deflection limit |θm/R − q| ≤ D on knots 1..T (rad; the
        /// unconstrained peak is 7.6e-4 rad).
        #[arg(long, value_name = "D")]
        deflection_limit: Option<f64>,
    },
    /// Make a synthetic bench log (CSV: t [s], current [A], theta_m [rad], q [rad], tau_ext
    /// [N·m]): the model under the paper's low-gain PID on q following an excitation, with
    /// encoder quantisation and current noise.
    Simulate {
        /// The actuator model (screw-cable).
        #[arg(long, default_value = "screw-cable")]
        model: String,
        /// Shipped preset: paper | romeo-code (ignored with --params).
        #[arg(long, default_value = "paper")]
        preset: String,
        /// A parameter file (TOML, model = "screw-cable"); its [effects] tables switch effects on.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Log length (s).
        #[arg(long, default_value_t = 10.0)]
        duration: f64,
        /// Sample rate (Hz).
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// q reference: default (chirp + speed plateaus) | chirp | multisine | prbs | plateaus.
        #[arg(long, default_value = "default")]
        excitation: String,
        /// Amplitude of the q reference (rad; speed in rad/s for plateaus).
        #[arg(long, default_value_t = 0.15)]
        amplitude: f64,
        /// Amplitude of the known external torque multisine, 2–300 Hz (N·m; 0: no tau_ext).
        #[arg(long, default_value_t = 1.0)]
        tau_ext: f64,
        /// Motor encoder counts per revolution (0: no quantisation).
        #[arg(long, default_value_t = 65536)]
        motor_counts: u32,
        /// Joint encoder counts per revolution (0: no quantisation).
        #[arg(long, default_value_t = 262144)]
        joint_counts: u32,
        /// Standard deviation of the current measurement noise (A).
        #[arg(long, default_value_t = 0.02)]
        current_noise: f64,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The CSV file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Fit a model to a bench log (output error over re-initialised windows, Levenberg–
    /// Marquardt): writes params.toml (a loadable preset), report.json (parameters, standard
    /// errors, correlations, held-out RMSE per signal, warnings) and overlay SVG/CSV in --out.
    Identify {
        /// The actuator model (screw-cable).
        #[arg(long, default_value = "screw-cable")]
        model: String,
        /// The bench log (CSV).
        #[arg(long)]
        data: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Start values and effects from a parameter file (default: --preset).
        #[arg(long)]
        initial: Option<PathBuf>,
        /// Start values from a shipped preset: paper | romeo-code.
        #[arg(long, default_value = "paper")]
        preset: String,
        /// Parameters to fit, comma-separated (default: all but reduction and efficiency).
        #[arg(long, value_delimiter = ',')]
        free: Vec<String>,
        /// Dry-friction law of the simulations: smooth (tanh of the model's sign sharpness) or
        /// stick-slip (default: the start model's, `smooth` unless its file says otherwise).
        #[arg(long, value_enum)]
        friction: Option<FrictionArg>,
        /// Window length (s).
        #[arg(long, default_value_t = 0.04)]
        window: f64,
        /// Every n-th window is held out for validation (0: none).
        #[arg(long, default_value_t = 5)]
        holdout_every: usize,
    },
    /// Find where a model and a bench log disagree and name the missing effect: fits the
    /// nominal model, scores every effect of the library by refitting the model plus that
    /// effect, adds effects while one pays (ΔBIC > 10 with effective N, held-out gain,
    /// plausibility) and writes report.json, report.md and SVG figures in --out.
    Diagnose {
        /// The actuator model: screw-cable (one bench log) or servo-pendulum (named-column
        /// logs with `# key = value` headers, several at once).
        #[arg(long, default_value = "screw-cable")]
        model: String,
        /// The log(s) (CSV); servo-pendulum takes several.
        #[arg(long, num_args = 1.., required = true)]
        data: Vec<PathBuf>,
        /// servo-pendulum: `signal=column` where a log's column names differ from the
        /// model's (goal_position, torque_enable, position, t), comma-separated.
        #[arg(long, value_delimiter = ',')]
        columns: Vec<String>,
        /// servo-pendulum: cross-validation folds by log of the effect selection (log i is
        /// held out in fold i mod folds).
        #[arg(long, default_value_t = 3)]
        folds: usize,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// The nominal model from a parameter file (default: --preset).
        #[arg(long)]
        initial: Option<PathBuf>,
        /// The nominal model from a shipped preset: paper | romeo-code.
        #[arg(long, default_value = "paper")]
        preset: String,
        /// Seconds of log the fits use (from its start; held-out errors use all of it).
        #[arg(long, default_value_t = 6.0)]
        fit_duration: f64,
        /// Motor revolutions per screw revolution (for position-dependent friction).
        #[arg(long, default_value_t = 1.0)]
        screw_ratio: f64,
        /// Current measurement noise of the bench (A, standard deviation; default: estimated
        /// from the log's current column).
        #[arg(long)]
        current_noise: Option<f64>,
        /// Encoder counts per revolution: motor,joint (default: estimated from the log's
        /// quantisation steps; 0: not quantised).
        #[arg(long, value_delimiter = ',')]
        encoder_counts: Option<Vec<u32>>,
        /// Motor encoder resolution in bits per motor revolution (overrides --encoder-counts).
        #[arg(long)]
        encoder_bits_motor: Option<u32>,
        /// Joint encoder resolution in bits per joint revolution (overrides --encoder-counts).
        #[arg(long)]
        encoder_bits_joint: Option<u32>,
        /// Dry-friction law: auto (the one whose nominal fit explains the log best), smooth or
        /// stick-slip.
        #[arg(long, default_value = "auto")]
        friction: String,
    },
    /// Score a fitted model on logs: simulates each log closed-loop from its first sample
    /// (inputs goal_position and torque_enable) and writes evaluation.json ({"logs": [{"file",
    /// "mae_rad", "rmse_rad"}], "mean_mae_rad"}; MAE = mean over samples of |q_sim − q_log|)
    /// and one measured-vs-simulated q figure per log in --out.
    Evaluate {
        /// The model (servo-pendulum).
        #[arg(long)]
        model: String,
        /// Its parameter file (params.toml as `sinew diagnose` writes it).
        #[arg(long)]
        params: PathBuf,
        /// The logs (CSV with named columns and `# key = value` headers).
        #[arg(long, num_args = 1.., required = true)]
        data: Vec<PathBuf>,
        /// `signal=column` where a log's column names differ from the model's.
        #[arg(long, value_delimiter = ',')]
        columns: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a virtual actuator board: the 5 kHz feedback law, the Kalman filter and a simulated
    /// plant behind the CAN FD protocol (can/README.md), until the host is silent for
    /// `--idle-exit` seconds. Prints `listening on ADDR` first, a summary at the end. With
    /// `--protocol mit`: a simulated MIT-protocol motor instead (docs/mit_protocol.md), its
    /// 20 kHz impedance loop on the plant.
    Node(NodeArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum NodeActuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum NodeClock {
    /// The host's sync frames drive the board's clock (simulated time, reproducible).
    Lockstep,
    /// The board ticks at the feedback rate against the wall clock.
    Realtime,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum NodeProtocol {
    /// Sinew's CAN FD protocol: the board runs the policy's feedback law and Kalman filter.
    Sinew,
    /// The MIT mini-cheetah protocol (CubeMars AK series): impedance commands, 20 kHz loop.
    Mit,
}

#[derive(clap::Args)]
struct NodeArgs {
    /// The frame protocol.
    #[arg(long, value_enum, default_value_t = NodeProtocol::Sinew)]
    protocol: NodeProtocol,
    /// MIT: the motor model whose ranges the frames use (can/mit_motors.toml).
    #[arg(long, default_value = "sinew-stiff-sea")]
    mit_model: String,
    /// MIT, lock-step: simulated time each command runs the motor for (µs), the host's bus
    /// period.
    #[arg(long, default_value_t = 200.0)]
    period_us: f64,
    /// MIT: no output-encoder frame (id 0x400 + motor id, q as f32 rad) after each reply.
    #[arg(long)]
    no_joint_encoder: bool,
    /// udp:HOST:PORT (listen there; port 0 picks one) or can:IFACE (SocketCAN, needs the
    /// `socketcan` feature).
    #[arg(long)]
    transport: String,
    /// Node id (1–127).
    #[arg(long, default_value_t = 1)]
    node_id: u8,
    /// The simulated plant (its preset, unbiased).
    #[arg(long, value_enum, default_value_t = NodeActuator::ScrewCable)]
    actuator: NodeActuator,
    /// Who drives the board's clock.
    #[arg(long, value_enum, default_value_t = NodeClock::Lockstep)]
    clock: NodeClock,
    /// Seed of the simulated current noise.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Exit after this long without a frame from the host (s); MIT: counted from the first
    /// command (before it the motor waits 30 s at least).
    #[arg(long, default_value_t = 2.0)]
    idle_exit: f64,
    /// Write the traffic as a candump log to this file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write summary.json (the board's counters) to this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The board's end of `--transport` (a UDP socket listening, SocketCAN), logged with
/// `--log`; prints where it listens.
fn board_link(args: &NodeArgs) -> Result<Box<dyn Transport>, Box<dyn std::error::Error>> {
    let spec: TransportSpec = args.transport.parse()?;
    let link: Box<dyn Transport> = match &spec {
        TransportSpec::Udp(addr) => {
            let udp = UdpTransport::listen(addr)?;
            // Say where: a port 0 request gets a free one.
            println!("listening on {}", udp.local_addr()?);
            Box::new(udp)
        }
        other => {
            // The MIT protocol is classic CAN; the Sinew protocol CAN FD.
            let format = match args.protocol {
                NodeProtocol::Mit => FrameFormat::Classic,
                NodeProtocol::Sinew => FrameFormat::Fd,
            };
            let link = open_transport_with(other, true, format)?;
            println!("listening on {}", args.transport);
            link
        }
    };
    Ok(match &args.log {
        Some(path) => Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?)),
        None => link,
    })
}

/// The board's loop on a `plant` (R (–), k (N·m/rad), current limit (A)).
fn run_node<M>(
    args: &NodeArgs,
    plant: M,
    linear: M,
    (reduction, stiffness, current_limit): (f64, f64, f64),
) -> Result<(), Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
{
    let node = NodeId::new(args.node_id)
        .ok_or_else(|| format!("node id {} is not in 1–127", args.node_id))?;
    if !(args.idle_exit.is_finite() && args.idle_exit > 0.0) {
        return Err(format!("--idle-exit {} s must be finite and > 0", args.idle_exit).into());
    }
    let mut link = board_link(args)?;
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let config = NodeConfig::new(node);
    let estimator = sim_estimator(linear, reduction, stiffness, &sim, config.feedback_rate_hz)?;
    let law = FeedbackLaw::symmetric(SVector::from([current_limit]), SafeMode::ZeroInput)?;
    let mut board = Node::new(
        config,
        FrameProfile::two_mass(),
        law,
        estimator,
        SimBackend::new(plant, sim),
    )?;
    let idle = Duration::from_secs_f64(args.idle_exit);
    match args.clock {
        NodeClock::Lockstep => board.run_lockstep(&mut link, idle)?,
        NodeClock::Realtime => board.run_realtime(&mut link, None, idle)?,
    }
    let c = board.counters();
    println!(
        "node {}: {:.4} s of board time; {} frames received, {} policies applied, refused {} malformed, {} bad values, {} stale, {} incomplete publications, {} watchdog trips",
        args.node_id,
        board.time(),
        c.received,
        c.applied,
        c.malformed,
        c.bad_values,
        c.stale,
        c.incomplete,
        c.watchdog_trips
    );
    if let Some(out) = &args.out {
        sinew::report::create_dir(out)?;
        sinew::report::write_json(
            &out.join("summary.json"),
            &serde_json::json!({
                "node_id": args.node_id,
                "actuator": format!("{:?}", args.actuator),
                "clock": format!("{:?}", args.clock),
                "board_time_s": board.time(),
                "received": c.received,
                "applied": c.applied,
                "malformed": c.malformed,
                "bad_values": c.bad_values,
                "stale": c.stale,
                "incomplete": c.incomplete,
                "watchdog_trips": c.watchdog_trips,
            }),
        )?;
    }
    Ok(())
}

fn node_command(args: &NodeArgs) -> Result<(), Box<dyn std::error::Error>> {
    if args.protocol == NodeProtocol::Mit {
        return match args.actuator {
            NodeActuator::ScrewCable => {
                let plant = ScrewCableSea::paper();
                let p = plant.parameters;
                mit_node::run(
                    args,
                    plant,
                    (p.reduction, p.torque_constant, p.current_limit),
                )
            }
            NodeActuator::StiffSea => {
                let plant = StiffSea::preset();
                let p = plant.parameters;
                mit_node::run(
                    args,
                    plant,
                    (p.reduction, p.torque_constant, p.current_limit),
                )
            }
        };
    }
    match args.actuator {
        NodeActuator::ScrewCable => {
            let plant = ScrewCableSea::paper();
            let mut linear = plant;
            linear.parameters.coulomb_friction = 0.0; // friction enters the filter as noise
            let p = plant.parameters;
            run_node(
                args,
                plant,
                linear,
                (p.reduction, p.stiffness, p.current_limit),
            )
        }
        NodeActuator::StiffSea => {
            let plant = StiffSea::preset();
            let mut linear = plant;
            linear.parameters.coulomb_friction = 0.0;
            let p = plant.parameters;
            run_node(
                args,
                plant,
                linear,
                (p.reduction, p.stiffness, p.current_limit),
            )
        }
    }
}

/// A preset or a parameter file.
fn load_model(model: &str, preset: &str, file: Option<&PathBuf>) -> Result<ScrewCableSea, String> {
    if model != "screw-cable" {
        return Err(format!(
            "unknown model `{model}` (expected screw-cable, or {SERVO_PENDULUM} for diagnose and evaluate)"
        ));
    }
    match (file, preset) {
        (Some(path), _) => ScrewCableSea::from_toml_file(path).map_err(|e| e.to_string()),
        (None, "paper") => Ok(ScrewCableSea::paper()),
        (None, "romeo-code") => Ok(ScrewCableSea::romeo_code()),
        (None, other) => Err(format!(
            "unknown preset `{other}` (expected paper or romeo-code)"
        )),
    }
}

#[allow(clippy::too_many_arguments)]
fn simulate_command(
    model: &str,
    preset: &str,
    params: Option<&PathBuf>,
    duration: f64,
    rate: f64,
    excitation: &str,
    amplitude: f64,
    tau_ext: f64,
    counts: (u32, u32),
    current_noise: f64,
    seed: u64,
    out: &Path,
) -> Result<String, String> {
    let sea = load_model(model, preset, params)?;
    let reference = match excitation {
        "default" => BenchConfig::default().reference,
        "chirp" => Excitation::Chirp {
            amplitude,
            start_frequency: 0.05,
            end_frequency: 4.0,
            duration: duration.max(1e-3),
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
            return Err(format!(
            "unknown excitation `{other}` (expected default, chirp, multisine, prbs or plateaus)"
        ))
        }
    };
    let config = BenchConfig {
        duration,
        sample_rate: rate,
        reference,
        external_torque: (tau_ext != 0.0).then(|| Excitation::Multisine {
            amplitude: tau_ext,
            frequencies: Excitation::log_frequencies(2.0, 300.0, 24),
        }),
        motor_encoder_counts: counts.0,
        joint_encoder_counts: counts.1,
        current_noise,
        seed,
        ..BenchConfig::default()
    };
    let log = simulate_bench(&sea, &config).map_err(|e| e.to_string())?;
    log.write_csv(out).map_err(|e| e.to_string())?;
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(format!(
        "{}: {} samples at {} Hz, effects [{}], |q| ≤ {:.3} rad, |i| ≤ {:.2} A",
        out.display(),
        log.len(),
        rate,
        sea.effects.enabled().join(", "),
        peak(&log.q),
        peak(&log.current)
    ))
}

fn evaluate_command(
    model: &str,
    params: &Path,
    data: &[PathBuf],
    columns: &[String],
    out: &Path,
) -> Result<String, String> {
    BuiltinModel::from_name(model).map_err(|e| e.to_string())?;
    let params = read_servo_params(params).map_err(|e| e.to_string())?;
    let logs = read_servo_logs(data, columns).map_err(|e| e.to_string())?;
    let summary = evaluate_to_dir(&params, &logs, out).map_err(|e| e.to_string())?;
    let mut text = String::new();
    for l in &summary.logs {
        text += &format!(
            "  {:<40} MAE {:7.2} mrad  RMSE {:7.2} mrad\n",
            l.file,
            1e3 * l.mae_rad,
            1e3 * l.rmse_rad
        );
    }
    text += &format!(
        "mean MAE {:.2} mrad over {} logs; wrote {}",
        1e3 * summary.mean_mae_rad,
        summary.logs.len(),
        out.join("evaluation.json").display()
    );
    Ok(text)
}

fn servo_diagnose_command(
    data: &[PathBuf],
    columns: &[String],
    folds: usize,
    out: &Path,
) -> Result<String, String> {
    let logs = read_servo_logs(data, columns).map_err(|e| e.to_string())?;
    let options = ServoDiagnoseOptions {
        folds,
        ..ServoDiagnoseOptions::default()
    };
    let output = servo_diagnose_to_dir(&logs, &options, out).map_err(|e| e.to_string())?;
    let r = &output.report;
    let verdict = serde_json::to_value(r.verdict)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    Ok(format!(
        "{verdict}: effects [{}]; held-out mean MAE {:.2} → {:.2} mrad ({} logs, {:.2} s)\nwrote {}, {} and {}",
        r.effects.join(", "),
        1e3 * r.nominal_heldout_mae_rad,
        1e3 * r.final_heldout_mae_rad,
        logs.len(),
        r.total_seconds,
        output.params.display(),
        output.json.display(),
        output.markdown.display()
    ))
}

/// A dry-friction law on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum FrictionArg {
    /// sgn(v) ≈ tanh(c·v), c the model's sign sharpness.
    Smooth,
    /// The torque that would stop the body, clipped to the friction budget.
    StickSlip,
}

impl FrictionArg {
    fn law(self) -> FrictionLaw {
        match self {
            Self::Smooth => FrictionLaw::Smooth,
            Self::StickSlip => FrictionLaw::StickSlip,
        }
    }
}

/// `--friction` of `sinew diagnose`.
fn friction_laws(text: &str) -> Result<Vec<FrictionLaw>, String> {
    match text {
        "auto" => Ok(vec![FrictionLaw::Smooth, FrictionLaw::StickSlip]),
        "smooth" => Ok(vec![FrictionLaw::Smooth]),
        "stick-slip" | "stick_slip" => Ok(vec![FrictionLaw::StickSlip]),
        other => Err(format!(
            "--friction `{other}`: expected auto, smooth or stick-slip"
        )),
    }
}

/// Counts per revolution of a `bits`-bit encoder.
fn encoder_bits(bits: Option<u32>) -> Option<u32> {
    bits.map(|b| 1u32.checked_shl(b).unwrap_or(0))
}

fn diagnose_command(
    model: &str,
    data: &[PathBuf],
    out: &Path,
    initial: Option<&PathBuf>,
    preset: &str,
    options: DiagnoseOptions,
) -> Result<String, String> {
    let nominal = load_model(model, preset, initial)?;
    let [data] = data else {
        return Err(format!(
            "model `{model}` is diagnosed from one bench log, {} given",
            data.len()
        ));
    };
    let log = BenchLog::from_csv_file(data).map_err(|e| e.to_string())?;
    let output = diagnose_to_dir(&nominal, &log, &options, out, 2.0).map_err(|e| e.to_string())?;
    let report = &output.diagnosis.report;
    let mut text = format!("{}: {}\n", data.display(), verdict_text(report.verdict));
    text += &format!(
        "friction law {}; sensors: motor encoder {} counts/rev, joint encoder {} counts/rev, \
         current noise {:.3e} A (estimated: {})\n",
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
        text += &format!("  {:>7.1} s  {}\n", timing.seconds, timing.step);
    }
    for e in &report.effects {
        text += &format!(
            "  + {:<28} ΔBIC {:>9.1}  held-out q RMSE {:.3e} → {:.3e} rad  {:?}\n",
            e.name,
            e.evidence.criterion_gain,
            e.evidence.heldout_rmse_before.q,
            e.evidence.heldout_rmse_after.q,
            e.parameters
        );
    }
    text += &format!(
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
    Ok(text)
}

#[allow(clippy::too_many_arguments)]
fn identify_command(
    model: &str,
    data: &Path,
    out: &Path,
    initial: Option<&PathBuf>,
    preset: &str,
    free: &[String],
    friction: Option<FrictionArg>,
    window: f64,
    holdout_every: usize,
) -> Result<String, String> {
    let mut start = load_model(model, preset, initial)?;
    if let Some(f) = friction {
        start.friction = f.law();
    }
    let log = BenchLog::from_csv_file(data).map_err(|e| e.to_string())?;
    let free = parse_free(&start, free).map_err(|e| e.to_string())?;
    let options = FitOptions {
        window,
        holdout_every,
        ..FitOptions::default()
    };
    let output =
        identify_to_dir(&start, &log, &free, &options, out, 2.0).map_err(|e| e.to_string())?;
    let report = &output.fit.report;
    let mut text = format!(
        "{}: {} parameters fitted in {} iterations ({}); held-out RMSE q {:.3e} rad, θm {:.3e} rad\n",
        data.display(),
        report.parameter_count,
        report.iterations,
        if report.converged { "converged" } else { "NOT converged" },
        report.heldout.rmse.q,
        report.heldout.rmse.theta_m
    );
    for e in report.parameters.iter().filter(|e| e.free) {
        text += &format!(
            "  {:<44} {:>12.5e} ± {:.2e} {}\n",
            e.name, e.value, e.standard_error, e.unit
        );
    }
    text += &format!(
        "  μ·K_T = {:.5e} ± {:.2e} N·m/A\n",
        report.motor_torque_gain.value, report.motor_torque_gain.standard_error
    );
    for w in &report.warnings {
        text += &format!("  warning: {w}\n");
    }
    text += &format!(
        "wrote {}, {} and {} figures/data in {}",
        output.params.display(),
        output.report.display(),
        output.figures.len(),
        out.display()
    );
    Ok(text)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let finish = |command: &str, result: Result<String, String>| match result {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("sinew {command}: {e}");
            ExitCode::FAILURE
        }
    };
    match cli.command {
        Command::Node(args) => match node_command(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("sinew node: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Simulate {
            model,
            preset,
            params,
            duration,
            rate,
            excitation,
            amplitude,
            tau_ext,
            motor_counts,
            joint_counts,
            current_noise,
            seed,
            out,
        } => finish(
            "simulate",
            simulate_command(
                &model,
                &preset,
                params.as_ref(),
                duration,
                rate,
                &excitation,
                amplitude,
                tau_ext,
                (motor_counts, joint_counts),
                current_noise,
                seed,
                &out,
            ),
        ),
        Command::Identify {
            model,
            data,
            out,
            initial,
            preset,
            free,
            friction,
            window,
            holdout_every,
        } => finish(
            "identify",
            identify_command(
                &model,
                &data,
                &out,
                initial.as_ref(),
                &preset,
                &free,
                friction,
                window,
                holdout_every,
            ),
        ),
        Command::Evaluate {
            model,
            params,
            data,
            columns,
            out,
        } => finish(
            "evaluate",
            evaluate_command(&model, &params, &data, &columns, &out),
        ),
        Command::Diagnose {
            model,
            data,
            columns,
            folds,
            out,
            ..
        } if model == SERVO_PENDULUM => finish(
            "diagnose",
            servo_diagnose_command(&data, &columns, folds, &out),
        ),
        Command::Diagnose {
            model,
            data,
            out,
            initial,
            preset,
            fit_duration,
            screw_ratio,
            current_noise,
            encoder_counts,
            encoder_bits_motor,
            encoder_bits_joint,
            friction,
            ..
        } => finish(
            "diagnose",
            diagnose_command(
                &model,
                &data,
                &out,
                initial.as_ref(),
                &preset,
                DiagnoseOptions {
                    fit_duration,
                    screw_ratio,
                    current_noise,
                    motor_encoder_counts: encoder_bits(encoder_bits_motor)
                        .or_else(|| encoder_counts.as_ref().and_then(|c| c.first().copied())),
                    joint_encoder_counts: encoder_bits(encoder_bits_joint)
                        .or_else(|| encoder_counts.as_ref().and_then(|c| c.get(1).copied())),
                    friction_laws: match friction_laws(&friction) {
                        Ok(laws) => laws,
                        Err(e) => {
                            eprintln!("sinew diagnose: {e}");
                            std::process::exit(2);
                        }
                    },
                    progress: true,
                    ..DiagnoseOptions::default()
                },
            ),
        ),
        Command::Bench {
            problem,
            horizon,
            repeat,
            json,
            mode,
            deflection_limit,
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
            if deflection_limit.is_some() && which != BenchProblem::ActuatorB {
                eprintln!("sinew bench: --deflection-limit applies to actuator-b only");
                return ExitCode::from(2);
            }
            if let Some(d) = deflection_limit.filter(|d| !(d.is_finite() && *d > 0.0)) {
                eprintln!("sinew bench: --deflection-limit {d} must be a finite angle > 0 (rad)");
                return ExitCode::from(2);
            }
            let options = Options {
                mode,
                ..Options::default()
            };
            match benchmarks::run_with(which, horizon, repeat, options, deflection_limit) {
                Ok(report) if json => {
                    println!(
                        "{}",
                        serde_json::to_string(&report).expect("a report always serialises")
                    );
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    println!(
                        "{} T={} ({}): cost {:.10} after {} iterations ({}), median {:.1} µs (min {:.1} µs, {:.2} µs/iteration over {} solves), max |u| {:.4}, max violation {:.1e}",
                        r.problem, r.horizon, r.mode, r.cost, r.iterations, r.status, r.median_us, r.min_us, r.us_per_iteration, r.repeat, r.max_abs_u, r.max_violation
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
