//! The arguments of `sinew node`.

use std::path::PathBuf;

use clap::ValueEnum;

/// The simulated plant of a virtual board.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum NodeActuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
}

/// Who drives a virtual board's clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NodeClock {
    /// The host's sync frames drive the board's clock (simulated time, reproducible).
    Lockstep,
    /// The board ticks at the feedback rate against the wall clock.
    Realtime,
}

/// The frame protocol of a virtual board.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NodeProtocol {
    /// Sinew's CAN FD protocol: the board runs the policy's feedback law and Kalman filter.
    Sinew,
    /// The MIT mini-cheetah protocol (CubeMars AK series): impedance commands, 20 kHz loop.
    Mit,
}

/// The arguments of `sinew node`.
#[derive(clap::Args)]
pub struct NodeArgs {
    /// The frame protocol.
    #[arg(long, value_enum, default_value_t = NodeProtocol::Sinew)]
    pub protocol: NodeProtocol,
    /// MIT: the motor model whose ranges the frames use (can/mit_motors.toml).
    #[arg(long, default_value = "sinew-stiff-sea")]
    pub mit_model: String,
    /// MIT, lock-step: simulated time each command runs the motor for (µs), the host's bus
    /// period.
    #[arg(long, default_value_t = 200.0)]
    pub period_us: f64,
    /// MIT: no output-encoder frame (id 0x400 + motor id, q as f32 rad) after each reply.
    #[arg(long)]
    pub no_joint_encoder: bool,
    /// udp:HOST:PORT (listen there; port 0 picks one) or can:IFACE (SocketCAN, needs the
    /// `socketcan` feature).
    #[arg(long)]
    pub transport: String,
    /// Node id (1–127).
    #[arg(long, default_value_t = 1)]
    pub node_id: u8,
    /// The simulated plant (its preset, unbiased).
    #[arg(long, value_enum, default_value_t = NodeActuator::ScrewCable)]
    pub actuator: NodeActuator,
    /// Who drives the board's clock.
    #[arg(long, value_enum, default_value_t = NodeClock::Lockstep)]
    pub clock: NodeClock,
    /// Seed of the simulated current noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Exit after this long without a frame from the host (s); MIT: counted from the first
    /// command (before it the motor waits 30 s at least).
    #[arg(long, default_value_t = 2.0)]
    pub idle_exit: f64,
    /// Write the traffic as a candump log to this file.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write summary.json (the board's counters) to this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl NodeArgs {
    /// `--idle-exit` as a duration, checked finite and > 0.
    pub fn idle(&self) -> Result<std::time::Duration, crate::CliError> {
        if !(self.idle_exit.is_finite() && self.idle_exit > 0.0) {
            return Err(crate::CliError::Usage(format!(
                "--idle-exit {} s must be finite and > 0",
                self.idle_exit
            )));
        }
        Ok(std::time::Duration::from_secs_f64(self.idle_exit))
    }
}
