//! Shared set-up of the two-rate examples: biased plants, the estimator, the executor run,
//! step-response metrics. (Not an example itself: cargo only builds examples/*.rs.)
#![allow(dead_code)]

use sinew::actuators::{ScrewCableSea, StiffSea};
use sinew::ddp::Mpc;
use sinew::dynamics::Linearization;
use sinew::executor::{
    ComputeDelay, Estimator, Executor, ExecutorConfig, ExternalTorqueInput, FeedbackLaw,
    PolicyTerms, RunStats, SafeMode, Sample, SimBackend, SimConfig,
};
use sinew::prelude::*;

/// MPC knot period (s) and horizon (knots): 0.1 s ahead at 1 kHz.
pub const MPC_DT: f64 = 1e-3;
pub const HORIZON: usize = 100;

/// Uniform factors in [1 − bias, 1 + bias] from a seeded stream.
pub struct Bias(pub u64, pub f64);

impl Bias {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        1.0 + self.1 * (2.0 * unit - 1.0)
    }

    fn apply(&mut self, values: &mut [&mut f64]) {
        for value in values {
            **value *= self.next();
        }
    }
}

/// The screw-cable plant with inertias, stiffness, frictions and K_T each biased (R is a
/// design value and stays).
pub fn biased_screw_cable(nominal: &ScrewCableSea, bias: &mut Bias) -> ScrewCableSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The stiff-SEA plant biased the same way.
pub fn biased_stiff_sea(nominal: &StiffSea, bias: &mut Bias) -> StiffSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.spring_damping,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The board's Kalman filter on the linearisation at rest of `linear_model` (its Coulomb
/// friction removed by the caller: it enters as process noise), encoder variances from the
/// quantisation step²/12, the spring for the torque estimate.
pub fn estimator<M: ContinuousDynamics<4, 1>>(
    linear_model: M,
    reduction: f64,
    stiffness: f64,
    sim: &SimConfig,
) -> Result<Estimator, Box<dyn std::error::Error>> {
    // Continuous A_c, B_c by AD: an explicit-Euler step of 1 s is x + ẋ.
    let mut lin = Linearization::default();
    Discretized::new(linear_model, ExplicitEuler, 1.0).linearize(
        &SVector::zeros(),
        &SVector::zeros(),
        &mut lin,
    );
    let variance = |counts: u32| (std::f64::consts::TAU / counts as f64).powi(2) / 12.0;
    Ok(Estimator::from_continuous(
        lin.f_x - SMatrix::<f64, 4, 4>::identity(),
        lin.f_u.column(0).into_owned(),
        1.0 / 5000.0,
        SMatrix::from_diagonal(&SVector::from([0.0, 1e4, 0.0, 1e2])),
        SMatrix::from_diagonal(&SVector::from([
            variance(sim.motor_encoder_counts),
            variance(sim.joint_encoder_counts),
        ])),
    )?
    .with_spring(reduction, stiffness)?)
}

/// One two-rate run (its settings are the run's description, hence the argument count): MPC (RK4 at 1 ms in 4 sub-steps, 2 iterations per tick) of `nominal` with
/// `task`, board feedback at 5 kHz, `backend` as the plant. `record` sees every 5 kHz tick.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate<M, C>(
    nominal: M,
    estimator: Estimator,
    backend: SimBackend<M>,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    record: impl FnMut(&Sample, &SimBackend<M>),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
    C: Cost<4, 1>,
{
    // RK4 at 1 ms in 4 sub-steps: the smooth friction is stiff (REFERENCE §1).
    let dynamics = Discretized::new(nominal, Rk4, MPC_DT).with_substeps(4);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([current_limit])));
    let mpc = Mpc::new(problem, MPC_DT, Options::default(), 2)?;
    let law = FeedbackLaw::<4, 1, HORIZON>::symmetric(
        SVector::from([current_limit]),
        SafeMode::ZeroCurrent,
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

/// Mean and 99th percentile of the MPC tick compute times (µs).
pub fn tick_times_us(stats: &RunStats) -> (f64, f64) {
    let mut ticks: Vec<f64> = stats.mpc_compute_s.iter().map(|s| s * 1e6).collect();
    ticks.sort_by(f64::total_cmp);
    let mean = ticks.iter().sum::<f64>() / ticks.len() as f64;
    (
        mean,
        ticks[((ticks.len() as f64 * 0.99) as usize).min(ticks.len() - 1)],
    )
}

/// Step-response figures of a signal y(t) stepping from 0 to `target` at `step_time`.
pub struct StepMetrics {
    /// 10–90 % rise time (s).
    pub rise_time_s: f64,
    /// Time after the step from which y stays within 2 % of the target (s).
    pub settling_time_s: f64,
    /// Peak overshoot (% of the step).
    pub overshoot_pct: f64,
    /// Mean |y − target| over the last 10 % of the run.
    pub steady_state_error: f64,
    /// ∫|y − target| dt after the step.
    pub integrated_abs_error: f64,
}

pub fn step_metrics(time: &[f64], y: &[f64], target: f64, step_time: f64) -> StepMetrics {
    let after: Vec<(f64, f64)> = time
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= step_time)
        .map(|(t, y)| (*t, *y))
        .collect();
    let first = |level: f64| {
        after
            .iter()
            .find(|(_, y)| *y >= level * target)
            .map_or(f64::NAN, |(t, _)| *t)
    };
    let band = 0.02 * target.abs();
    let settling = after
        .iter()
        .rposition(|(_, y)| (y - target).abs() > band)
        .map_or(0.0, |i| {
            after.get(i + 1).map_or(f64::NAN, |p| p.0 - step_time)
        });
    let peak = after
        .iter()
        .map(|(_, y)| *y)
        .fold(f64::NEG_INFINITY, f64::max);
    let tail = &after[after.len() * 9 / 10..];
    let dt = if time.len() > 1 {
        time[1] - time[0]
    } else {
        0.0
    };
    StepMetrics {
        rise_time_s: first(0.9) - first(0.1),
        settling_time_s: settling,
        overshoot_pct: 100.0 * ((peak - target) / target).max(0.0),
        steady_state_error: tail.iter().map(|(_, y)| (y - target).abs()).sum::<f64>()
            / tail.len() as f64,
        integrated_abs_error: after
            .iter()
            .map(|(_, y)| (y - target).abs() * dt)
            .sum::<f64>(),
    }
}
