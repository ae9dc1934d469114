//! [`run_two_rate`](sinew_executor::two_rate::run_two_rate) on the simulator or on a CAN board.

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::ContinuousDynamics;
use sinew_executor::two_rate::{run_two_rate_limited, StateLimits};
use sinew_executor::{Estimator, ExternalTorqueInput, PolicyTerms, RunStats, Sample, TwoMassSim};

use super::choice::{BackendChoice, CanOptions};
use super::error::TwoRateOnError;
use crate::candump::CandumpWriter;
use crate::protocol::NodeId;
use crate::{open_transport, BoardEstimate, CanBackend, CanBackendConfig, Faulty, Logged};

/// [`run_two_rate`](sinew_executor::two_rate::run_two_rate) on the chosen backend: the
/// simulator (`sim_backend` with `estimator`), or the board at the CAN address (node 1) with
/// `can` options, which runs the feedback law and its own plant. `record` gets every tick and
/// the joint angle q (rad): the simulator's true one, or the board's joint encoder. Prints the
/// link's counters after a CAN run.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_on<M, C>(
    choice: &BackendChoice,
    can: &CanOptions<'_>,
    nominal: M,
    estimator: Estimator,
    sim_backend: TwoMassSim<M>,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    mut record: impl FnMut(&Sample<4, 1>, f64),
) -> Result<RunStats, TwoRateOnError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
    C: Cost<4, 1>,
{
    run_two_rate_on_limited(
        choice,
        can,
        nominal,
        estimator,
        sim_backend,
        task,
        current_limit,
        terms,
        duration_s,
        StateLimits::default(),
        |sample, q, _| record(sample, q),
    )
}

/// [`run_two_rate_on`] with state `limits` on the MPC; `record` also gets the simulator's true
/// state (`None` from a CAN board, whose plant the host cannot see).
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_on_limited<M, C>(
    choice: &BackendChoice,
    can: &CanOptions<'_>,
    nominal: M,
    estimator: Estimator,
    sim_backend: TwoMassSim<M>,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    limits: StateLimits,
    mut record: impl FnMut(&Sample<4, 1>, f64, Option<SVector<f64, 4>>),
) -> Result<RunStats, TwoRateOnError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
    C: Cost<4, 1>,
{
    match choice {
        BackendChoice::Sim => Ok(run_two_rate_limited(
            nominal,
            estimator,
            sim_backend,
            task,
            current_limit,
            terms,
            duration_s,
            limits,
            |sample, backend| {
                let x = backend.true_state();
                record(sample, x[2], Some(*x))
            },
        )?),
        BackendChoice::Mit(_) => Err(TwoRateOnError::MitNeedsDesign),
        BackendChoice::Can(spec) => {
            let options = can;
            let config = CanBackendConfig {
                clock: options.clock,
                ..CanBackendConfig::new(
                    "actuator (node 1)",
                    NodeId::new(1).expect("1 is a node id"),
                )
            };
            let mut link = open_transport(spec, false)?;
            if let Some(path) = options.log {
                link = Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?));
            }
            let mut can = CanBackend::connect(
                config,
                crate::profile::FrameProfile::two_mass(),
                Faulty::new(link, options.faults),
            )?;
            // The executor borrows the backend, so that it can report the link afterwards.
            let result = run_two_rate_limited(
                nominal,
                BoardEstimate,
                &mut can,
                task,
                current_limit,
                terms,
                duration_s,
                limits,
                |sample, b| {
                    let q = b.latest().map_or(f64::NAN, |l| l.state[2]);
                    record(sample, q, None)
                },
            );
            let _ = can.disable();
            if let (Ok(s), Some(c)) = (&result, can.board_counters()) {
                let safe = s.safe_commands;
                println!(
                    "  CAN link: {} publications sent, {} knot frames dropped and {} reordered on purpose; board at its last heartbeat (t = {:.1} s): {} applied, refused {} malformed, {} bad values, {} stale, {} incomplete, {} watchdog trips; {safe} safe-mode ticks",
                    can.counters().publications, can.transport().counts().dropped, can.transport().counts().reordered, c.time_us as f64 * 1e-6, c.applied, c.malformed, c.bad_values, c.stale, c.incomplete, c.watchdog_trips
                );
            }
            Ok(result?)
        }
    }
}
