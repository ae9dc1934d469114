//! One two-rate run of a two-mass SEA: MPC at 1 kHz, feedback law at 5 kHz, any backend.

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
use sinew_dynamics::{ContinuousDynamics, Discretized, SemiImplicitEuler};

use super::error::TwoRateError;
use super::limits::{StateLimits, LIMIT_PENALTY};
use crate::{
    Backend, ComputeDelay, Executor, ExecutorConfig, FeedbackLaw, PolicyTerms, RunStats, SafeMode,
    Sample, StateEstimator,
};

/// MPC knot period (s): 1 kHz.
pub const MPC_DT: f64 = 1e-3;
/// MPC horizon (knots): 0.1 s ahead at [`MPC_DT`].
pub const HORIZON: usize = 100;
/// DDP iterations per MPC tick of the SEAs (the paper's real-time scheme).
pub const MPC_ITERATIONS: usize = 1;
/// DDP iterations per MPC tick when state limits are set.
pub const MPC_CONSTRAINED_ITERATIONS: usize = 2;

/// One two-rate run (its settings are the run's description, hence the argument count): MPC
/// ([`MPC_ITERATIONS`] iteration per tick on semi-implicit Euler at 1 ms in 4 sub-steps) of
/// `nominal` with `task`, |i| ≤ `current_limit` (A), board feedback at 5 kHz with `terms`,
/// `backend` as the plant (e.g. a [`TwoMassSim`](crate::TwoMassSim) with the
/// [`Estimator`](crate::Estimator)) for `duration_s` (s). `record` sees every 5 kHz tick.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate<M, C, B, E>(
    nominal: M,
    estimator: E,
    backend: B,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    record: impl FnMut(&Sample<4, 1>, &B),
) -> Result<RunStats, TwoRateError>
where
    M: ContinuousDynamics<4, 1>,
    C: Cost<4, 1>,
    B: Backend<4, 1>,
    E: StateEstimator<4, 1, Measurement = B::Measurement>,
{
    run_two_rate_limited(
        nominal,
        estimator,
        backend,
        task,
        current_limit,
        terms,
        duration_s,
        StateLimits::default(),
        record,
    )
}

/// [`run_two_rate`] with state `limits` as path constraints of the MPC (knots 1..T), which
/// then runs [`MPC_CONSTRAINED_ITERATIONS`] iterations per tick at the fixed penalty
/// [`LIMIT_PENALTY`].
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_limited<M, C, B, E>(
    nominal: M,
    estimator: E,
    backend: B,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    limits: StateLimits,
    record: impl FnMut(&Sample<4, 1>, &B),
) -> Result<RunStats, TwoRateError>
where
    M: ContinuousDynamics<4, 1>,
    C: Cost<4, 1>,
    B: Backend<4, 1>,
    E: StateEstimator<4, 1, Measurement = B::Measurement>,
{
    // 4 sub-steps of 0.25 ms: the smoothed friction at rest is a ~7500 s⁻¹ damper on the
    // motor (C_f·c/J_M, docs/reference.md §1) and explicit rules need h·7500 < 2. Semi-implicit Euler
    // predicts the plant within 0.8 mrad over the 0.1 s horizon (RK4 at 4 sub-steps: 1e-5 rad)
    // at half RK4's cost; the closed loop is the same with either.
    let dynamics = Discretized::new(nominal, SemiImplicitEuler, MPC_DT).with_substeps(4);
    limits.validate()?;
    let problem = limits.apply(
        Problem::new(dynamics, task, HORIZON)
            .with_bounds(ControlBounds::symmetric(SVector::from([current_limit]))),
    );
    // The paper's scheme: one valid DDP step per tick, published with the gains of that step's
    // backward pass (no extra policy pass at the new trajectory).
    let mut options = Options {
        exact_policy: false,
        ..Options::default()
    };
    // With limits: two iterations per tick at a fixed penalty on the normalised rows (one
    // iteration lags the multipliers behind the plant: 8 % over the deflection limit).
    let iterations = if limits.is_empty() {
        MPC_ITERATIONS
    } else {
        options.constraints.penalty_mpc = LIMIT_PENALTY;
        MPC_CONSTRAINED_ITERATIONS
    };
    let mpc = Mpc::new(problem, options, iterations)?;
    let law = FeedbackLaw::<4, 1, HORIZON>::symmetric(
        SVector::from([current_limit]),
        SafeMode::ZeroInput,
    )?;
    // A fixed 0.2 ms compute latency keeps runs reproducible; the measured tick times are
    // reported separately.
    let config = ExecutorConfig {
        terms,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, estimator, backend, config)?;
    Ok(executor.run_simulated(duration_s, record)?)
}
