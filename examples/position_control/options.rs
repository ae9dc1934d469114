//! The command line.

use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use sinew::can::two_rate::BackendChoice;

/// The simulated actuator.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Actuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
    /// The antagonistic McKibben pair preset (pressure-driven, 2 inputs).
    Mckibben,
}

/// Two-rate MPC position step on a simulated actuator.
#[derive(Parser)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/position_control")]
    pub out: PathBuf,
    /// Actuator model.
    #[arg(long, value_enum, default_value_t = Actuator::ScrewCable)]
    pub actuator: Actuator,
    /// Step size (rad).
    #[arg(long, default_value_t = 0.5)]
    pub step: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Largest relative parameter bias of the biased plant (0.5 = ±50 %).
    #[arg(long, default_value_t = 0.5)]
    pub bias: f64,
    /// Seed of the parameter bias and of the sensor noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// McKibben pair: offset-free MPC, the estimator's disturbance torque fed to the MPC's
    /// model (less offset on a biased plant, more overshoot).
    #[arg(long)]
    pub offset_free: bool,
    /// The plant: sim, can-udp:HOST:PORT or can:IFACE (a board behind the CAN FD protocol),
    /// mit-udp:HOST:PORT or mit:IFACE (an MIT-protocol motor; --actuator stiff-sea).
    #[arg(long, default_value = "sim")]
    pub backend: BackendChoice,
    /// With a CAN backend: lockstep (the host drives the board's clock) or realtime.
    #[arg(long, value_enum, default_value_t = BackendClock::Lockstep)]
    pub backend_clock: BackendClock,
    /// With a CAN backend: write the host's candump log of the link to this file.
    #[arg(long)]
    pub can_log: Option<PathBuf>,
    /// With a CAN backend: fraction of the host's knot frames dropped on purpose (0–1).
    #[arg(long, default_value_t = 0.0)]
    pub can_drop: f64,
    /// With a CAN backend: fraction of the host's knot frames sent after the next one (0–1).
    #[arg(long, default_value_t = 0.0)]
    pub can_reorder: f64,
    /// With a CAN backend: delay of the host's knot frames, in knot frames (3 per MPC tick).
    #[arg(long, default_value_t = 0)]
    pub can_delay: usize,
    /// SEA actuators: the MPC keeps the spring deflection |θm/R − q| within this (rad).
    #[arg(long, value_name = "RAD")]
    pub deflection_limit: Option<f64>,
    /// SEA actuators: the MPC keeps the motor speed |ωm| within this (rad/s, motor side).
    #[arg(long, value_name = "RAD_PER_S")]
    pub speed_limit: Option<f64>,
}

/// How the host and a CAN board share time.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BackendClock {
    /// The host drives the board's clock.
    Lockstep,
    /// The board runs free on its own clock.
    Realtime,
}
