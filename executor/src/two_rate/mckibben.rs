//! The two-rate set-up of the McKibben pair: MPC at 200 Hz on pressure references, the
//! extended Kalman filter with an optional joint-disturbance state.

use nalgebra::{SMatrix, SVector};
use sinew_actuators::tasks::{OutputTracking, TaskWeights};
use sinew_actuators::McKibbenPair;
use sinew_costs::{Cost, Reference};
use sinew_ddp::{ControlBounds, Mpc, Options, Problem, RegularizationKind};
use sinew_dynamics::{Discretized, Rk4};

use super::error::TwoRateError;
use super::run::HORIZON;
use crate::{
    holding_pressures, mckibben_sim, ComputeDelay, Executor, ExecutorConfig, ExternalTorqueInput,
    FeedbackLaw, McKibbenEstimator, McKibbenNoise, McKibbenSim, McKibbenSimConfig, PneumaticModel,
    PolicyTerms, RunStats, SafeMode, Sample,
};

/// McKibben pair: MPC knot period (s); with [`HORIZON`] knots it looks 0.5 s ahead, a few
/// pressure time constants (0.13 s, 0.18 s). The MPC runs at 200 Hz (one knot per update).
pub const MCKIBBEN_MPC_DT: f64 = 5e-3;
/// DDP iterations per MPC tick of the McKibben pair (at 200 Hz there is time for two).
pub const MCKIBBEN_MPC_ITERATIONS: usize = 2;
/// The pair's equal-pressure rest angle ε_max·l₀/(2R) (rad), the middle of its 0 … 3.8 rad
/// range: the runs start there, at rest.
pub const MCKIBBEN_REST_ANGLE: f64 = 1.90;
/// Mean (co-contraction) pressure of the initial holding state (Pa).
pub const MCKIBBEN_MEAN_PRESSURE: f64 = 0.2e6;

/// The state [θ (rad), θ̇ (rad/s), P₁, P₂ (Pa)] at rest at `angle` (rad), held by the nominal
/// pressures at [`MCKIBBEN_MEAN_PRESSURE`].
pub fn mckibben_rest_state(
    pair: &McKibbenPair,
    angle: f64,
) -> Result<SVector<f64, 4>, TwoRateError> {
    let [p1, p2] = holding_pressures(pair, angle, MCKIBBEN_MEAN_PRESSURE)
        .ok_or(TwoRateError::NoHoldingPressures { angle })?;
    Ok(SVector::from([angle, 0.0, p1, p2]))
}

/// The McKibben position task: θ tracks `reference`, effort 1e-10 per Pa² on each reference
/// (10⁵ Pa costs as much as a 10 mrad error), arrive at rest.
pub fn mckibben_task<R: Reference<1>>(reference: R) -> OutputTracking<4, 2, R> {
    OutputTracking {
        output: SVector::from([1.0, 0.0, 0.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-10, 1e-10]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2, 0.0, 0.0]),
        },
    }
}

/// One two-rate run on the McKibben pair (or a [`PneumaticModel`] built on it): MPC at 200 Hz
/// (RK4 at 5 ms in 5 sub-steps, [`MCKIBBEN_MPC_ITERATIONS`] iterations per tick, state-space
/// regularisation since the inputs are in Pa) of `nominal` with `task`, pressure references in
/// [0, P_max], board feedback at 5 kHz on the [`McKibbenEstimator`], `plant` simulated from
/// rest at `x0` for `duration_s` (s) with noise `seed`; `offset_free` feeds the estimator's
/// disturbance torque to the MPC.
#[allow(clippy::too_many_arguments)]
pub fn run_mckibben<M, C>(
    nominal: M,
    plant: M,
    task: C,
    terms: PolicyTerms,
    duration_s: f64,
    x0: SVector<f64, 4>,
    seed: u64,
    offset_free: bool,
    record: impl FnMut(&Sample<4, 2>, &McKibbenSim<M>),
) -> Result<RunStats, TwoRateError>
where
    M: PneumaticModel + ExternalTorqueInput + Copy + Send,
    C: Cost<4, 2>,
{
    let limit = nominal.pair().pressure_limit();
    let upper = SVector::from([limit, limit]);
    let dynamics = Discretized::new(nominal, Rk4, MCKIBBEN_MPC_DT).with_substeps(5);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::new(SVector::zeros(), upper));
    let mut options = Options::default();
    options.regularization.kind = RegularizationKind::State;
    let mpc = Mpc::new(problem, options, MCKIBBEN_MPC_ITERATIONS)?;
    // Safe mode: each reference follows its estimated pressure (u = [P̂₁, P̂₂]), which freezes
    // the pressures and so holds the link, instead of venting both muscles and dropping it.
    let hold = SafeMode::Damping {
        gains: SMatrix::from_row_slice(&[0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
    };
    let law = FeedbackLaw::<4, 2, HORIZON>::new(SVector::zeros(), upper, hold)?;
    let sim = McKibbenSimConfig {
        seed,
        ..McKibbenSimConfig::default()
    };
    // Offset-free: the estimator tracks the joint torque the nominal model misses and the MPC
    // plans with it (a biased force scale or link mass otherwise leaves the link short).
    // Off in the examples by default: it trades overshoot for the offset (±20 % bias: 13 %
    // overshoot and 16 mrad short, against 1 % and 57 mrad) and doubles the knee's error.
    let noise = if offset_free {
        McKibbenNoise::for_sim(&sim).with_disturbance()
    } else {
        McKibbenNoise::for_sim(&sim)
    };
    let mut estimator = McKibbenEstimator::new(nominal, 1.0 / 5000.0, noise);
    estimator.reset(x0);
    let backend = mckibben_sim(plant, sim).with_state(x0);
    let config = ExecutorConfig {
        terms,
        mpc_rate_hz: 1.0 / MCKIBBEN_MPC_DT,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, estimator, backend, config)?;
    if offset_free {
        executor =
            executor.with_disturbance_input(|dynamics, d| dynamics.model.set_external_torque(d[0]));
    }
    Ok(executor.run_simulated(duration_s, record)?)
}
