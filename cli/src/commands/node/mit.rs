//! `sinew node --protocol mit`: a simulated MIT-protocol motor (sinew::can::mit) on the
//! actuator's preset plant, in lock-step or real time, with a summary at the end.

use sinew::can::mit::{self, MitMotor, MitMotorConfig, MitNode};
use sinew::executor::{ExternalTorqueInput, SimBackend, SimConfig};
use sinew::prelude::*;

use super::args::{NodeArgs, NodeClock};
use super::link::board_link;
use crate::error::CliError;
use crate::report;

/// The id of the output-encoder frame of motor `id`.
pub fn joint_encoder_id(id: u8) -> u16 {
    0x400 + u16::from(id)
}

/// Runs the motor on `plant` (reduction N (–), torque constant K_T (N·m/A), current limit (A))
/// until the host is silent for `--idle-exit`.
pub(crate) fn run<M>(
    args: &NodeArgs,
    plant: M,
    (reduction, torque_constant, current_limit): (f64, f64, f64),
) -> Result<(), CliError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
{
    if !(1..=127).contains(&args.node_id) {
        return Err(CliError::Usage(format!(
            "motor id {} is not in 1–127",
            args.node_id
        )));
    }
    let idle = args.idle()?;
    let model = mit::model(&args.mit_model)?;
    let mut config = MitMotorConfig::new(
        args.node_id,
        model.limits,
        reduction,
        torque_constant,
        current_limit,
    );
    if !args.no_joint_encoder {
        config.joint_encoder_id = Some(joint_encoder_id(args.node_id));
    }
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let motor = MitMotor::new(config, SimBackend::new(plant, sim))?;
    let mut node = MitNode::new(motor, args.period_us * 1e-6)
        .map_err(|e| CliError::Usage(format!("--period-us {}: {e}", args.period_us)))?;
    let mut link = board_link(args)?;
    match args.clock {
        NodeClock::Lockstep => node.run_lockstep(&mut link, idle)?,
        NodeClock::Realtime => node.run_realtime(&mut link, idle)?,
    }
    let m = node.motor();
    let c = m.counters();
    println!(
        "MIT motor {} ({}): {:.4} s of motor time; {} frames received, {} commands applied, {} ignored out of motor mode, {} malformed, {} watchdog trips, {} loop ticks saturated",
        args.node_id,
        model.name,
        m.time(),
        c.received,
        c.commands,
        c.ignored,
        c.malformed,
        c.watchdog_trips,
        c.saturated_ticks
    );
    if let Some(out) = &args.out {
        report::create_dir(out)?;
        report::write_json(
            &out.join("summary.json"),
            &serde_json::json!({
                "protocol": "mit",
                "motor_id": args.node_id,
                "model": model.name,
                "actuator": format!("{:?}", args.actuator),
                "clock": format!("{:?}", args.clock),
                "period_us": args.period_us,
                "motor_time_s": m.time(),
                "received": c.received,
                "commands": c.commands,
                "ignored": c.ignored,
                "malformed": c.malformed,
                "watchdog_trips": c.watchdog_trips,
                "saturated_ticks": c.saturated_ticks,
            }),
        )?;
    }
    Ok(())
}
