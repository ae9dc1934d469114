//! The executor on the antagonistic McKibben pair (x = [θ, θ̇, P₁, P₂], u = [P₁_ref, P₂_ref]):
//! the estimator against the true state, and a position step in simulated time.

use nalgebra::{SMatrix, SVector};
use sinew_actuators::{tasks::OutputTracking, tasks::TaskWeights, McKibbenPair};
use sinew_costs::StepReference;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem, RegularizationKind};
use sinew_dynamics::{Discretized, Rk4};
use sinew_executor::{
    holding_pressures, mckibben_sim, Backend, CommandMode, ComputeDelay, Executor, ExecutorConfig,
    FeedbackLaw, McKibbenEstimator, McKibbenNoise, McKibbenSim, McKibbenSimConfig, SafeMode,
    StateEstimator,
};

const FEEDBACK_DT: f64 = 2e-4;
const MPC_DT: f64 = 5e-3;
const HORIZON: usize = 100;
const START: f64 = 1.9;
const MEAN_PRESSURE: f64 = 0.2e6;

fn start_state(pair: &McKibbenPair) -> SVector<f64, 4> {
    let [p1, p2] = holding_pressures(pair, START, MEAN_PRESSURE).unwrap();
    SVector::from([START, 0.0, p1, p2])
}

#[test]
fn holding_pressures_hold_the_link_at_rest() {
    let pair = McKibbenPair::preset();
    let x0 = start_state(&pair);
    let mut sim = mckibben_sim(pair, McKibbenSimConfig::default()).with_state(x0);
    sim.write_command(&SVector::from([x0[2], x0[3]])).unwrap();
    sim.advance_to(1.0).unwrap();
    assert!(
        (sim.true_state()[0] - START).abs() < 1e-6,
        "{}",
        sim.true_state()
    );
}

#[test]
fn estimator_velocity_beats_the_finite_difference_of_the_encoder() {
    let pair = McKibbenPair::preset();
    let config = McKibbenSimConfig::default();
    let x0 = start_state(&pair);
    let mut sim = mckibben_sim(pair, config).with_state(x0);
    let mut estimator = McKibbenEstimator::new(pair, FEEDBACK_DT, McKibbenNoise::for_sim(&config));
    estimator.reset(x0);
    let mut last_u = SVector::from([x0[2], x0[3]]);
    let (mut velocity_error, mut difference_error, mut pressure_error) = (0.0, 0.0, 0.0);
    let mut previous = None;
    let ticks = 10_000;
    for k in 0..ticks {
        let t = k as f64 * FEEDBACK_DT;
        // A co-contracted swing: the pressure difference oscillates at 1.5 Hz.
        let swing = 0.08e6 * (std::f64::consts::TAU * 1.5 * t).sin();
        let u = SVector::from([x0[2] + swing, x0[3] - swing]);
        let m = sim.read().unwrap();
        let x_hat = estimator.update(&m, &last_u);
        last_u = u;
        let truth = *sim.true_state();
        if let Some(angle) = previous {
            let difference: f64 = (m.outputs[0] - angle) / FEEDBACK_DT;
            difference_error += (difference - truth[1]).powi(2);
        }
        previous = Some(m.outputs[0]);
        velocity_error += (x_hat[1] - truth[1]).powi(2);
        pressure_error += (x_hat[2] - truth[2]).powi(2) + (x_hat[3] - truth[3]).powi(2);
        sim.write_command(&u).unwrap();
        sim.advance_to(t + FEEDBACK_DT).unwrap();
    }
    let velocity_rms = (velocity_error / ticks as f64).sqrt();
    let difference_rms = (difference_error / (ticks - 1) as f64).sqrt();
    let pressure_rms = (pressure_error / (2 * ticks) as f64).sqrt();
    println!("velocity RMS {velocity_rms} rad/s, finite difference {difference_rms} rad/s, pressure RMS {pressure_rms} Pa");
    // 0.05 rad/s against 0.78 rad/s for the finite difference (a 3.8e-4 rad step per 0.2 ms).
    assert!(
        velocity_rms < 0.2 * difference_rms,
        "{velocity_rms} vs {difference_rms}"
    );
    // Better than the raw 1 kPa sensor.
    assert!(pressure_rms < config.pressure_noise_std, "{pressure_rms}");
}

type Task = OutputTracking<4, 2, StepReference<1>>;
type PairExecutor =
    Executor<Discretized<McKibbenPair, Rk4>, Task, McKibbenSim, HORIZON, McKibbenEstimator, 4, 2>;

const TARGET: f64 = 2.4;

fn executor(config: ExecutorConfig) -> PairExecutor {
    executor_on(config, McKibbenPair::preset(), false)
}

/// The executor on `plant` (the MPC and estimator use the preset); `offset_free` gives the
/// estimator a disturbance state and feeds it to the MPC's model.
fn executor_on(config: ExecutorConfig, plant: McKibbenPair, offset_free: bool) -> PairExecutor {
    let nominal = McKibbenPair::preset();
    let limit = nominal.pressure_limit();
    let task = OutputTracking {
        output: SVector::from([1.0, 0.0, 0.0, 0.0]),
        reference: StepReference {
            before: SVector::from([START]),
            after: SVector::from([TARGET]),
            step_knot: 10,
        },
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-10, 1e-10]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2, 0.0, 0.0]),
        },
    };
    let problem = Problem::new(
        Discretized::new(nominal, Rk4, MPC_DT).with_substeps(5),
        task,
        HORIZON,
    )
    .with_bounds(ControlBounds::new(
        SVector::zeros(),
        SVector::from([limit, limit]),
    ));
    let mut options = Options::default();
    // The inputs are in Pa: λI on Q_uu would swamp the 1e-10 /Pa² effort weight.
    options.regularization.kind = RegularizationKind::State;
    let mpc = Mpc::new(problem, options, 2).unwrap();
    // Safe mode: the references follow the estimated pressures (hold, do not vent).
    let hold = SafeMode::Damping {
        gains: SMatrix::from_row_slice(&[0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
    };
    let law =
        FeedbackLaw::<4, 2, HORIZON>::new(SVector::zeros(), SVector::from([limit, limit]), hold)
            .unwrap();
    let sim_config = McKibbenSimConfig::default();
    let noise = if offset_free {
        McKibbenNoise::for_sim(&sim_config).with_disturbance()
    } else {
        McKibbenNoise::for_sim(&sim_config)
    };
    let mut estimator = McKibbenEstimator::new(nominal, FEEDBACK_DT, noise);
    estimator.reset(start_state(&nominal));
    let backend = mckibben_sim(plant, sim_config).with_state(start_state(&plant));
    let executor = Executor::new(mpc, law, estimator, backend, config).unwrap();
    if offset_free {
        executor.with_disturbance_input(|dynamics, d| dynamics.model.external_torque = d[0])
    } else {
        executor
    }
}

#[test]
fn position_step_reaches_the_target_with_pressures_in_range() {
    let limit = McKibbenPair::preset().pressure_limit();
    let mut executor = executor(ExecutorConfig {
        mpc_rate_hz: 200.0,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    });
    let mut samples = Vec::new();
    let stats = executor
        .run_simulated(2.0, |s, b| {
            samples.push((s.time, b.true_state()[0], s.command, s.mode))
        })
        .unwrap();
    assert!(samples
        .iter()
        .all(|(_, _, u, _)| u.iter().all(|p| (0.0..=limit).contains(p))));
    // The last 0.5 s within 1 % of the joint range (0 … 3.8 rad).
    for &(t, q, _, _) in samples.iter().filter(|s| s.0 >= 1.5) {
        assert!((q - TARGET).abs() < 0.038, "θ({t}) = {q}");
    }
    assert!(samples.iter().all(|s| s.3 != CommandMode::Stale));
    assert_eq!(stats.mpc_errors, 0);
    assert_eq!(stats.mpc_compute_s.len(), 400);
}

#[test]
fn real_time_mode_runs_the_pair() {
    // Wall-clock run: only what must hold on any machine.
    let limit = McKibbenPair::preset().pressure_limit();
    let mut executor = executor(ExecutorConfig {
        mpc_rate_hz: 200.0,
        ..ExecutorConfig::default()
    });
    let mut samples = Vec::new();
    let stats = executor
        .run_realtime(0.3, |s, b| samples.push((s.command, b.true_state()[0])))
        .unwrap();
    assert_eq!(samples.len(), 1500);
    assert!(stats.policies_applied > 5, "{stats:?}");
    assert!(samples
        .iter()
        .all(|(u, _)| u.iter().all(|p| (0.0..=limit).contains(p))));
    assert!(samples.iter().all(|(_, q)| q.is_finite()));
}

#[test]
fn estimator_skips_non_finite_samples_and_holding_fails_out_of_reach() {
    let pair = McKibbenPair::preset();
    let config = McKibbenSimConfig::default();
    let mut estimator = McKibbenEstimator::new(pair, FEEDBACK_DT, McKibbenNoise::for_sim(&config));
    let x0 = start_state(&pair);
    estimator.reset(x0);
    let m = sinew_executor::SensorReading {
        time: 0.0,
        outputs: SVector::from([f64::NAN, x0[2], f64::INFINITY]),
        applied: SVector::zeros(),
    };
    let x = estimator.update(&m, &SVector::from([x0[2], x0[3]]));
    assert!(x.iter().all(|v| v.is_finite()));
    assert_eq!(estimator.rejected_measurements(), 1);
    // 1 kPa mean pressure cannot hold the link at 1.9 rad against gravity.
    assert!(holding_pressures(&pair, START, 1e3).is_none());
}

#[test]
fn the_disturbance_state_converges_to_an_unmodelled_constant_torque() {
    // The plant carries 1.5 N·m the estimator's model does not know. It starts at rest with the
    // model's holding pressures, so that torque accelerates it; the filter must attribute the
    // motion to d rather than to noise.
    let nominal = McKibbenPair::preset();
    let mut plant = nominal;
    plant.external_torque = 1.5;
    let [p1, p2] = holding_pressures(&nominal, START, MEAN_PRESSURE).unwrap();
    let sim_config = McKibbenSimConfig::default();
    let x0 = SVector::from([START, 0.0, p1, p2]);
    let mut sim = mckibben_sim(plant, sim_config).with_state(x0);
    let noise = McKibbenNoise::for_sim(&sim_config).with_disturbance();
    let mut estimator = McKibbenEstimator::new(nominal, FEEDBACK_DT, noise);
    estimator.reset(x0);
    let u = SVector::from([p1, p2]);
    let mut t = 0.0;
    // 0.3 s: the link starts to move under the extra torque; the filter sees it.
    for _ in 0..1500 {
        let m = sim.read().unwrap();
        estimator.update(&m, &u);
        t += FEEDBACK_DT;
        sim.advance_to(t).unwrap();
    }
    let d = estimator.disturbance_torque();
    assert!((d - 1.5).abs() < 0.1, "d̂ = {d} N·m after 0.3 s");
    // Without a disturbance state the estimate stays 0 and is not reported.
    let plain = McKibbenEstimator::new(nominal, FEEDBACK_DT, McKibbenNoise::for_sim(&sim_config));
    assert_eq!(StateEstimator::disturbance(&plain), None);
}

#[test]
fn offset_free_mpc_removes_most_of_the_steady_state_error_on_a_heavier_link() {
    // A link 15 % heavier than the model: without the disturbance the MPC plans for too
    // little torque and the link settles short of the target.
    let mut parameters = *McKibbenPair::preset().parameters();
    parameters.link_mass *= 1.15;
    let plant = McKibbenPair::new(parameters).unwrap();
    let config = ExecutorConfig {
        mpc_rate_hz: 200.0,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let final_error = |offset_free: bool| {
        let mut executor = executor_on(config, plant, offset_free);
        let mut tail = Vec::new();
        executor
            .run_simulated(2.5, |s, b| {
                if s.time >= 2.0 {
                    tail.push((b.true_state()[0] - TARGET).abs());
                }
            })
            .unwrap();
        tail.iter().sum::<f64>() / tail.len() as f64
    };
    let (plain, offset_free) = (final_error(false), final_error(true));
    assert!(
        offset_free < plain / 3.0,
        "mean |θ − θ_ref| over the last 0.5 s: {offset_free} rad offset-free vs {plain} rad"
    );
}

/// The position example's biased run (`position_control --actuator mckibben`, seed 7, ±50 %
/// bias, feedforward + feedback, 0.5 rad step at 0.05 s, 1 s) through the two-rate set-up.
fn biased_position_run() -> sinew_executor::two_rate::StepMetrics {
    use sinew_executor::two_rate;
    let (seed, step, step_time) = (7, 0.5, 0.05);
    let nominal = McKibbenPair::preset();
    let plant = two_rate::biased_mckibben(&nominal, &mut two_rate::Bias::new(seed, 0.5));
    let start = two_rate::MCKIBBEN_REST_ANGLE;
    let reference = StepReference {
        before: SVector::from([start]),
        after: SVector::from([start + step]),
        step_knot: (step_time / two_rate::MCKIBBEN_MPC_DT).round() as usize,
    };
    let x0 = two_rate::mckibben_rest_state(&plant, start).unwrap();
    let (mut time, mut displacement) = (Vec::new(), Vec::new());
    let stats = two_rate::run_mckibben(
        nominal,
        plant,
        two_rate::mckibben_task(reference),
        sinew_executor::PolicyTerms::BOTH,
        1.0,
        x0,
        seed,
        false,
        |sample, backend| {
            time.push(sample.time);
            displacement.push(backend.true_state()[0] - start);
        },
    )
    .unwrap();
    assert_eq!(stats.mpc_errors, 0);
    two_rate::step_metrics(&time, &displacement, step, step_time)
}

#[test]
fn the_biased_position_run_keeps_the_decoupled_estimators_steady_error() {
    // The biased force model leaves the link short whatever the estimator. With MPC ticks that
    // rolled the shifted controls out first, the hand-written estimator with decoupled
    // pressure filters left it 0.179 rad short and the coupled update (the encoder's
    // innovation also correcting the pressures) 0.208 rad. The ticks on carried derivatives
    // leave it 0.154 rad short with the decoupled filters, closer to the 0.153 rad of ticks
    // run to convergence (10 iterations each, either scheme) than the rollout ticks' 0.184.
    let m = biased_position_run();
    println!(
        "biased position run: steady error {} rad, IAE {} rad·s",
        m.steady_state_error, m.integrated_abs_error
    );
    let reference = 0.154;
    assert!(
        (m.steady_state_error - reference).abs() <= 0.05 * reference,
        "steady error {} rad against the decoupled estimator's {reference} rad",
        m.steady_state_error
    );
}
