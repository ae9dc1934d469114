//! `sinew node`: a virtual actuator board (Sinew's CAN FD protocol) or a virtual MIT-protocol
//! motor on a simulated preset plant, until the host falls silent.

mod args;
mod board;
mod link;
mod mit;

pub use args::{NodeActuator, NodeArgs, NodeClock, NodeProtocol};
pub use mit::joint_encoder_id;

use sinew::actuators::{ScrewCableSea, StiffSea};

use crate::error::CliError;

/// Runs `sinew node`: prints `listening on ADDR`, serves the host, prints the counters.
pub fn run(args: &NodeArgs) -> Result<(), CliError> {
    if args.protocol == NodeProtocol::Mit {
        return match args.actuator {
            NodeActuator::ScrewCable => {
                let plant = ScrewCableSea::paper();
                let p = plant.parameters;
                mit::run(
                    args,
                    plant,
                    (p.reduction, p.torque_constant, p.current_limit),
                )
            }
            NodeActuator::StiffSea => {
                let plant = StiffSea::preset();
                let p = plant.parameters;
                mit::run(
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
            board::run(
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
            board::run(
                args,
                plant,
                linear,
                (p.reduction, p.stiffness, p.current_limit),
            )
        }
    }
}
