//! `sinew node` with Sinew's protocol: the board's feedback law and Kalman filter on a
//! simulated plant.

use sinew::can::node::{Node, NodeConfig};
use sinew::can::profile::FrameProfile;
use sinew::can::protocol::NodeId;
use sinew::executor::{
    sim_estimator, ExternalTorqueInput, FeedbackLaw, SafeMode, SimBackend, SimConfig,
};
use sinew::prelude::*;

use super::args::{NodeArgs, NodeClock};
use super::link::board_link;
use crate::error::CliError;
use crate::report;

/// The board's loop on a `plant` (R (–), k (N·m/rad), current limit (A)), its Kalman filter
/// built on `linear`.
pub(crate) fn run<M>(
    args: &NodeArgs,
    plant: M,
    linear: M,
    (reduction, stiffness, current_limit): (f64, f64, f64),
) -> Result<(), CliError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
{
    let node = NodeId::new(args.node_id)
        .ok_or_else(|| CliError::Usage(format!("node id {} is not in 1–127", args.node_id)))?;
    let idle = args.idle()?;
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
        report::create_dir(out)?;
        report::write_json(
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
