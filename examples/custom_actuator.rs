//! Your own actuator in under 50 lines: a DC motor behind a harmonic drive whose flexspline is
//! the joint's spring, lifting a link against gravity — defined once, controlled by the DDP,
//! then deployed two-rate through the same generic executor as the built-in actuators: MPC at
//! 1 kHz, the feedback law at 5 kHz on the estimate of an extended Kalman filter built from
//! the model itself (no hand-written estimator), on a simulated plant whose parameters are
//! off by up to 40 %, with feedforward only, feedback only and both (as `position_control`).
//! The same model, through `Parametric`, is identified from simulated bench logs of that
//! biased joint by the generic fit, starting from the nominal values.
//!
//!     cargo run --release --example custom_actuator -- --out out/custom_actuator
//!
//! Writes `trajectory.csv`, `position.svg`, `current.svg` (the DDP solve), `deployment.csv`,
//! `deployment.svg` (the two-rate runs) and `summary.json` (with the identified parameters)
//! to `--out`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::ddp::Mpc;
use sinew::executor::{
    encoder_step, two_mass_encoders, Backend, ComputeDelay, Executor, ExecutorConfig, FeedbackLaw,
    LinearSensor, ModelFilter, PolicyTerms, RunStats, SafeMode, SimBackend, SimSettings,
};
use sinew::identify::generic_fit::{fit_model, GenericFit, GenericFitError, GenericFitOptions};
use sinew::identify::model::{
    rk4, ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec,
};
use sinew::identify::named_log::SignalLog;
use sinew::identify::Excitation;
use sinew::prelude::*;
use sinew_cli::report::{self, Series, XAxis};

// ---- the actuator: everything a user writes ------------------------------------------------
/// x = [θm (rad), ωm (rad/s), q (rad), v (rad/s)], u = [i (A)].
#[derive(Clone, Copy, Debug)]
pub struct HarmonicDriveJoint {
    motor_inertia: f64,   // J_m, kg·m²
    torque_constant: f64, // K_T, N·m/A
    motor_damping: f64,   // b_m, N·m·s/rad
    ratio: f64,           // N, –
    flex_stiffness: f64,  // k_j, N·m/rad (flexspline, joint side)
    link_inertia: f64,    // J_L, kg·m²
    link_damping: f64,    // b_L, N·m·s/rad
    gravity_torque: f64,  // m g l, N·m
}

impl ContinuousDynamics<4, 1> for HarmonicDriveJoint {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        self.equations(&self.identified().map(S::from), x, u[0])
    }
}

impl HarmonicDriveJoint {
    /// The equations, for one scalar in the state and in the parameters an identification
    /// fits, p = [J_m, b_m, k_j, J_L, b_L, m g l] (K_T and N are design values).
    pub fn equations<S: Scalar>(&self, p: &[S], x: &SVector<S, 4>, i: S) -> SVector<S, 4> {
        let flex_torque = (x[0] * (1.0 / self.ratio) - x[2]) * p[2];
        let motor = i * self.torque_constant - x[1] * p[1] - flex_torque * (1.0 / self.ratio);
        let link = flex_torque - x[3] * p[4] - x[2].sin() * p[5];
        SVector::from([x[1], motor * p[0].recip(), x[3], link * p[3].recip()])
    }

    /// This joint with p replaced (its K_T and N kept).
    pub fn with_identified(&self, p: [f64; 6]) -> Self {
        let [motor_inertia, motor_damping, flex_stiffness, link_inertia, link_damping, gravity_torque] =
            p;
        Self {
            motor_inertia,
            motor_damping,
            flex_stiffness,
            link_inertia,
            link_damping,
            gravity_torque,
            ..*self
        }
    }

    /// This joint's values of p.
    pub fn identified(&self) -> [f64; 6] {
        let j = self;
        [
            j.motor_inertia,
            j.motor_damping,
            j.flex_stiffness,
            j.link_inertia,
            j.link_damping,
            j.gravity_torque,
        ]
    }
}
// ---------------------------------------------------------------------------------------------

impl HarmonicDriveJoint {
    /// The joint of this example.
    pub fn preset() -> Self {
        Self {
            motor_inertia: 3e-5,
            torque_constant: 0.05,
            motor_damping: 1e-4,
            ratio: 100.0,
            flex_stiffness: 2000.0,
            link_inertia: 0.05,
            link_damping: 0.5,
            gravity_torque: 2.0,
        }
    }

    /// The "real" joint the deployment runs on: every identified parameter off, by up to 40 %
    /// (the ratio is a design value and stays).
    pub fn biased(&self) -> Self {
        Self {
            motor_inertia: self.motor_inertia * 1.3,
            torque_constant: self.torque_constant * 0.8,
            motor_damping: self.motor_damping * 1.4,
            ratio: self.ratio,
            flex_stiffness: self.flex_stiffness * 0.7,
            link_inertia: self.link_inertia * 1.4,
            link_damping: self.link_damping * 0.6,
            gravity_torque: self.gravity_torque * 1.3,
        }
    }
}

// ---- identifying it: the generic fit, nothing model-specific but the list below -----------
/// Free: p of [`HarmonicDriveJoint::equations`]. K_T and N stay fixed: with the current in and
/// angles out, scaling K_T and p by one factor leaves the motion unchanged.
impl Parametric<4, 2> for HarmonicDriveJoint {
    fn name(&self) -> &str {
        "harmonic-drive-joint"
    }
    fn parameters(&self) -> Vec<ParameterInfo> {
        let names = [
            ("motor_inertia", "kg·m²"),
            ("motor_damping", "N·m·s/rad"),
            ("flex_stiffness", "N·m/rad"),
            ("link_inertia", "kg·m²"),
            ("link_damping", "N·m·s/rad"),
            ("gravity_torque", "N·m"),
        ];
        names
            .iter()
            .zip(self.identified())
            .map(|(&(name, unit), start)| ParameterInfo {
                name,
                unit,
                lower: 1e-3 * start,
                upper: 1e3 * start,
                start,
                sign: Sign::Positive,
                effect: "nominal",
            })
            .collect()
    }
    fn signals(&self) -> &[SignalSpec] {
        &SIGNALS
    }
    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }
    fn initial_state(&self, _c: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 4> {
        SVector::from([y0[0] * self.ratio, 0.0, y0[1], 0.0])
    }
    fn step<S: Scalar>(
        &self,
        p: &[S],
        _c: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let f = |x: &SVector<S, 4>| self.equations(p, x, S::from(u[0]));
        rk4(f, &rk4(f, x, 0.5 * dt), 0.5 * dt)
    }
    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 2> {
        SVector::from([x[0] * (1.0 / self.ratio), x[2]])
    }
}

/// The log's signals: the current (A); the motor encoder referred to the joint θm/N and the
/// joint encoder q (rad).
const SIGNALS: [SignalSpec; 3] = [
    SignalSpec {
        name: "current",
        default_column: "current",
        role: SignalRole::Input,
        unit: "A",
    },
    SignalSpec {
        name: "motor_angle",
        default_column: "motor_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
    SignalSpec {
        name: "joint_angle",
        default_column: "joint_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
];

/// Current noise of the identification bench (A): an unmeasured input error.
pub const CURRENT_NOISE: f64 = 2e-3;

/// Joint encoder counts per revolution of the identification bench: finer than the joint's own
/// 2^14 counts, whose 0.38 mrad step is a third of the flexspline's deflection here.
pub const BENCH_JOINT_COUNTS: u32 = 1 << 17;

/// Six 1.2 s logs of `real` on a simulated bench (the 4096-count motor encoder,
/// [`BENCH_JOINT_COUNTS`], [`CURRENT_NOISE`]) at 1 kHz from rest, the current a 0.6 s chirp
/// (repeated) through the flexspline resonance on a slow multisine.
pub fn bench_logs(real: HarmonicDriveJoint) -> Result<Vec<SignalLog>, Box<dyn std::error::Error>> {
    let (dt, n) = (1e-3, 1200);
    let steps = SVector::from([encoder_step(4096), encoder_step(BENCH_JOINT_COUNTS)]);
    (0..6)
        .map(|i| {
            let chirp = Excitation::Chirp {
                amplitude: 0.3,
                start_frequency: 2.0 + i as f64,
                end_frequency: 80.0,
                duration: 0.6,
            };
            let slow = Excitation::Multisine {
                amplitude: 0.4,
                frequencies: Excitation::log_frequencies(0.5 + 0.2 * i as f64, 8.0, 5),
            };
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            let current: Vec<f64> = chirp
                .sample(dt, n)
                .iter()
                .zip(slow.sample(dt, n))
                .map(|(c, s)| c + sign * s)
                .collect();
            let settings = SimSettings {
                input_noise_std: SVector::from([CURRENT_NOISE]),
                seed: 10 + i as u64,
                ..SimSettings::new(LinearSensor::new(
                    two_mass_encoders(),
                    SVector::zeros(),
                    steps,
                )?)
            };
            let mut sim = SimBackend::new(real, settings);
            let (mut t, mut u, mut y) = (Vec::new(), Vec::new(), Vec::new());
            for (k, &c) in current.iter().enumerate() {
                let reading = sim.read()?;
                t.push(k as f64 * dt);
                u.push(vec![c]);
                // The encoders round down: the centre of the count is the unbiased angle.
                y.push(vec![
                    (reading.outputs[0] + 0.5 * steps[0]) / real.ratio,
                    reading.outputs[1] + 0.5 * steps[1],
                ]);
                sim.write_command(&SVector::from([c]))?;
                sim.advance_to((k + 1) as f64 * dt)?;
            }
            Ok(SignalLog {
                file: PathBuf::from(format!("bench_{i}.csv")),
                t,
                u,
                y,
                constants: vec![],
            })
        })
        .collect()
}

/// Fits the joint's p to `logs` from `start`, with K_T and N of `model` (the datasheet's): first on the logs' first 0.15 s (under six
/// periods of the resonance, so a start 20 % off is inside the basin), then on the whole logs.
pub fn identify(
    model: HarmonicDriveJoint,
    logs: &[SignalLog],
    start: &[f64],
) -> Result<GenericFit, GenericFitError> {
    let options = GenericFitOptions {
        max_iterations: 200,
        tolerance: 1e-10,
        ..GenericFitOptions::default()
    };
    let heads: Vec<SignalLog> = logs
        .iter()
        .map(|l| SignalLog {
            file: l.file.clone(),
            t: l.t[..150].to_vec(),
            u: l.u[..150].to_vec(),
            y: l.y[..150].to_vec(),
            constants: vec![],
        })
        .collect();
    let head = fit_model(&model, &heads, start, &options)?;
    fit_model(&model, logs, &head.theta(), &options)
}

// ---- deploying it: the generic parts, nothing model-specific -------------------------------
/// Board (feedback and filter) period (s), MPC knot period (s) and horizon (knots).
pub const FEEDBACK_DT: f64 = 2e-4;
pub const MPC_DT: f64 = 1e-3;
pub const HORIZON: usize = 100;
/// When the reference steps (s).
pub const STEP_TIME: f64 = 0.05;
/// Current limit (A).
pub const CURRENT_LIMIT: f64 = 5.0;

/// The joint's sensors: a 4096-count motor encoder and a 2^14-count joint encoder.
pub fn sensor() -> LinearSensor<4, 2> {
    let steps = SVector::from([encoder_step(4096), encoder_step(1 << 14)]);
    LinearSensor::new(two_mass_encoders(), SVector::zeros(), steps).expect("valid encoders")
}

/// The board's extended Kalman filter on the nominal model (RK4 at 5 kHz, AD Jacobian),
/// random accelerations of intensity 10⁴ (rad/s²)²·s on the motor and 10² on the link for
/// what the model gets wrong.
pub fn filter(model: HarmonicDriveJoint) -> ModelFilter<HarmonicDriveJoint, 4, 1, 2> {
    let intensity = SVector::from([0.0, 1e4, 0.0, 1e2]);
    ModelFilter::for_model(model, FEEDBACK_DT, sensor(), intensity).expect("valid noise")
}

/// The simulated plant: RK4 at 20 kHz, the sensors above, 10 mA of current noise.
pub fn plant(model: HarmonicDriveJoint, seed: u64) -> SimBackend<HarmonicDriveJoint, 4, 1, 2> {
    let settings = SimSettings {
        input_noise_std: SVector::from([0.01]),
        seed,
        ..SimSettings::new(sensor())
    };
    SimBackend::new(model, settings)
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
) -> Result<(Trace, RunStats), Box<dyn std::error::Error>> {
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
    let mut executor = Executor::new(mpc, law, filter(nominal), plant(real, seed), config)?;
    let mut trace = Vec::new();
    let stats = executor.run_simulated(duration_s, |sample, sim| {
        trace.push([sample.time, sim.true_state()[2], sample.command[0]]);
    })?;
    Ok((trace, stats))
}

/// Step-response figures after [`STEP_TIME`]: steady-state error (rad, mean |q − target| over
/// the last 10 %), overshoot (% of the step) and ∫|q − target| dt (rad·s).
pub fn step_figures(trace: &[[f64; 3]], target: f64) -> (f64, f64, f64) {
    let after: Vec<&[f64; 3]> = trace.iter().filter(|r| r[0] >= STEP_TIME).collect();
    let tail = &after[after.len() * 9 / 10..];
    let steady = tail.iter().map(|r| (r[1] - target).abs()).sum::<f64>() / tail.len() as f64;
    let peak = after.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
    let overshoot = 100.0 * ((peak - target) / target).max(0.0);
    let iae = after
        .iter()
        .map(|r| (r[1] - target).abs() * FEEDBACK_DT)
        .sum();
    (steady, overshoot, iae)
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

/// Position step of a harmonic-drive joint with a DDP, then deployed two-rate.
#[derive(Parser)]
struct Args {
    /// Output folder for CSV, SVG and summary.json.
    #[arg(long, default_value = "out/custom_actuator")]
    out: PathBuf,
    /// Target joint angle (rad).
    #[arg(long, default_value_t = 0.5)]
    target: f64,
    /// Simulated time of each two-rate run (s).
    #[arg(long, default_value_t = 1.0)]
    duration: f64,
    /// Seed of the simulated sensor and current noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    if !(args.duration.is_finite() && args.duration > 2.0 * STEP_TIME) {
        return Err(format!(
            "--duration {} s must be finite and > {} s",
            args.duration,
            2.0 * STEP_TIME
        )
        .into());
    }
    let joint = HarmonicDriveJoint::preset();
    let (dt, horizon, current_limit) = (1e-3, 500, 5.0);
    let task = OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]), // track q
        reference: SVector::from([args.target]),
        weights: TaskWeights {
            tracking: 1e3,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e-2 / (joint.ratio * joint.ratio), 0.0, 1e-2]),
        },
    };
    let problem = Problem::new(Discretized::new(joint, Rk4, dt), task, horizon)
        .with_bounds(ControlBounds::symmetric(SVector::from([current_limit])));
    let mut solver = Solver::new(problem, Options::default())?;
    let started = Instant::now();
    let s = solver.solve(&SVector::zeros(), WarmStart::Zeros)?;
    let solve_ms = started.elapsed().as_secs_f64() * 1e3;

    let final_q = s.x[horizon][2];
    let peak = s.max_abs_control();
    // 2 % settling time of q towards the target.
    let band = 0.02 * args.target.abs();
    // `None`: still outside the band at the horizon's end.
    let settled = match s.x.iter().rposition(|x| (x[2] - args.target).abs() > band) {
        None => Some(0.0),
        Some(k) if k + 1 < s.x.len() => Some((k + 1) as f64 * dt),
        Some(_) => None,
    };
    println!(
        "harmonic-drive joint: q(T) = {final_q:.4} rad (target {:.3}), 2 % settling {}, peak current {peak:.2} A, {} iterations ({:?}), {solve_ms:.1} ms",
        args.target,
        settled.map_or_else(|| "not reached".to_string(), |t| format!("{t:.3} s")),
        s.iterations,
        s.status
    );

    report::create_dir(&args.out)?;
    let rows: Vec<Vec<f64>> = (0..horizon)
        .map(|k| {
            let x = s.x[k];
            vec![k as f64 * dt, x[0], x[1], x[2], x[3], s.u[k][0]]
        })
        .collect();
    report::write_csv(
        &args.out.join("trajectory.csv"),
        &["t", "theta_m", "omega_m", "q", "v", "current"],
        &rows,
    )?;
    let q: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[3])).collect();
    let reference: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], args.target)).collect();
    let current: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[5])).collect();
    report::line_plot(
        &args.out.join("position.svg"),
        "Harmonic-drive joint: position step",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &[
            Series {
                name: "q",
                points: &q,
            },
            Series {
                name: "reference",
                points: &reference,
            },
        ],
    )?;
    report::line_plot(
        &args.out.join("current.svg"),
        "Motor current (DDP feedforward)",
        "t (s)",
        "i (A)",
        XAxis::Linear,
        &[Series {
            name: "i",
            points: &current,
        }],
    )?;
    let runs = deployment(&joint, &args)?;
    // Identification: the biased joint's bench logs, K_T and N from its datasheet, the fit
    // from the nominal values.
    let real = joint.biased();
    let datasheet = real.with_identified(joint.identified());
    let fit = identify(datasheet, &bench_logs(real)?, &joint.identified())?;
    let identified: Vec<_> = fit
        .parameters
        .iter()
        .zip(real.identified())
        .map(|(p, truth)| {
            let error_percent = 100.0 * (p.value - truth) / truth;
            println!("identified {}: {:.4e} {} (true {truth:.4e}, {error_percent:+.2} %)", p.info.name, p.value, p.info.unit);
            serde_json::json!({ "name": p.info.name, "value": p.value, "truth": truth, "error_percent": error_percent })
        })
        .collect();
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "final_q_rad": final_q,
            "target_rad": args.target,
            "settling_time_s": settled,
            "peak_current_a": peak,
            "iterations": s.iterations,
            "converged": s.converged(),
            "cost": s.cost,
            "solve_ms": solve_ms,
            "deployment": {
                "feedback_rate_hz": 1.0 / FEEDBACK_DT,
                "mpc_rate_hz": 1.0 / MPC_DT,
                "horizon_knots": HORIZON,
                "estimator": "extended Kalman filter on the nominal model (RK4, AD Jacobian)",
            },
            "runs": runs,
            "identification": { "iterations": fit.iterations, "parameters": identified },
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// The four two-rate runs: prints a line each, writes `deployment.csv` and `deployment.svg`,
/// returns the `runs` of summary.json.
fn deployment(
    joint: &HarmonicDriveJoint,
    args: &Args,
) -> Result<Vec<serde_json::Value>, Box<dyn std::error::Error>> {
    let mut runs = Vec::new();
    let mut traces = Vec::new();
    for (name, biased, terms) in RUNS {
        let real = if biased { joint.biased() } else { *joint };
        let (trace, stats) = deploy(*joint, real, args.target, terms, args.duration, args.seed)?;
        let (steady, overshoot, iae) = step_figures(&trace, args.target);
        let (mean, p99) = tick_times_us(&stats);
        println!(
            "  {name:<13} steady-state error {:7.2} mrad, overshoot {overshoot:5.1} %, IAE {iae:.4} rad·s, MPC tick {mean:.0} µs (p99 {p99:.0} µs), {} safe ticks",
            steady * 1e3,
            stats.safe_commands
        );
        runs.push(serde_json::json!({
            "name": name,
            "steady_state_error_rad": steady,
            "overshoot_pct": overshoot,
            "integrated_abs_error_rad_s": iae,
            "mpc_tick_us_mean": mean,
            "mpc_tick_us_p99": p99,
            "mpc_errors": stats.mpc_errors,
            "safe_commands": stats.safe_commands,
        }));
        traces.push((name, trace));
    }
    write_deployment(&args.out, &traces, args.target)?;
    Ok(runs)
}

fn write_deployment(
    out: &Path,
    traces: &[(&str, Trace)],
    target: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut header = vec!["t".to_string()];
    for (name, _) in traces {
        header.push(format!("q_{name}"));
        header.push(format!("current_{name}"));
    }
    let rows: Vec<Vec<f64>> = (0..traces[0].1.len())
        .step_by(5)
        .map(|k| {
            let mut row = vec![traces[0].1[k][0]];
            for (_, trace) in traces {
                row.extend([trace[k][1], trace[k][2]]);
            }
            row
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    report::write_csv(&out.join("deployment.csv"), &header, &rows)?;
    let curves: Vec<Vec<(f64, f64)>> = traces
        .iter()
        .map(|(_, trace)| trace.iter().step_by(5).map(|r| (r[0], r[1])).collect())
        .collect();
    let reference: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r[0], if r[0] >= STEP_TIME { target } else { 0.0 }))
        .collect();
    let mut series: Vec<Series> = traces
        .iter()
        .zip(&curves)
        .map(|((name, _), points)| Series { name, points })
        .collect();
    series.push(Series {
        name: "reference",
        points: &reference,
    });
    report::line_plot(
        &out.join("deployment.svg"),
        "Harmonic-drive joint: two-rate MPC, biased plant",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &series,
    )?;
    Ok(())
}
