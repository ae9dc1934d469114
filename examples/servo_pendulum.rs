//! A position-controlled geared servo (Dynamixel XL330 class, the identify crate's
//! `servo-pendulum` model) lifting a pendulum, deployed two-rate through the generic executor:
//! MPC at 100 Hz, the feedback law at the servo bus rate (1 kHz) on an extended Kalman filter
//! built from the model, on a simulated plant whose torque constant, mass and friction are off
//! by 20–100 %, with feedforward only, feedback only and both (as `position_control`).
//!
//! The servo's input is its **goal position** (rad): the servo's own firmware closes a P loop,
//! duty d = clip(g·kp·(goal − q), −1, 1), on the winding (voltage d·v_in). The MPC plans in that
//! input directly, u = goal (rad), and the feedback law corrects it on the board,
//! goal = u*(t) + K(t)(x̂ − x*(t)) with K in rad of goal per rad (and per rad/s) of state
//! error: the host writes that goal to the servo's goal-position register at 1 kHz. Gravity
//! makes the P loop sag, so the plan commands a goal beyond the target.
//!
//! The plant integrates the continuous form of the model (RK4 at 20 kHz) with a smooth dry
//! friction, f_c·tanh(q̇/0.05 rad/s): the `SimBackend` integrates continuous dynamics, while
//! identify's stick–slip law is a per-sample map for its logs.
//!
//!     cargo run --release --example servo_pendulum -- --out out/servo_pendulum
//!
//! Writes `deployment.csv`, `deployment.svg` and `summary.json` (its `runs` with the fields of
//! `position_control`'s) to `--out`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::ddp::Mpc;
use sinew::executor::{
    encoder_step, two_rate, ComputeDelay, EstimatorError, Executor, ExecutorConfig, ExecutorError,
    FeedbackLaw, LimitsError, LinearSensor, ModelFilter, PolicyTerms, RunStats, SafeMode,
    SimBackend, SimSettings,
};
use sinew::identify::servo::{DUTY_PER_RAD, GRAVITY, NOMINAL_PARAMETERS};
use sinew::prelude::*;
use sinew_cli::report::{self, ReportError, Series, XAxis};

/// The servo-pendulum in continuous time: x = [q (rad, 0 hanging down), q̇ (rad/s)],
/// u = [goal position (rad)].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoPendulum {
    /// Torque constant k_t (N·m/A).
    pub kt: f64,
    /// Winding resistance R (Ω).
    pub resistance: f64,
    /// Armature (rotor and gears at the output) inertia (kg·m²).
    pub armature: f64,
    /// Dry friction f_c (N·m).
    pub coulomb: f64,
    /// Viscous friction f_v (N·m·s/rad).
    pub viscous: f64,
    /// The servo's P gain kp (Dynamixel units).
    pub kp: f64,
    /// Supply voltage v_in (V).
    pub vin: f64,
    /// Pendulum mass m (kg).
    pub mass: f64,
    /// Arm length l (m).
    pub length: f64,
}

impl ServoPendulum {
    /// The identify model's nominal parameters (its fit's start values) with kp = 400,
    /// 7.4 V, a 0.49 kg mass on a 0.1 m arm.
    pub fn nominal() -> Self {
        let start = |name: &str| {
            NOMINAL_PARAMETERS
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.start)
                .expect("a nominal parameter")
        };
        Self {
            kt: start("kt"),
            resistance: start("resistance"),
            armature: start("armature"),
            coulomb: start("coulomb_friction"),
            viscous: start("viscous_friction"),
            kp: 400.0,
            vin: 7.4,
            mass: 0.49,
            length: 0.1,
        }
    }

    /// The plant the runs meet: k_t −20 %, mass +20 %, dry friction ×2.
    pub fn biased(&self) -> Self {
        Self {
            kt: 0.8 * self.kt,
            mass: 1.2 * self.mass,
            coulomb: 2.0 * self.coulomb,
            ..*self
        }
    }
}

impl ContinuousDynamics<2, 1> for ServoPendulum {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 2>, u: &SVector<S, 1>) -> SVector<S, 2> {
        let (q, dq) = (x[0], x[1]);
        let raw = (u[0] - q) * (DUTY_PER_RAD * self.kp);
        let duty = if raw.re() > 1.0 {
            S::one()
        } else if raw.re() < -1.0 {
            -S::one()
        } else {
            raw
        };
        let motor = (duty * self.vin - dq * self.kt) * (self.kt / self.resistance);
        let gravity = -q.sin() * (self.mass * GRAVITY * self.length);
        let friction = -(dq * 20.0).tanh() * self.coulomb - dq * self.viscous;
        let inertia = self.armature + self.mass * self.length * self.length;
        SVector::from([dq, (motor + gravity + friction) * (1.0 / inertia)])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }
}

/// Feedback (servo bus) period (s): 1 kHz.
pub const FEEDBACK_DT: f64 = 1e-3;
/// MPC period and knot spacing (s): 100 Hz.
const MPC_DT: f64 = 1e-2;
/// MPC horizon (knots): 0.6 s.
const HORIZON: usize = 60;
/// When the reference steps (s).
pub const STEP_TIME: f64 = 0.1;
/// Goal positions the servo accepts (rad): ±π.
const GOAL_LIMIT: f64 = std::f64::consts::PI;

/// The servo's encoder: 4096 counts per turn.
fn sensor() -> Result<LinearSensor<2, 1>, EstimatorError> {
    let h = nalgebra::SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    LinearSensor::new(h, SVector::zeros(), SVector::from([encoder_step(4096)]))
}

/// [t (s), q (rad), goal (rad)] of every feedback tick.
pub type Trace = Vec<[f64; 3]>;

/// One two-rate run of a step to `target` (rad) at [`STEP_TIME`]: the MPC and the filter on
/// `nominal`, the simulated plant `real`, for `duration_s` (s).
pub fn deploy(
    nominal: ServoPendulum,
    real: ServoPendulum,
    target: f64,
    terms: PolicyTerms,
    duration_s: f64,
) -> Result<(Trace, RunStats), ServoPendulumError> {
    let task = OutputTracking {
        output: SVector::from([1.0, 0.0]),
        reference: StepReference {
            before: SVector::from([0.0]),
            after: SVector::from([target]),
            step_knot: (STEP_TIME / MPC_DT).round() as usize,
        },
        weights: TaskWeights {
            tracking: 1e3,
            effort: SVector::from([1e-2]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 10.0]),
        },
    };
    let problem = Problem::new(Discretized::new(nominal, Rk4, MPC_DT), task, HORIZON)
        .with_bounds(ControlBounds::symmetric(SVector::from([GOAL_LIMIT])));
    let mpc = Mpc::new(problem, Options::default(), 2)?;
    let law =
        FeedbackLaw::<2, 1, HORIZON>::symmetric(SVector::from([GOAL_LIMIT]), SafeMode::ZeroInput)?;
    let filter =
        ModelFilter::for_model(nominal, FEEDBACK_DT, sensor()?, SVector::from([0.0, 1e3]))?;
    let plant = SimBackend::new(real, SimSettings::new(sensor()?));
    let config = ExecutorConfig {
        feedback_rate_hz: 1.0 / FEEDBACK_DT,
        mpc_rate_hz: 1.0 / MPC_DT,
        terms,
        compute_delay: ComputeDelay::Fixed(1e-3),
        bus_delay_s: 1e-3,
    };
    let mut executor = Executor::new(mpc, law, filter, plant, config)?;
    let mut trace = Vec::new();
    let stats = executor.run_simulated(duration_s, |sample, sim| {
        trace.push([sample.time, sim.true_state()[0], sample.command[0]]);
    })?;
    Ok((trace, stats))
}

/// Steady-state error (rad, mean |q − target| over the last 10 %), overshoot (% of the step)
/// and ∫|q − target| dt (rad·s), after the step, by [`two_rate::step_metrics`].
pub fn step_figures(trace: &[[f64; 3]], target: f64) -> (f64, f64, f64) {
    let (time, q): (Vec<f64>, Vec<f64>) = trace.iter().map(|r| (r[0], r[1])).unzip();
    let m = two_rate::step_metrics(&time, &q, target, STEP_TIME);
    (
        m.steady_state_error,
        m.overshoot_pct,
        m.integrated_abs_error,
    )
}

/// Why the example failed.
#[derive(Debug, thiserror::Error)]
pub enum ServoPendulumError {
    /// `--duration` leaves no time after the step for the figures.
    #[error("--duration {value} s must be finite and over {minimum} s (twice the step time)")]
    Duration {
        /// The value given (s).
        value: f64,
        /// The shortest accepted (s).
        minimum: f64,
    },
    /// `--target` is zero (no step), not finite or beyond ±1.5 rad.
    #[error("--target {0} rad must be finite, ≠ 0 and within ±1.5")]
    Target(f64),
    /// The MPC's problem is invalid.
    #[error("the MPC problem: {0}")]
    Problem(#[from] ProblemError),
    /// The feedback law's goal limit is invalid.
    #[error("the feedback law's goal limit: {0}")]
    Limits(#[from] LimitsError),
    /// The encoder or the extended Kalman filter is invalid.
    #[error("the servo's sensor or filter: {0}")]
    Estimator(#[from] EstimatorError),
    /// A two-rate run failed.
    #[error("the two-rate run: {0}")]
    Executor(#[from] ExecutorError),
    /// An output file could not be written (the error names it).
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// A position step of the servo-pendulum, deployed two-rate.
#[derive(Parser)]
struct Args {
    /// Output folder for CSV, SVG and summary.json.
    #[arg(long, default_value = "out/servo_pendulum")]
    out: PathBuf,
    /// Target pendulum angle (rad, 0 = hanging down).
    #[arg(long, default_value_t = 0.5)]
    target: f64,
    /// Simulated time of each run (s).
    #[arg(long, default_value_t = 1.5)]
    duration: f64,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("servo_pendulum: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), ServoPendulumError> {
    if !(args.duration.is_finite() && args.duration > 2.0 * STEP_TIME) {
        return Err(ServoPendulumError::Duration {
            value: args.duration,
            minimum: 2.0 * STEP_TIME,
        });
    }
    if !(args.target.is_finite() && args.target != 0.0 && args.target.abs() < 1.5) {
        return Err(ServoPendulumError::Target(args.target));
    }
    report::create_dir(&args.out)?;
    let nominal = ServoPendulum::nominal();
    let both = PolicyTerms::BOTH;
    let ff = PolicyTerms {
        feedforward: true,
        feedback: false,
    };
    let fb = PolicyTerms {
        feedforward: false,
        feedback: true,
    };
    let runs = [
        ("ideal_ff_fb", nominal, both),
        ("biased_ff", nominal.biased(), ff),
        ("biased_fb", nominal.biased(), fb),
        ("biased_ff_fb", nominal.biased(), both),
    ];
    println!(
        "servo-pendulum, step to {} rad at {STEP_TIME} s (MPC 100 Hz, feedback 1 kHz):",
        args.target
    );
    let mut summaries = Vec::new();
    let mut traces = Vec::new();
    for (name, real, terms) in runs {
        let (trace, stats) = deploy(nominal, real, args.target, terms, args.duration)?;
        let (steady, overshoot, iae) = step_figures(&trace, args.target);
        let ticks = two_rate::tick_times_us(&stats);
        let peak_goal = trace.iter().fold(0.0f64, |m, r| m.max(r[2].abs()));
        println!(
            "  {name:<13} steady-state error {:7.2} mrad, overshoot {overshoot:5.1} %, IAE {iae:.4} rad·s, peak goal {peak_goal:.3} rad, MPC tick {}",
            steady * 1e3,
            two_rate::format_tick_times(ticks)
        );
        summaries.push(serde_json::json!({
            "name": name,
            "steady_state_error_rad": steady,
            "overshoot_pct": overshoot,
            "integrated_abs_error_rad_s": iae,
            "mpc_tick_us_mean": ticks.map(|t| t.mean),
            "mpc_tick_us_p99": ticks.map(|t| t.p99),
            "peak_goal_rad": peak_goal,
            "mpc_errors": stats.mpc_errors,
            "safe_commands": stats.safe_commands,
        }));
        traces.push((name, trace));
    }
    let mut header = vec!["t".to_string()];
    for (name, _) in &traces {
        header.push(format!("q_{name}"));
        header.push(format!("goal_{name}"));
    }
    let rows: Vec<Vec<f64>> = (0..traces[0].1.len())
        .step_by(5)
        .map(|k| {
            let mut row = vec![traces[0].1[k][0]];
            for (_, trace) in &traces {
                row.extend([trace[k][1], trace[k][2]]);
            }
            row
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    report::write_csv(&args.out.join("deployment.csv"), &header, &rows)?;
    let curves: Vec<Vec<(f64, f64)>> = traces
        .iter()
        .map(|(_, trace)| trace.iter().step_by(5).map(|r| (r[0], r[1])).collect())
        .collect();
    let series: Vec<Series> = traces
        .iter()
        .zip(&curves)
        .map(|((name, _), points)| Series { name, points })
        .collect();
    report::line_plot(
        &args.out.join("deployment.svg"),
        "Servo-pendulum: two-rate MPC on the goal position",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &series,
    )?;
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "model": "servo-pendulum",
            "input": "goal position (rad), the servo's own P loop: duty = clip(g·kp·(goal − q), −1, 1)",
            "target_rad": args.target,
            "feedback_rate_hz": 1.0 / FEEDBACK_DT,
            "mpc_rate_hz": 1.0 / MPC_DT,
            "horizon_knots": HORIZON,
            "runs": summaries,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
