//! The two-rate executor in deterministic simulated time: reproducible, tracks a step on the
//! screw-cable actuator no faster than its speed limit allows, falls back to the safe mode
//! when policies arrive stale, and allocates nothing per control tick.

use nalgebra::{SMatrix, SVector};
use sinew_actuators::{tasks, ScrewCableSea};
use sinew_costs::StepReference;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
use sinew_dynamics::{Discretized, Dynamics, ExplicitEuler, Linearization, SemiImplicitEuler};
use sinew_executor::{
    CommandMode, ComputeDelay, Estimator, Executor, ExecutorConfig, ExecutorError, FeedbackLaw,
    PolicyTerms, SafeMode, SimBackend, SimConfig, TwoMassSim,
};

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

const HORIZON: usize = 60;

type Task = sinew_actuators::tasks::OutputTracking<4, 1, StepReference<1>>;

type SeaExecutor<const CAP: usize> = Executor<
    Discretized<ScrewCableSea, SemiImplicitEuler>,
    Task,
    TwoMassSim<ScrewCableSea>,
    CAP,
    Estimator,
    4,
    1,
>;

fn executor(plant: ScrewCableSea, config: ExecutorConfig) -> SeaExecutor<HORIZON> {
    executor_with_capacity(plant, config).unwrap()
}

/// The executor of a 60-knot MPC whose feedback law holds `CAP` knots.
fn executor_with_capacity<const CAP: usize>(
    plant: ScrewCableSea,
    config: ExecutorConfig,
) -> Result<SeaExecutor<CAP>, ExecutorError> {
    let nominal = ScrewCableSea::paper();
    let step = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([0.3]),
        step_knot: 0,
    };
    let problem = Problem::new(
        Discretized::new(nominal, SemiImplicitEuler, 1e-3).with_substeps(4),
        tasks::position(&nominal, step),
        HORIZON,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([10.0])));
    // The examples' scheme: one DDP step per tick, gains of that step's backward pass.
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let mpc = Mpc::new(problem, options, 1).unwrap();
    let mut linear = nominal;
    linear.parameters.coulomb_friction = 0.0;
    let mut lin = Linearization::default();
    Discretized::new(linear, ExplicitEuler, 1.0).linearize(
        &SVector::zeros(),
        &SVector::zeros(),
        &mut lin,
    );
    let estimator = Estimator::from_continuous(
        lin.f_x - SMatrix::<f64, 4, 4>::identity(),
        lin.f_u.column(0).into_owned(),
        2e-4,
        SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        SMatrix::from_diagonal(&SVector::from([1e-7, 1e-11])),
    )
    .unwrap();
    let law = FeedbackLaw::symmetric(SVector::from([10.0]), SafeMode::ZeroInput).unwrap();
    Executor::new(
        mpc,
        law,
        estimator,
        SimBackend::new(plant, SimConfig::default()),
        config,
    )
}

#[test]
fn a_horizon_longer_than_the_policy_capacity_is_refused_at_construction() {
    let plant = ScrewCableSea::paper();
    let error = executor_with_capacity::<{ HORIZON - 1 }>(plant, deterministic())
        .err()
        .expect("a 60-knot horizon does not fit 59 knots");
    assert!(matches!(
        error,
        ExecutorError::HorizonExceedsCapacity {
            horizon: HORIZON,
            capacity: 59
        }
    ));
    let message = error.to_string();
    assert!(
        message.contains("60 knots") && message.contains("59"),
        "{message}"
    );
    // Room for more than the horizon is fine.
    assert!(executor_with_capacity::<{ HORIZON + 5 }>(plant, deterministic()).is_ok());
}

fn deterministic() -> ExecutorConfig {
    ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    }
}

#[test]
fn simulated_runs_are_reproducible() {
    let trace = |_: ()| {
        let mut ex = executor(ScrewCableSea::paper(), deterministic());
        let mut qs = Vec::new();
        ex.run_simulated(0.1, |_, backend| qs.push(backend.true_state()[2]))
            .unwrap();
        qs
    };
    assert_eq!(trace(()), trace(()));
}

#[test]
fn step_is_tracked_within_the_physical_speed_limit() {
    let mut ex = executor(ScrewCableSea::paper(), deterministic());
    let mut samples = Vec::new();
    let stats = ex
        .run_simulated(0.6, |s, backend| {
            samples.push((s.time, backend.true_state()[2], s.command[0]))
        })
        .unwrap();
    let p = ScrewCableSea::paper().parameters;
    // Top joint speed at the current limit: (μK_T i_max − C_f) / d_M / R.
    let top_speed = (p.efficiency * p.torque_constant * 10.0 - p.coulomb_friction)
        / p.motor_damping
        / p.reduction;
    for &(t, q, _) in &samples {
        assert!(
            q <= top_speed * t + 1e-3,
            "q({t}) = {q} beats the speed limit"
        );
    }
    let (_, q_end, _) = samples[samples.len() - 1];
    assert!((q_end - 0.3).abs() < 2e-3, "q(0.6 s) = {q_end}");
    assert!(samples.iter().all(|s| s.2.abs() <= 10.0));
    assert_eq!(stats.mpc_errors, 0);
    assert_eq!(stats.mpc_compute_s.len(), 600);
}

#[test]
fn stale_policies_put_the_board_in_safe_mode() {
    // Policies arrive 62.2 ms after their tick, beyond the 60 ms horizon: every one is stale.
    let config = ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(0.062),
        ..ExecutorConfig::default()
    };
    let mut ex = executor(ScrewCableSea::paper(), config);
    let mut modes = Vec::new();
    ex.run_simulated(0.3, |s, _| modes.push((s.mode, s.command[0])))
        .unwrap();
    assert!(modes
        .iter()
        .all(|(m, i)| (*m == CommandMode::NoPolicy || *m == CommandMode::Stale) && *i == 0.0));
    let first_stale = modes.iter().position(|(m, _)| *m == CommandMode::Stale);
    assert!(first_stale.is_some(), "never stale: {:?}", modes.last());
}

#[test]
fn feedforward_only_drifts_on_a_biased_plant_and_feedback_corrects() {
    let mut biased = ScrewCableSea::paper();
    biased.parameters.torque_constant *= 0.7;
    biased.parameters.motor_damping *= 1.4;
    let error = |terms: PolicyTerms| {
        let mut ex = executor(
            biased,
            ExecutorConfig {
                terms,
                ..deterministic()
            },
        );
        let mut last = 0.0;
        ex.run_simulated(0.8, |_, backend| last = backend.true_state()[2])
            .unwrap();
        (last - 0.3f64).abs()
    };
    let open_loop = error(PolicyTerms {
        feedforward: true,
        feedback: false,
    });
    let closed_loop = error(PolicyTerms::BOTH);
    assert!(
        open_loop > 0.01,
        "feedforward only should miss on a biased plant: {open_loop}"
    );
    assert!(closed_loop < 2e-3, "{closed_loop}");
}

#[test]
fn a_deadline_miss_keeps_the_previous_policy_running() {
    // Each update takes 2.5 ms of a 1 ms MPC period: the two ticks after it find the MPC busy.
    let config = ExecutorConfig {
        compute_delay: ComputeDelay::Fixed(2.5e-3),
        ..ExecutorConfig::default()
    };
    let mut ex = executor(ScrewCableSea::paper(), config);
    let mut samples = Vec::new();
    let stats = ex
        .run_simulated(0.6, |s, backend| {
            samples.push((s.time, s.mode, backend.true_state()[2]))
        })
        .unwrap();
    // 600 MPC ticks: updates at 0, 3, 6, … ms, the two ticks between each pair missed.
    assert_eq!(stats.mpc_compute_s.len(), 200);
    assert_eq!(stats.deadline_misses, 400);
    // Meanwhile the board runs the previous policy (never stale: its horizon is 60 ms) and
    // still reaches the step.
    let first_policy = samples
        .iter()
        .position(|(_, mode, _)| *mode == CommandMode::Tracking)
        .unwrap();
    // It arrives after compute + bus delay, at the next 5 kHz tick.
    assert!(samples[first_policy].0 <= 2.5e-3 + 2e-4 + 2e-4 + 1e-9);
    assert!(samples[first_policy..]
        .iter()
        .all(|(_, mode, _)| *mode == CommandMode::Tracking));
    let q_end = samples[samples.len() - 1].2;
    assert!((q_end - 0.3).abs() < 2e-3, "q(0.6 s) = {q_end}");
}

#[test]
fn control_ticks_allocate_nothing() {
    let mut ex = executor(ScrewCableSea::paper(), deterministic());
    ex.run_simulated(0.01, |_, _| {}).unwrap(); // first MPC solve and buffers
    let before = sinew_testing::allocations();
    ex.run_simulated(0.05, |_, _| {}).unwrap();
    // One allocation: the per-run statistics vector, sized once.
    assert!(sinew_testing::allocations() - before <= 1);
}

#[test]
fn real_time_mode_runs_the_mpc_on_its_own_thread() {
    // Wall-clock run: the assertions are about what must hold on any machine, not timing.
    let mut ex = executor(ScrewCableSea::paper(), ExecutorConfig::default());
    let mut samples = Vec::new();
    let stats = ex
        .run_realtime(0.3, |s, backend| {
            samples.push((s.mode, backend.true_state()[2]))
        })
        .unwrap();
    assert_eq!(samples.len(), 1500);
    assert!(stats.policies_applied > 10, "{stats:?}");
    assert!(stats.run.mpc_compute_s.len() > 10);
    assert!(samples.iter().any(|(m, _)| *m == CommandMode::Tracking));
    // The step moves the joint towards 0.3 rad, never faster than the speed limit allows.
    let q_end = samples[samples.len() - 1].1;
    assert!(q_end > 0.05 && q_end < 0.3 + 0.01, "q(0.3 s) = {q_end}");
    assert!(stats.run.deadline_misses <= stats.run.mpc_compute_s.len());
}
