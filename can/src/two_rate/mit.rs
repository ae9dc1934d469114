//! The two-rate run against an MIT-protocol motor (e.g. `sinew node --protocol mit`): the MPC
//! and the Kalman filter on the host, the stiff-joint projection of each policy sent as
//! impedance commands at 5 kHz ([`MitBackend`]), q from the motor's output-encoder frame.

use std::f64::consts::TAU;
use std::time::Duration;

use sinew_costs::Cost;
use sinew_dynamics::ContinuousDynamics;
use sinew_executor::two_rate::{estimator, run_two_rate, Design};
use sinew_executor::{PolicyTerms, RunStats, Sample, SimConfig};

use super::error::TwoRateOnError;
use crate::mit::{self, MitBackend, MitBackendConfig};
use crate::{open_transport_with, Clock, FrameFormat, TransportSpec};

/// The motor model of the simulated stiff-SEA motor (can/mit_motors.toml).
pub const MIT_MODEL: &str = "sinew-stiff-sea";
/// Its motor id.
pub const MOTOR_ID: u8 = 1;
/// The id of its output-encoder frame (0x400 + id, as `sinew node` sends it).
pub const JOINT_ENCODER_ID: u16 = 0x401;

/// [`run_two_rate`] with the motor at `spec` as the plant: `nominal` in the MPC, the filter on
/// `linear` with the motor-encoder variance of the MIT position step, `design` for the unit
/// conversions. `record` gets every tick and q (rad) from the output encoder. Prints the
/// link's counters.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_mit<M, C>(
    spec: &TransportSpec,
    clock: Clock,
    nominal: M,
    linear: M,
    design: Design,
    task: C,
    terms: PolicyTerms,
    duration_s: f64,
    mut record: impl FnMut(&Sample<4, 1>, f64),
) -> Result<RunStats, TwoRateOnError>
where
    M: ContinuousDynamics<4, 1>,
    C: Cost<4, 1>,
{
    let limits = mit::model(MIT_MODEL)?.limits;
    let config = MitBackendConfig {
        name: format!("MIT motor {MOTOR_ID}"),
        motor_id: MOTOR_ID,
        master_id: 0,
        joint_encoder_id: Some(JOINT_ENCODER_ID),
        limits,
        reduction: design.reduction,
        torque_constant: design.torque_constant,
        stiffness: design.stiffness,
        clock,
        period_s: 2e-4,
        safe_kd: 0.1 * limits.kd.max,
        timeout: Duration::from_secs(2),
    };
    let link = open_transport_with(spec, false, FrameFormat::Classic)?;
    let mut backend = MitBackend::connect(config, link)?;
    // The host sees θm = N·p through the 16-bit position: its step, not the motor's encoder,
    // sets the filter's measurement variance.
    let sim = SimConfig {
        motor_encoder_counts: (TAU / (design.reduction * limits.position.step() as f64)).round()
            as u32,
        ..SimConfig::default()
    };
    let estimator = estimator(linear, design.reduction, design.stiffness, &sim)?;
    let result = run_two_rate(
        nominal,
        estimator,
        &mut backend,
        task,
        design.current_limit,
        terms,
        duration_s,
        |sample, b| record(sample, b.joint_angle().unwrap_or(f64::NAN)),
    );
    let _ = backend.disable();
    let c = backend.counters();
    println!(
        "  MIT link: {} commands ({} with a field saturated to the {MIT_MODEL} ranges, {} without a valid policy), {} replies, {} frames refused",
        c.commands, c.saturated_commands, c.safe_commands, c.replies, c.refused
    );
    Ok(result?)
}
