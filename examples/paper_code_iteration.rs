//! One DDP iteration on the problem of the paper's own C++ code (stack-of-tasks/
//! ddp-actuator-solver, `romeo_actuator`), for a side-by-side run with that code
//! (`bench-compare/paper-code/run.sh` builds it and runs both).
//!
//! The problem, as that code poses it: eq. (1) with the `romeo_code` parameters, no dry
//! friction (so the model is linear), the current entering as K_T·i (the code leaves μ out),
//! discretised exactly over 1 ms knots (its e^{A·dt}); T = 100 knots from rest; running and
//! terminal cost ½(x − x_d)ᵀQ(x − x_d) (+ ½R u² running) with Q weighting the joint angle (1)
//! and the joint velocity (0.01), R = 1e-4, target q = 1 rad; no control bounds (the code's
//! box-QP off).
//!
//! It prints and writes to `--out` (`summary.json`; `first_iteration.csv`; the MPC's closed loop
//! on the model, `mpc_closed_loop.csv` and `.svg`): the time of one whole
//! iteration (rollout with the derivatives, backward pass, the line search's rollout; fastest
//! of 400 batches of 50, wall time) and of one MPC tick on the same problem, and the controls
//! after the first iteration from zero controls (for this linear-quadratic problem, its
//! optimum). The code's own iterations take other steps: its f_u is the continuous-time
//! B = [0, 0, 0, K_T/J_M]ᵀ where its step has dt·B, so only the amount of arithmetic per
//! iteration compares.
//!
//! ```sh
//! cargo run --release --example paper_code_iteration -- --out target/paper-code
//! ```

use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use sinew::actuators::{tasks, LinearModelError, ScrewCableSea};
use sinew::costs::QuadraticCost;
use sinew::ddp::{Mpc, Options, Problem, Regularization, Solver, WarmStart};
use sinew::dynamics::models::LinearDynamics;
use sinew::dynamics::{SVector, Sampled};
use sinew_cli::report::{self, ReportError, Series, XAxis};

const DT: f64 = 1e-3;
const HORIZON: usize = 100;

#[derive(Parser)]
#[command(about = "One DDP iteration on the paper code's problem, timed; controls compared")]
struct Args {
    /// Directory for summary.json, the CSV files and the figure.
    #[arg(long, default_value = "target/paper-code")]
    out: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum RunError {
    #[error(transparent)]
    Model(#[from] LinearModelError),
    #[error("problem: {0}")]
    Problem(#[from] sinew::ddp::ProblemError),
    #[error("solver: {0}")]
    Solve(#[from] sinew::ddp::SolveError),
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// The code's problem: its linear model, exactly discretised, and its quadratic cost.
fn problem() -> Result<Problem<Sampled<LinearDynamics<4, 1>>, QuadraticCost<4, 1>, 4, 1>, RunError>
{
    let mut sea = ScrewCableSea::romeo_code();
    sea.parameters.efficiency = 1.0;
    let dynamics = sea.zero_order_hold(DT)?;
    let cost = tasks::paper_code_regulation(1.0);
    Ok(Problem::new(dynamics, cost, HORIZON))
}

/// The fastest of 400 batches of 50 calls (s per call): on a shared machine the fastest
/// batches are those no other process interrupted.
fn fastest(mut f: impl FnMut()) -> f64 {
    (0..400)
        .map(|_| {
            let started = Instant::now();
            (0..50).for_each(|_| f());
            started.elapsed().as_secs_f64() / 50.0
        })
        .fold(f64::INFINITY, f64::min)
}

fn run(args: &Args) -> Result<(), RunError> {
    let x0 = SVector::<f64, 4>::zeros();
    // The step tests off, so that the iteration runs its line search as every tick does; no
    // regularisation to start with, as the code starts.
    let options = Options {
        regularization: Regularization {
            initial: 0.0,
            ..Regularization::default()
        },
        max_iterations: 1,
        tolerance_cost: 0.0,
        tolerance_gradient: 0.0,
        tolerance_expected_reduction: 0.0,
        exact_policy: false,
        ..Options::default()
    };
    let mut solver = Solver::new(problem()?, options.clone())?;
    let zeros = vec![SVector::<f64, 1>::zeros(); HORIZON];
    let first = solver.solve(&x0, WarmStart::Controls(&zeros))?;
    let controls: Vec<f64> = first.u.iter().map(|u| u[0]).collect();
    let first_cost = first.cost;
    let step_length = first.log[0].step_length;
    // A linear model and a quadratic cost: one Newton step from anywhere is the optimum, which
    // the solver run to convergence confirms.
    let mut converged = Solver::new(problem()?, Options::default())?;
    let optimum = converged.solve(&x0, WarmStart::Zeros)?.cost;
    let optimality_gap = (first_cost - optimum).abs() / optimum.abs();
    let mut failure = None;
    let iteration = fastest(|| match solver.solve(&x0, WarmStart::Controls(&zeros)) {
        Ok(s) => {
            black_box(s.cost);
        }
        Err(error) => failure = Some(error),
    });
    if let Some(error) = failure.take() {
        return Err(error.into());
    }

    // The MPC on the same problem, one iteration per tick as the paper's MPC (the published
    // policy is the last backward pass's), in its closed loop on the model.
    let mpc_options = Options {
        exact_policy: false,
        ..Options::default()
    };
    let mut mpc = Mpc::new(problem()?, mpc_options, 1)?;
    mpc.initialize(0.0, &x0)?;
    let plant = problem()?;
    let mut x = x0;
    let mut joint_angle = Vec::new();
    let mut tick = || {
        let u = mpc.solution().u[0];
        x = sinew::dynamics::Dynamics::step(plant.dynamics(), &x, &u);
        let t = mpc.t0() + DT;
        if joint_angle.len() < 2000 {
            joint_angle.push((t, x[2]));
        }
        match mpc.update(t, &x) {
            Ok(s) => {
                black_box(s.cost);
            }
            Err(error) => failure = Some(error),
        }
    };
    (0..2000).for_each(|_| tick());
    let tick_time = fastest(tick);
    if let Some(error) = failure {
        return Err(error.into());
    }

    report::create_dir(&args.out)?;
    let rows: Vec<Vec<f64>> = controls
        .iter()
        .enumerate()
        .map(|(k, u)| vec![k as f64 * DT, *u])
        .collect();
    report::write_csv(
        &args.out.join("first_iteration.csv"),
        &["t_s", "current_a"],
        &rows,
    )?;
    let rows: Vec<Vec<f64>> = joint_angle.iter().map(|&(t, q)| vec![t, q]).collect();
    report::write_csv(
        &args.out.join("mpc_closed_loop.csv"),
        &["t_s", "joint_angle_rad"],
        &rows,
    )?;
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
    report::line_plot(
        &args.out.join("mpc_closed_loop.svg"),
        "MPC on the paper code's problem: joint angle (target 1 rad)",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &[Series {
            name: "q",
            points: &points,
        }],
    )?;
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "problem": "paper code's romeo_actuator: linear eq. (1), exact 1 ms discretisation, T = 100",
            "iteration_us": iteration * 1e6,
            "iteration": "rollout with derivatives, backward pass, line search rollout (from zero controls)",
            "first_iteration_step_length": step_length,
            "first_iteration_cost": first_cost,
            "first_iteration_relative_gap_to_optimum": optimality_gap,
            "mpc_tick_us": tick_time * 1e6,
            "mpc_joint_angle_after_2_s_rad": points.last().map(|p| p.1),
            "timing": "fastest of 400 batches of 50 calls, wall time",
        }),
    )?;
    println!("paper code's problem (linear eq. (1), exact 1 ms steps, T = {HORIZON}):");
    println!(
        "  one iteration with its line search: {:.2} µs; MPC tick: {:.2} µs",
        iteration * 1e6,
        tick_time * 1e6
    );
    println!(
        "  first iteration from zero controls: step length {step_length}, cost {first_cost:.9e} \
         ({optimality_gap:.1e} from the optimum)"
    );
    println!("  wrote {}", args.out.join("summary.json").display());
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("paper_code_iteration: {error}");
            ExitCode::FAILURE
        }
    }
}
