//! The `sinew` command line.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use sinew::actuators::StiffSea;
use sinew::benchmarks::{self, BenchProblem};
use sinew::can::candump::CandumpWriter;
use sinew::can::node::{Node, NodeConfig};
use sinew::can::protocol::NodeId;
use sinew::can::{open_transport, Logged, Transport, TransportSpec, UdpTransport};
use sinew::ddp::{Mode, Options};
use sinew::executor::{
    sim_estimator, ExternalTorqueInput, FeedbackLaw, SafeMode, SimBackend, SimConfig,
};
use sinew::prelude::*;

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
        /// unicycle | unicycle-boxed | lqr | actuator-b | actuator-c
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
    },
    /// Run a virtual actuator board: the 5 kHz feedback law, the Kalman filter and a simulated
    /// plant behind the CAN FD protocol (can/README.md), until the host is silent for
    /// `--idle-exit` seconds. Prints `listening on ADDR` first, a summary at the end.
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

#[derive(clap::Args)]
struct NodeArgs {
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
    /// Exit after this long without a frame from the host (s).
    #[arg(long, default_value_t = 2.0)]
    idle_exit: f64,
    /// Write the traffic as a candump log to this file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write summary.json (the board's counters) to this folder.
    #[arg(long)]
    out: Option<PathBuf>,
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
    let spec: TransportSpec = args.transport.parse()?;
    let link: Box<dyn Transport> = match &spec {
        TransportSpec::Udp(addr) => {
            let udp = UdpTransport::listen(addr)?;
            // Say where: a port 0 request gets a free one.
            println!("listening on {}", udp.local_addr()?);
            Box::new(udp)
        }
        other => {
            let link = open_transport(other, true)?;
            println!("listening on {}", args.transport);
            link
        }
    };
    let mut link: Box<dyn Transport> = match &args.log {
        Some(path) => Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?)),
        None => link,
    };
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let config = NodeConfig::new(node);
    let estimator = sim_estimator(linear, reduction, stiffness, &sim, config.feedback_rate_hz)?;
    let law = FeedbackLaw::symmetric(SVector::from([current_limit]), SafeMode::ZeroCurrent)?;
    let mut board = Node::new(config, law, estimator, SimBackend::new(plant, sim))?;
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Node(args) => match node_command(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("sinew node: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Bench {
            problem,
            horizon,
            repeat,
            json,
            mode,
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
            let options = Options {
                mode,
                ..Options::default()
            };
            match benchmarks::run_with(which, horizon, repeat, options) {
                Ok(report) if json => {
                    println!(
                        "{}",
                        serde_json::to_string(&report).expect("a report always serialises")
                    );
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    println!(
                        "{} T={} ({}): cost {:.10} after {} iterations ({}), median {:.1} µs (min {:.1} µs, {:.2} µs/iteration over {} solves), max |u| {:.4}",
                        r.problem, r.horizon, r.mode, r.cost, r.iterations, r.status, r.median_us, r.min_us, r.us_per_iteration, r.repeat, r.max_abs_u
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
