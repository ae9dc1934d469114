//! Torque control with the two-rate scheme (paper §3, Fig. 12): the spring torque
//! τ_s = k(θm/R − q) steps from 0 while the output pushes on a compliant environment, on
//! plants whose parameters are biased by 0, 10, 25 and 50 % (seeded), feedforward + feedback.
//! `--actuator mckibben`: the pair's joint torque R(F₁ − F₂), nonlinear in the state
//! ([`McKibbenTorqueTracking`], AD derivatives), computed on the board from the measured
//! pressures with the nominal force model — so a biased force model biases the torque itself
//! (no torque sensor), unlike the SEAs, whose spring torque is measured by the encoders.
//!
//!     cargo run --release --example torque_control -- --out out/torque_control
//!
//! Writes `bias_<p>.csv`, `torque.svg`, `current.svg` and `summary.json` to `--out`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use serde::Serialize;
use sinew::actuators::tasks::{McKibbenTorqueTracking, OutputTracking, TaskWeights};
use sinew::actuators::{McKibbenPair, StiffSea};
use sinew::costs::StepReference;
use sinew::dynamics::Linearization;
use sinew::executor::{
    EstimatorError, ExternalTorqueInput, PneumaticModel, PolicyTerms, SimBackend, SimConfig,
};
use sinew::prelude::*;
use sinew_cli::report::{self, ReportError, Series, XAxis};

use sinew::executor::two_rate::{self, Bias, TickTimes, TwoRateError, MPC_DT};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Actuator {
    /// The paper's screw-nut-cable SEA (Table 1).
    ScrewCable,
    /// The stiff SEA preset.
    StiffSea,
    /// The antagonistic McKibben pair preset: its joint torque R(F₁ − F₂) from rest at
    /// 1.90 rad (the link against an environment spring there).
    Mckibben,
}

/// Two-rate MPC torque step against an environment spring.
#[derive(Parser)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/torque_control")]
    out: PathBuf,
    /// Actuator model.
    #[arg(long, value_enum, default_value_t = Actuator::ScrewCable)]
    actuator: Actuator,
    /// Torque step (N·m); default 5 N·m on the SEAs, 2 N·m on the McKibben pair (5 N·m above
    /// its holding torque at 1.90 rad saturates the agonist at 0.4 MPa).
    #[arg(long)]
    step: Option<f64>,
    /// Environment stiffness at the output (N·m/rad).
    #[arg(long, default_value_t = 300.0)]
    environment_stiffness: f64,
    /// Simulated time (s); default 0.5 s on the SEAs, 1 s on the McKibben pair (pressure lags
    /// of 0.13–0.18 s).
    #[arg(long)]
    duration: Option<f64>,
    /// Weight of the torque error in the MPC cost, per (N·m)².
    #[arg(long, default_value_t = 1e2)]
    torque_weight: f64,
    /// Weight of the current in the MPC cost, per A² (default: the actuator's, see `Actuated`).
    #[arg(long)]
    effort_weight: Option<f64>,
    /// Seed of the parameter bias and of the sensor noise.
    #[arg(long, default_value_t = 7)]
    seed: u64,
}

impl Args {
    fn mckibben(&self) -> bool {
        matches!(self.actuator, Actuator::Mckibben)
    }
    /// The torque step (N·m): `--step`, or the actuator's default.
    fn step(&self) -> f64 {
        self.step.unwrap_or(if self.mckibben() { 2.0 } else { 5.0 })
    }
    /// The simulated time (s): `--duration`, or the actuator's default.
    fn duration(&self) -> f64 {
        self.duration
            .unwrap_or(if self.mckibben() { 1.0 } else { 0.5 })
    }
}

const STEP_TIME: f64 = 0.05; // s
const BIAS_LEVELS: [f64; 4] = [0.0, 0.10, 0.25, 0.50];

/// The actuator's output held by an environment spring: τ_ext = −k_env·q (N·m).
#[derive(Clone, Copy)]
struct AgainstEnvironment<M> {
    actuator: M,
    stiffness: f64,
    load_inertia: f64,
}

impl<M: ContinuousDynamics<4, 1>> ContinuousDynamics<4, 1> for AgainstEnvironment<M> {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let mut xdot = self.actuator.derivative(x, u);
        xdot[3] -= x[2] * (self.stiffness / self.load_inertia);
        xdot
    }
    fn is_velocity(&self, index: usize) -> bool {
        self.actuator.is_velocity(index)
    }
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
        out: &mut Linearization<4, 1>,
    ) -> bool {
        if !self.actuator.jacobian(x, u, out) {
            return false;
        }
        let rate = self.stiffness / self.load_inertia;
        out.f[3] -= x[2] * rate;
        out.f_x[(3, 2)] -= rate;
        true
    }
}

impl<M: ExternalTorqueInput> ExternalTorqueInput for AgainstEnvironment<M> {
    fn set_external_torque(&mut self, torque: f64) {
        self.actuator.set_external_torque(torque);
    }
}

#[derive(Serialize)]
struct RunSummary {
    name: String,
    bias: f64,
    rise_time_s: Option<f64>,
    settling_time_s: Option<f64>,
    overshoot_pct: f64,
    steady_state_error_nm: f64,
    integrated_abs_error_nm_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    peak_current_a: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    peak_pressure_mpa: Option<f64>,
    mpc_tick_us_mean: Option<f64>,
    mpc_tick_us_p99: Option<f64>,
}

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
enum TorqueControlError {
    /// The SEA's Kalman filter could not be built.
    #[error("the Kalman filter: {0}")]
    Estimator(#[from] EstimatorError),
    /// A two-rate run (or the McKibben pair's rest state) failed.
    #[error("the two-rate run: {0}")]
    TwoRate(#[from] TwoRateError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

#[derive(Default)]
struct Trace {
    time: Vec<f64>,
    torque: Vec<f64>,
    current: Vec<f64>,
}

/// Per-actuator data: the torque row c (τ_s = c·x) and the model pieces.
struct Actuated<M> {
    nominal: M,
    biased: Vec<M>,
    linear: M,
    torque_row: SVector<f64, 4>,
    design: two_rate::Design,
    /// The MPC's weight on the current (per A²): 1e-3 on the screw-cable SEA; 1 on the stiff
    /// SEA, whose spring gives 50 N·m of torque per motor radian: with 1e-3 its Riccati gains
    /// turn the 12-bit motor encoder's quantisation into current that bangs between the limits
    /// (73–115 % overshoot; 6–9 % with 1).
    effort_weight: f64,
}

fn runs<M>(a: &Actuated<M>, args: &Args) -> Result<Vec<(RunSummary, Trace)>, TorqueControlError>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static,
{
    let environment = |actuator: M| AgainstEnvironment {
        actuator,
        stiffness: args.environment_stiffness,
        load_inertia: a.design.load_inertia,
    };
    let mut out = Vec::new();
    for (level, plant) in BIAS_LEVELS.iter().zip(&a.biased) {
        let reference = StepReference {
            before: SVector::from([0.0]),
            after: SVector::from([args.step()]),
            step_knot: (STEP_TIME / MPC_DT).round() as usize,
        };
        let task = OutputTracking {
            output: a.torque_row,
            reference,
            weights: TaskWeights {
                tracking: args.torque_weight,
                effort: SVector::from([args.effort_weight.unwrap_or(a.effort_weight)]),
                terminal_tracking: args.torque_weight,
                terminal_state: SVector::from([
                    0.0,
                    1e-2 / (a.design.reduction * a.design.reduction),
                    0.0,
                    1e-2,
                ]),
            },
        };
        let sim = SimConfig {
            seed: args.seed,
            ..SimConfig::default()
        };
        let estimator = two_rate::estimator(
            environment(a.linear),
            a.design.reduction,
            a.design.stiffness,
            &sim,
        )?;
        let backend = SimBackend::new(environment(*plant), sim);
        let mut trace = Trace::default();
        let stats = two_rate::run_two_rate(
            environment(a.nominal),
            estimator,
            backend,
            task,
            a.design.current_limit,
            PolicyTerms::BOTH,
            args.duration(),
            |sample, backend| {
                trace.time.push(sample.time);
                // The true spring torque: the nominal torque row on the true state.
                trace.torque.push(a.torque_row.dot(backend.true_state()));
                trace.current.push(sample.command[0]);
            },
        )?;
        let m = two_rate::step_metrics(&trace.time, &trace.torque, args.step(), STEP_TIME);
        let ticks = two_rate::tick_times_us(&stats);
        out.push((
            RunSummary {
                name: format!("bias_{:.0}", level * 100.0),
                bias: *level,
                rise_time_s: m.rise_time_s,
                settling_time_s: m.settling_time_s,
                overshoot_pct: m.overshoot_pct,
                steady_state_error_nm: m.steady_state_error,
                integrated_abs_error_nm_s: m.integrated_abs_error,
                peak_current_a: Some(trace.current.iter().fold(0.0, |m, i| m.max(i.abs()))),
                peak_pressure_mpa: None,
                mpc_tick_us_mean: ticks.map(|t| t.mean),
                mpc_tick_us_p99: ticks.map(|t| t.p99),
            },
            trace,
        ));
    }
    Ok(out)
}

/// The McKibben link pushing on an environment spring of stiffness `stiffness` (N·m/rad) that
/// is relaxed at `contact_angle` (rad): θ̈ gains −k_env(θ − θ_c)/I.
#[derive(Clone, Copy)]
struct McKibbenAgainstEnvironment {
    pair: McKibbenPair,
    stiffness: f64,
    contact_angle: f64,
}

impl ContinuousDynamics<4, 2> for McKibbenAgainstEnvironment {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 2>) -> SVector<S, 4> {
        let mut xdot = self.pair.derivative(x, u);
        xdot[1] -= (x[0] - self.contact_angle) * (self.stiffness / self.pair.link_inertia());
        xdot
    }
    fn is_velocity(&self, index: usize) -> bool {
        self.pair.is_velocity(index)
    }
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 2>,
        out: &mut Linearization<4, 2>,
    ) -> bool {
        if !self.pair.jacobian(x, u, out) {
            return false;
        }
        let rate = self.stiffness / self.pair.link_inertia();
        out.f[1] -= (x[0] - self.contact_angle) * rate;
        out.f_x[(1, 0)] -= rate;
        true
    }
}

impl ExternalTorqueInput for McKibbenAgainstEnvironment {
    fn set_external_torque(&mut self, torque: f64) {
        self.pair.external_torque = torque;
    }
}

impl PneumaticModel for McKibbenAgainstEnvironment {
    fn pair(&self) -> &McKibbenPair {
        &self.pair
    }
}

/// The McKibben torque steps: from rest at 1.90 rad held by the plant's own pressures
/// (joint torque τ₀ = the gravity torque there), τ_ref steps from τ₀ to τ₀ + `--step`; the
/// trace holds τ − τ₀ and P₁_ref (MPa).
fn mckibben_runs(args: &Args) -> Result<Vec<(RunSummary, Trace)>, TorqueControlError> {
    let nominal = McKibbenPair::preset();
    let start = two_rate::MCKIBBEN_REST_ANGLE;
    let environment = |pair: McKibbenPair| McKibbenAgainstEnvironment {
        pair,
        stiffness: args.environment_stiffness,
        contact_angle: start,
    };
    let mut out = Vec::new();
    for level in BIAS_LEVELS {
        let plant = two_rate::biased_mckibben(&nominal, &mut Bias::new(args.seed, level));
        let x0 = two_rate::mckibben_rest_state(&plant, start)?;
        // The model's torque at the start: the reference before the step.
        let held = nominal.gravity_torque(start);
        let reference = StepReference {
            before: SVector::from([held]),
            after: SVector::from([held + args.step()]),
            step_knot: (STEP_TIME / two_rate::MCKIBBEN_MPC_DT).round() as usize,
        };
        let task = McKibbenTorqueTracking::new(nominal, reference);
        let mut trace = Trace::default();
        let true_held = plant.joint_torque(&x0);
        let stats = two_rate::run_mckibben(
            environment(nominal),
            environment(plant),
            task,
            PolicyTerms::BOTH,
            args.duration(),
            x0,
            args.seed,
            false,
            |sample, sim| {
                trace.time.push(sample.time);
                trace
                    .torque
                    .push(sim.plant().pair.joint_torque(sim.true_state()) - true_held);
                trace.current.push(sample.command[0] * 1e-6);
            },
        )?;
        let m = two_rate::step_metrics(&trace.time, &trace.torque, args.step(), STEP_TIME);
        let ticks = two_rate::tick_times_us(&stats);
        out.push((
            RunSummary {
                name: format!("bias_{:.0}", level * 100.0),
                bias: level,
                rise_time_s: m.rise_time_s,
                settling_time_s: m.settling_time_s,
                overshoot_pct: m.overshoot_pct,
                steady_state_error_nm: m.steady_state_error,
                integrated_abs_error_nm_s: m.integrated_abs_error,
                peak_current_a: None,
                peak_pressure_mpa: Some(trace.current.iter().fold(0.0, |m, p| m.max(p.abs()))),
                mpc_tick_us_mean: ticks.map(|t| t.mean),
                mpc_tick_us_p99: ticks.map(|t| t.p99),
            },
            trace,
        ));
    }
    Ok(out)
}

/// The SEA `M`'s preset, its plants at each bias level and its estimator model.
fn actuated<M: two_rate::TwoMassSea>(seed: u64, effort_weight: f64) -> Actuated<M> {
    let nominal = M::preset_model();
    Actuated {
        nominal,
        biased: BIAS_LEVELS
            .iter()
            .map(|&b| nominal.biased(&mut Bias::new(seed, b)))
            .collect(),
        linear: nominal.linear(),
        torque_row: nominal.torque_row(),
        design: nominal.design(),
        effort_weight,
    }
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("torque_control: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), TorqueControlError> {
    let results = match args.actuator {
        // The stiff SEA's current weight: see `Actuated::effort_weight`.
        Actuator::ScrewCable => runs(&actuated::<ScrewCableSea>(args.seed, 1e-3), args)?,
        Actuator::StiffSea => runs(&actuated::<StiffSea>(args.seed, 1.0), args)?,
        Actuator::Mckibben => mckibben_runs(args)?,
    };
    let (input_name, input_title, input_axis, input_unit) = match args.actuator {
        Actuator::Mckibben => (
            "p1_ref_mpa",
            "Agonist pressure reference",
            "P₁_ref (MPa)",
            "MPa",
        ),
        _ => ("current", "Motor current", "i (A)", "A"),
    };

    report::create_dir(&args.out)?;
    println!("{:?} actuator, torque step 0 → {} N·m at t = {STEP_TIME} s against a {} N·m/rad environment:", args.actuator, args.step(), args.environment_stiffness);
    for (s, trace) in &results {
        let peak = s.peak_current_a.or(s.peak_pressure_mpa);
        let peak = peak.map_or_else(|| "none".into(), |p| format!("{p:5.2} {input_unit}"));
        let ticks = s.mpc_tick_us_mean.zip(s.mpc_tick_us_p99);
        let ticks = ticks.map(|(mean, p99)| TickTimes { mean, p99 });
        println!(
            "  {:9} rise {:>11}  settle {:>11}  overshoot {:5.1} %  steady error {:.2e} N·m  IAE {:.4} N·m·s  peak {peak}  MPC tick {}",
            s.name, two_rate::format_time(s.rise_time_s), two_rate::format_time(s.settling_time_s), s.overshoot_pct, s.steady_state_error_nm, s.integrated_abs_error_nm_s, two_rate::format_tick_times(ticks)
        );
        let rows: Vec<Vec<f64>> = (0..trace.time.len())
            .map(|k| {
                vec![
                    trace.time[k],
                    trace.torque[k],
                    if trace.time[k] >= STEP_TIME {
                        args.step()
                    } else {
                        0.0
                    },
                    trace.current[k],
                ]
            })
            .collect();
        report::write_csv(
            &args.out.join(format!("{}.csv", s.name)),
            &["t", "spring_torque", "torque_ref", input_name],
            &rows,
        )?;
    }
    let curves = |pick: fn(&Trace) -> &Vec<f64>| -> Vec<(String, Vec<(f64, f64)>)> {
        results
            .iter()
            .map(|(s, tr)| {
                (
                    s.name.clone(),
                    tr.time
                        .iter()
                        .copied()
                        .zip(pick(tr).iter().copied())
                        .collect(),
                )
            })
            .collect()
    };
    for (file, title, unit, c) in [
        (
            "torque.svg",
            "Spring torque step",
            "τ_s (N·m)",
            curves(|t| &t.torque),
        ),
        (
            "current.svg",
            input_title,
            input_axis,
            curves(|t| &t.current),
        ),
    ] {
        let s: Vec<Series<'_>> = c
            .iter()
            .map(|(n, c)| Series { name: n, points: c })
            .collect();
        report::line_plot(
            &args.out.join(file),
            title,
            "t (s)",
            unit,
            XAxis::Linear,
            &s,
        )?;
    }
    let runs: Vec<&RunSummary> = results.iter().map(|(s, _)| s).collect();
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "actuator": format!("{:?}", args.actuator),
            "step_nm": args.step(),
            "environment_stiffness_nm_per_rad": args.environment_stiffness,
            "seed": args.seed,
            "runs": runs,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
