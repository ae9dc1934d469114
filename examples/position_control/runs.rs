//! The runs: a position step on a two-mass SEA, in simulation or behind a CAN or MIT
//! backend, and on the McKibben pair.

use serde::Serialize;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::McKibbenPair;
use sinew::can::two_rate as can_two_rate;
use sinew::can::two_rate::BackendChoice;
use sinew::can::Clock;
use sinew::costs::StepReference;
use sinew::executor::two_rate::{self, Bias, MPC_DT};
use sinew::executor::{ExternalTorqueInput, PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;

use super::error::PositionControlError;
use super::options::{Args, BackendClock};

/// When the reference steps (s).
pub const STEP_TIME: f64 = 0.05;

/// One run's figures, as summary.json has them (`null` for what the run does not have: a
/// rise or settling time never reached, tick times of a run without MPC ticks).
#[derive(Serialize)]
pub struct RunSummary {
    pub name: String,
    pub rise_time_s: Option<f64>,
    pub settling_time_s: Option<f64>,
    pub overshoot_pct: f64,
    pub steady_state_error_rad: f64,
    pub integrated_abs_error_rad_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_current_a: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_pressure_mpa: Option<f64>,
    pub mpc_tick_us_mean: Option<f64>,
    pub mpc_tick_us_p99: Option<f64>,
    pub safe_commands: u64,
    pub mpc_errors: usize,
    /// Largest |θm/R − q| of the plant (rad; SEA actuators in simulation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_spring_deflection_rad: Option<f64>,
    /// Largest |ωm| of the plant (rad/s; SEA actuators in simulation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_motor_speed_rad_s: Option<f64>,
}

/// The signals of a run, one entry per 5 kHz tick.
pub struct Trace {
    pub time: Vec<f64>,
    pub q: Vec<f64>,
    pub q_hat: Vec<f64>,
    pub current: Vec<f64>,
    /// The second input (P₂_ref, Pa) of the McKibben pair; empty otherwise.
    pub current2: Vec<f64>,
}

/// The actuator-specific pieces of a run.
pub struct Actuated<M> {
    pub nominal: M,
    pub biased: M,
    pub linear: M,
    pub design: two_rate::Design,
}

/// One run on a two-mass SEA (or the board or motor behind `--backend`): the step from 0 to
/// `--step` at [`STEP_TIME`], the plant biased or not, with the policy's `terms`.
pub fn run<M>(
    name: &str,
    a: &Actuated<M>,
    biased: bool,
    terms: PolicyTerms,
    args: &Args,
) -> Result<(RunSummary, Trace), PositionControlError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([args.step]),
        step_knot: (STEP_TIME / MPC_DT).round() as usize,
    };
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([
                0.0,
                1e2 / (a.design.reduction * a.design.reduction),
                0.0,
                1e2,
            ]),
        },
    };
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::default()
    };
    let estimator = two_rate::estimator(a.linear, a.design.reduction, a.design.stiffness, &sim)?;
    let backend = SimBackend::new(if biased { a.biased } else { a.nominal }, sim);
    let mut trace = Trace {
        time: Vec::new(),
        q: Vec::new(),
        q_hat: Vec::new(),
        current: Vec::new(),
        current2: Vec::new(),
    };
    let mut can = can_two_rate::CanOptions {
        clock: match args.backend_clock {
            BackendClock::Lockstep => Clock::Lockstep,
            BackendClock::Realtime => Clock::FreeRunning,
        },
        log: args.can_log.as_deref(),
        ..can_two_rate::CanOptions::default()
    };
    can.faults.drop_fraction = args.can_drop;
    can.faults.reorder_fraction = args.can_reorder;
    can.faults.delay_frames = args.can_delay;
    can.faults.seed = args.seed;
    let limits = two_rate::StateLimits {
        reduction: a.design.reduction,
        deflection_rad: args.deflection_limit,
        motor_speed_rad_s: args.speed_limit,
    };
    let (mut max_deflection, mut max_speed) = (None::<f64>, None::<f64>);
    let stats = match &args.backend {
        BackendChoice::Mit(spec) => {
            if args.deflection_limit.is_some() || args.speed_limit.is_some() {
                return Err(PositionControlError::MitStateLimits);
            }
            can_two_rate::run_two_rate_mit(
                spec,
                can.clock,
                a.nominal,
                a.linear,
                a.design,
                task,
                terms,
                args.duration,
                |sample: &sinew::executor::Sample<4, 1>, q: f64| {
                    trace.time.push(sample.time);
                    trace.q.push(q);
                    trace.q_hat.push(sample.estimate[2]);
                    trace.current.push(sample.command[0]);
                },
            )?
        }
        _ => can_two_rate::run_two_rate_on_limited(
            &args.backend,
            &can,
            a.nominal,
            estimator,
            backend,
            task,
            a.design.current_limit,
            terms,
            args.duration,
            limits,
            |sample, q, truth| {
                trace.time.push(sample.time);
                trace.q.push(q);
                trace.q_hat.push(sample.estimate[2]);
                trace.current.push(sample.command[0]);
                if let Some(x) = truth {
                    let deflection = (x[0] / a.design.reduction - x[2]).abs();
                    max_deflection = Some(max_deflection.unwrap_or(0.0).max(deflection));
                    max_speed = Some(max_speed.unwrap_or(0.0).max(x[1].abs()));
                }
            },
        )?,
    };
    let m = two_rate::step_metrics(&trace.time, &trace.q, args.step, STEP_TIME);
    let ticks = two_rate::tick_times_us(&stats);
    let summary = RunSummary {
        name: name.to_string(),
        rise_time_s: m.rise_time_s,
        settling_time_s: m.settling_time_s,
        overshoot_pct: m.overshoot_pct,
        steady_state_error_rad: m.steady_state_error,
        integrated_abs_error_rad_s: m.integrated_abs_error,
        peak_current_a: Some(trace.current.iter().fold(0.0, |m, i| m.max(i.abs()))),
        peak_pressure_mpa: None,
        mpc_tick_us_mean: ticks.map(|t| t.mean),
        mpc_tick_us_p99: ticks.map(|t| t.p99),
        safe_commands: stats.safe_commands,
        mpc_errors: stats.mpc_errors,
        max_spring_deflection_rad: max_deflection,
        max_motor_speed_rad_s: max_speed,
    };
    Ok((summary, trace))
}

/// One McKibben run: the step from rest at 1.90 rad to 1.90 rad + `--step`.
pub fn run_mckibben(
    name: &str,
    nominal: McKibbenPair,
    plant: McKibbenPair,
    terms: PolicyTerms,
    args: &Args,
) -> Result<(RunSummary, Trace), PositionControlError> {
    let start = two_rate::MCKIBBEN_REST_ANGLE;
    let reference = StepReference {
        before: SVector::from([start]),
        after: SVector::from([start + args.step]),
        step_knot: (STEP_TIME / two_rate::MCKIBBEN_MPC_DT).round() as usize,
    };
    // Both plants start at rest: the biased one held by its own pressures.
    let x0 = two_rate::mckibben_rest_state(&plant, start)?;
    let mut trace = Trace {
        time: Vec::new(),
        q: Vec::new(),
        q_hat: Vec::new(),
        current: Vec::new(),
        current2: Vec::new(),
    };
    let stats = two_rate::run_mckibben(
        nominal,
        plant,
        two_rate::mckibben_task(reference),
        terms,
        args.duration,
        x0,
        args.seed,
        args.offset_free,
        |sample, backend| {
            trace.time.push(sample.time);
            trace.q.push(backend.true_state()[0]);
            trace.q_hat.push(sample.estimate[0]);
            trace.current.push(sample.command[0]);
            trace.current2.push(sample.command[1]);
        },
    )?;
    let displacement: Vec<f64> = trace.q.iter().map(|q| q - start).collect();
    let m = two_rate::step_metrics(&trace.time, &displacement, args.step, STEP_TIME);
    let ticks = two_rate::tick_times_us(&stats);
    let peak = trace
        .current
        .iter()
        .chain(&trace.current2)
        .fold(0.0, |m: f64, p| m.max(p.abs()));
    let summary = RunSummary {
        name: name.to_string(),
        rise_time_s: m.rise_time_s,
        settling_time_s: m.settling_time_s,
        overshoot_pct: m.overshoot_pct,
        steady_state_error_rad: m.steady_state_error,
        integrated_abs_error_rad_s: m.integrated_abs_error,
        peak_current_a: None,
        peak_pressure_mpa: Some(peak * 1e-6),
        mpc_tick_us_mean: ticks.map(|t| t.mean),
        mpc_tick_us_p99: ticks.map(|t| t.p99),
        safe_commands: stats.safe_commands,
        mpc_errors: stats.mpc_errors,
        max_spring_deflection_rad: None,
        max_motor_speed_rad_s: None,
    };
    Ok((summary, trace))
}

/// The runs of a two-mass SEA: one on a board or motor, else ideal and biased with ff, fb and
/// both.
pub fn all_runs<M>(
    a: &Actuated<M>,
    args: &Args,
) -> Result<Vec<(RunSummary, Trace)>, PositionControlError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let feedforward_only = PolicyTerms {
        feedforward: true,
        feedback: false,
    };
    let feedback_only = PolicyTerms {
        feedforward: false,
        feedback: true,
    };
    if let BackendChoice::Can(_) = args.backend {
        // The board has one plant: one run on it.
        return Ok(vec![run("can_ff_fb", a, false, PolicyTerms::BOTH, args)?]);
    }
    if let BackendChoice::Mit(_) = args.backend {
        return Ok(vec![run("mit_ff_fb", a, false, PolicyTerms::BOTH, args)?]);
    }
    Ok(vec![
        run("ideal_ff_fb", a, false, PolicyTerms::BOTH, args)?,
        run("biased_ff", a, true, feedforward_only, args)?,
        run("biased_fb", a, true, feedback_only, args)?,
        run("biased_ff_fb", a, true, PolicyTerms::BOTH, args)?,
    ])
}

/// The SEA `M`'s preset, biased plant and estimator model.
pub fn actuated<M: two_rate::TwoMassSea>(bias: &mut Bias) -> Actuated<M> {
    let nominal = M::preset_model();
    Actuated {
        nominal,
        biased: nominal.biased(bias),
        linear: nominal.linear(),
        design: nominal.design(),
    }
}
