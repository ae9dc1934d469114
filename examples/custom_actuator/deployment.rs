//! Deploying the joint two-rate: the generic parts, nothing model-specific.

use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::ddp::Mpc;
use sinew::executor::{
    encoder_step, two_mass_encoders, two_rate, ComputeDelay, EstimatorError, Executor,
    ExecutorConfig, FeedbackLaw, LinearSensor, ModelFilter, PolicyTerms, RunStats, SafeMode,
    SimBackend, SimSettings,
};
use sinew::prelude::*;

use super::error::CustomActuatorError;
use super::joint::HarmonicDriveJoint;

/// Board (feedback and filter) period (s).
pub const FEEDBACK_DT: f64 = 2e-4;
/// MPC knot period (s).
pub const MPC_DT: f64 = 1e-3;
/// MPC horizon (knots).
pub const HORIZON: usize = 100;
/// When the reference steps (s).
pub const STEP_TIME: f64 = 0.05;
/// Current limit (A).
pub const CURRENT_LIMIT: f64 = 5.0;

/// The joint's sensors: a 4096-count motor encoder and a 2^14-count joint encoder.
pub fn sensor() -> Result<LinearSensor<4, 2>, EstimatorError> {
    let steps = SVector::from([encoder_step(4096), encoder_step(1 << 14)]);
    LinearSensor::new(two_mass_encoders(), SVector::zeros(), steps)
}

/// The board's extended Kalman filter on the nominal model (RK4 at 5 kHz, AD Jacobian),
/// random accelerations of intensity 10⁴ (rad/s²)²·s on the motor and 10² on the link for
/// what the model gets wrong.
pub fn filter(
    model: HarmonicDriveJoint,
) -> Result<ModelFilter<HarmonicDriveJoint, 4, 1, 2>, EstimatorError> {
    let intensity = SVector::from([0.0, 1e4, 0.0, 1e2]);
    ModelFilter::for_model(model, FEEDBACK_DT, sensor()?, intensity)
}

/// The simulated plant: RK4 at 20 kHz, the sensors above, 10 mA of current noise.
pub fn plant(
    model: HarmonicDriveJoint,
    seed: u64,
) -> Result<SimBackend<HarmonicDriveJoint, 4, 1, 2>, EstimatorError> {
    let settings = SimSettings {
        input_noise_std: SVector::from([0.01]),
        seed,
        ..SimSettings::new(sensor()?)
    };
    Ok(SimBackend::new(model, settings))
}

/// [t (s), q (rad), i (A)] of every 5 kHz tick of a run.
pub type Trace = Vec<[f64; 3]>;

/// One two-rate run: the MPC plans on `nominal`, the plant is `real`; the reference steps
/// from 0 to `target` (rad) at [`STEP_TIME`]. Returns the time (s), the true joint angle q
/// (rad) and the current (A) of every 5 kHz tick, and the run's statistics.
pub fn deploy(
    nominal: HarmonicDriveJoint,
    real: HarmonicDriveJoint,
    target: f64,
    terms: PolicyTerms,
    duration_s: f64,
    seed: u64,
) -> Result<(Trace, RunStats), CustomActuatorError> {
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference: StepReference {
            before: SVector::from([0.0]),
            after: SVector::from([target]),
            step_knot: (STEP_TIME / MPC_DT).round() as usize,
        },
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2 / (nominal.ratio * nominal.ratio), 0.0, 1e2]),
        },
    };
    let problem = Problem::new(Discretized::new(nominal, Rk4, MPC_DT), task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([CURRENT_LIMIT])));
    // The paper's real-time scheme: one DDP step per tick, the gains of its backward pass.
    let options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let mpc = Mpc::new(problem, options, 1)?;
    let law = FeedbackLaw::<4, 1, HORIZON>::symmetric(
        SVector::from([CURRENT_LIMIT]),
        SafeMode::ZeroInput,
    )?;
    let config = ExecutorConfig {
        feedback_rate_hz: 1.0 / FEEDBACK_DT,
        mpc_rate_hz: 1.0 / MPC_DT,
        terms,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, filter(nominal)?, plant(real, seed)?, config)?;
    let mut trace = Vec::new();
    let stats = executor.run_simulated(duration_s, |sample, sim| {
        trace.push([sample.time, sim.true_state()[2], sample.command[0]]);
    })?;
    Ok((trace, stats))
}

/// Step-response figures after [`STEP_TIME`]: steady-state error (rad, mean |q − target| over
/// the last 10 %), overshoot (% of the step) and ∫|q − target| dt (rad·s), by
/// [`two_rate::step_metrics`].
pub fn step_figures(trace: &[[f64; 3]], target: f64) -> (f64, f64, f64) {
    let (time, q): (Vec<f64>, Vec<f64>) = trace.iter().map(|r| (r[0], r[1])).unzip();
    let m = two_rate::step_metrics(&time, &q, target, STEP_TIME);
    (
        m.steady_state_error,
        m.overshoot_pct,
        m.integrated_abs_error,
    )
}

/// The runs of `position_control`: the nominal plant with both terms, then the biased plant
/// with feedforward only, feedback only and both.
pub const RUNS: [(&str, bool, PolicyTerms); 4] = [
    ("ideal_ff_fb", false, PolicyTerms::BOTH),
    (
        "biased_ff",
        true,
        PolicyTerms {
            feedforward: true,
            feedback: false,
        },
    ),
    (
        "biased_fb",
        true,
        PolicyTerms {
            feedforward: false,
            feedback: true,
        },
    ),
    ("biased_ff_fb", true, PolicyTerms::BOTH),
];
